find_package(GTest REQUIRED)
find_program(SDF_PYTHON3 python3 REQUIRED)
file(GLOB SDF_TEST_SOURCES CONFIGURE_DEPENDS cpp/*.cpp)
add_executable(sdf_tests ${SDF_TEST_SOURCES})
target_link_libraries(sdf_tests PRIVATE sdf_kernel GTest::gtest GTest::gtest_main)
# The models folder (suzanne.glb, ...); another machine's copy may lie
# elsewhere (scripts/gpu-check.sh passes one).
set(SDF_TEST_MODELS_DIR "${CMAKE_SOURCE_DIR}/../shared/data/models" CACHE PATH "Folder of the test models (.glb)")
target_compile_definitions(sdf_tests PRIVATE
  SDF_MODELS_DIR="${SDF_TEST_MODELS_DIR}"
  SDF_TEST_TMP="${CMAKE_BINARY_DIR}/test_tmp")
if(SDF_CUDA)
  target_compile_definitions(sdf_tests PRIVATE SDF_HAVE_CUDA=1)  # test_cuda_device.cpp
endif()
include(GoogleTest)
# A test that calls GTEST_SKIP (the CUDA tests without a GPU) is reported as
# skipped by ctest, never as passed.
gtest_discover_tests(sdf_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cpp SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
add_subdirectory(blender)

# The kernel core must compile unchanged as CUDA (compile only: no GPU needed).
find_program(SDF_NVCC nvcc PATHS /usr/local/cuda/bin)
if(SDF_NVCC)
  add_test(NAME core_compiles_as_cuda
    COMMAND ${SDF_NVCC} -x cu -std=c++17 -I ${CMAKE_SOURCE_DIR}/kernel -Werror all-warnings
      -Xcompiler -Wall,-Wextra -c ${CMAKE_CURRENT_SOURCE_DIR}/portability/core_cuda_check.cu
      -o ${CMAKE_CURRENT_BINARY_DIR}/core_cuda_check.o)
  set_tests_properties(core_compiles_as_cuda PROPERTIES LABELS portability)
endif()

# The kernel core and the Metal kernels must type-check as Metal Shading
# Language: clang in C++ mode against the stand-in MSL headers of
# portability/msl (distinct address spaces, 16-byte float3), plus a lint that
# every reference and pointer names its address space. No Apple toolchain
# needed (tests/portability/README.md says what it does not verify).
find_program(SDF_CLANGXX NAMES clang++ clang++-14)
if(SDF_CLANGXX)
  add_test(NAME core_compiles_as_msl
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/portability/msl/check_msl.sh ${SDF_CLANGXX} ${SDF_PYTHON3})
  set_tests_properties(core_compiles_as_msl PROPERTIES LABELS portability)
else()
  message(STATUS "clang++ not found: core_compiles_as_msl is not registered (scripts/install-deps.sh installs clang)")
endif()
add_subdirectory(python)

# The layers' includes point only downwards (scripts/check_layers.py).
add_test(NAME layers_include_only_below
  COMMAND ${SDF_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_layers.py ${CMAKE_SOURCE_DIR})
set_tests_properties(layers_include_only_below PROPERTIES LABELS portability)

# Malformed-scene corpus (tests/data/bad, made by scripts/make_bad_corpus.py):
# the committed files match the recipes, and the CLI exits 2 with the expected
# one-line error for each (or renders with the expected warning).
add_test(NAME bad_corpus_up_to_date
  COMMAND ${SDF_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/make_bad_corpus.py --out ${CMAKE_SOURCE_DIR}/tests/data/bad --verify)
add_test(NAME bad_corpus_cli
  COMMAND ${SDF_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/make_bad_corpus.py --out ${CMAKE_SOURCE_DIR}/tests/data/bad
    --check-cli $<TARGET_FILE:sdfdisplace_cli>)
set_tests_properties(bad_corpus_up_to_date bad_corpus_cli PROPERTIES LABELS "robustness")
target_compile_definitions(sdf_tests PRIVATE SDF_BAD_CORPUS_DIR="${CMAKE_SOURCE_DIR}/tests/data/bad")
