# libFuzzer target for the scene loader (configure with clang and -DSDF_FUZZ=ON;
# `make fuzz FUZZ_SECONDS=N` does it all). Builds only the loader's sources,
# with tinygltf compiled in, under -fsanitize=fuzzer,address,undefined.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SDF_FUZZ needs clang (CXX=clang++)")
endif()
set(SDF_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
add_executable(fuzz_gltf_loader
  fuzz_gltf_loader.cpp tinygltf_impl.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/gltf_loader.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/gltf_loader_io.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/image_check.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/gltf_accessor.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/texture.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/scene.cpp
  ${CMAKE_SOURCE_DIR}/kernel/scene/mesh_ops.cpp)
target_include_directories(fuzz_gltf_loader PRIVATE ${CMAKE_SOURCE_DIR}/kernel)
target_compile_options(fuzz_gltf_loader PRIVATE ${SDF_FUZZ_FLAGS})
target_link_options(fuzz_gltf_loader PRIVATE ${SDF_FUZZ_FLAGS})
# External URIs resolve against a folder holding one small buffer and image.
set(SDF_FUZZ_EXT_DIR ${CMAKE_CURRENT_BINARY_DIR}/ext_dir)
file(MAKE_DIRECTORY ${SDF_FUZZ_EXT_DIR})
# Without stb (Debian ships no headers) in every file, so the inline TinyGLTF
# constructor does not name stb-based defaults.
target_compile_definitions(fuzz_gltf_loader PRIVATE SDF_FUZZ_BASE_DIR="${SDF_FUZZ_EXT_DIR}"
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE)
target_link_libraries(fuzz_gltf_loader PRIVATE OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
