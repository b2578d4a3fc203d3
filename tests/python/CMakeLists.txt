# The Python tests: pytest over this directory against the module in the build tree, and the
# import-and-render test inside Blender as a test of its own (skipped without blender).
if(NOT TARGET sdfdisplace_native)
  return()
endif()

set(pytest ${SDF_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider)
set(python_env "SDF_PYTHONPATH=${SDF_PYTHON_BUILD_DIR}" "PYTHONPATH=${SDF_PYTHON_BUILD_DIR}" "PYTHONDONTWRITEBYTECODE=1")

add_test(NAME python COMMAND ${pytest} ${CMAKE_CURRENT_SOURCE_DIR}
  --ignore=${CMAKE_CURRENT_SOURCE_DIR}/test_blender.py)
set_tests_properties(python PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT "${python_env}")

find_program(SDF_BLENDER_EXECUTABLE blender)
if(SDF_BLENDER_EXECUTABLE)
  add_test(NAME python_blender COMMAND ${pytest} ${CMAKE_CURRENT_SOURCE_DIR}/test_blender.py)
  set_tests_properties(python_blender PROPERTIES LABELS "python;blender" TIMEOUT 300 ENVIRONMENT "${python_env}")
endif()

# Valgrind memcheck over 100 renders in one Python process (valgrind_leaks.py):
# zero "definitely lost" bytes allocated through the module. Label leak.
find_program(SDF_VALGRIND valgrind)
if(SDF_VALGRIND)
  add_library(valgrind_hwy_shim SHARED valgrind_hwy_shim.cpp)
  add_test(NAME python_valgrind_leaks
    COMMAND ${SDF_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/valgrind_leaks.py --renders 100
      --preload $<TARGET_FILE:valgrind_hwy_shim>)
  set_tests_properties(python_valgrind_leaks PROPERTIES LABELS "python;leak" TIMEOUT 600
    ENVIRONMENT "${python_env}")
else()
  message(WARNING "valgrind not found: the leak test python_valgrind_leaks is not registered")
endif()
