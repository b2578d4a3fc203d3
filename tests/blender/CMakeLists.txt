# The Blender add-on's tests (addon/sdf_displace).
#   blender.helpers          plain pytest: the helpers that need neither bpy nor the module
#   blender.engine/export/lights/compare/zip/bad_input   pytest inside headless Blender (run_in_blender.py)
#     with the add-on enabled from the clone (BLENDER_USER_SCRIPTS=<clone>/addon, whose
#     addons/sdf_displace links to the add-on) and the module from this build tree.
if(DEFINED SDF_PYTHON_EXECUTABLE)
  set(sdf_blender_python ${SDF_PYTHON_EXECUTABLE})
else()
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(sdf_blender_python ${Python3_EXECUTABLE})
endif()
set(here ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME blender.helpers
  COMMAND ${sdf_blender_python} -m pytest -q -p no:cacheprovider ${here}/test_helpers.py)
set_tests_properties(blender.helpers PROPERTIES LABELS blender TIMEOUT 120)

find_program(SDF_BLENDER_EXECUTABLE blender)
if(NOT SDF_BLENDER_EXECUTABLE)
  message(WARNING "blender not found: the headless Blender tests are not registered (make deps-test installs it)")
elseif(NOT TARGET sdfdisplace_native)
  message(WARNING "the Python module is not built (SDF_BUILD_PYTHON=OFF): the Blender tests are not registered")
else()
  foreach(name engine export lights compare zip bad_input)
    add_test(NAME blender.${name}
      COMMAND ${SDF_BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1 --addons sdf_displace
              --python ${here}/run_in_blender.py -- ${here}/test_bpy_${name}.py)
    set_tests_properties(blender.${name} PROPERTIES LABELS blender TIMEOUT 300
      ENVIRONMENT "BLENDER_USER_SCRIPTS=${CMAKE_SOURCE_DIR}/addon;SDF_DISPLACE_MODULE_DIR=${SDF_PYTHON_BUILD_DIR}")
  endforeach()
endif()
