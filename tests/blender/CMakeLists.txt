# The Blender add-on's tests (addon/sdf_displace).
#   blender.helpers          plain pytest: the helpers that need neither bpy nor the module
#   blender.<name>           pytest inside Debian's headless Blender 3.4 (run_in_blender.py)
#   bpy5.<name>              the same tests inside Blender 5 as a Python module (SDF_BPY_PYTHON:
#                            the interpreter of scripts/bpy-venv.sh's environment)
#     with the add-on enabled from the clone (BLENDER_USER_SCRIPTS=<clone>/addon, whose
#     addons/sdf_displace links to the add-on) and the module from this build tree.
set(SDF_BPY_PYTHON "" CACHE FILEPATH "Python of a virtual environment with the bpy module (scripts/bpy-venv.sh)")
set(sdf_blender_tests engine final_render world scene export lights compare zip bad_input viewport height textures instances)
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
  foreach(name ${sdf_blender_tests})
    add_test(NAME blender.${name}
      COMMAND ${SDF_BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1 --addons sdf_displace
              --python ${here}/run_in_blender.py -- ${here}/test_bpy_${name}.py)
    set_tests_properties(blender.${name} PROPERTIES LABELS blender TIMEOUT 300
      ENVIRONMENT "BLENDER_USER_SCRIPTS=${CMAKE_SOURCE_DIR}/addon;SDF_DISPLACE_MODULE_DIR=${SDF_PYTHON_BUILD_DIR}")
  endforeach()
endif()

# The Rendered viewport in a real window: Blender under xvfb-run (llvmpipe GL) runs
# scripts/blender_gui_probe.py; plain pytest checks what it drew and timed.
find_program(SDF_XVFB_RUN xvfb-run)
if(SDF_BLENDER_EXECUTABLE AND SDF_XVFB_RUN AND TARGET sdfdisplace_native)
  add_test(NAME blender.viewport_gui
    COMMAND ${sdf_blender_python} -m pytest -q -p no:cacheprovider ${here}/test_gui_viewport.py)
  set_tests_properties(blender.viewport_gui PROPERTIES LABELS blender TIMEOUT 120
    ENVIRONMENT "BLENDER_USER_SCRIPTS=${CMAKE_SOURCE_DIR}/addon;SDF_DISPLACE_MODULE_DIR=${SDF_PYTHON_BUILD_DIR}")
elseif(SDF_BLENDER_EXECUTABLE)
  message(STATUS "xvfb-run not found: blender.viewport_gui is not registered (scripts/install-deps.sh --with-blender)")
endif()

if(SDF_BPY_PYTHON AND TARGET sdfdisplace_native)
  foreach(name ${sdf_blender_tests})
    add_test(NAME bpy5.${name}
      COMMAND ${SDF_BPY_PYTHON} ${here}/run_in_blender.py -- ${here}/test_bpy_${name}.py)
    set_tests_properties(bpy5.${name} PROPERTIES LABELS "blender;bpy5" TIMEOUT 300
      ENVIRONMENT "BLENDER_USER_SCRIPTS=${CMAKE_SOURCE_DIR}/addon;SDF_DISPLACE_MODULE_DIR=${SDF_PYTHON_BUILD_DIR}")
  endforeach()
elseif(NOT SDF_BPY_PYTHON)
  message(STATUS "SDF_BPY_PYTHON not set: the Blender 5 (bpy module) tests are not registered (make test sets it)")
endif()

find_program(SDF_OIIOTOOL oiiotool)
if(SDF_BLENDER_EXECUTABLE AND SDF_OIIOTOOL AND TARGET sdfdisplace_native)
  add_test(NAME blender.flamenco
    COMMAND ${sdf_blender_python} -m pytest -q -p no:cacheprovider ${here}/test_flamenco.py)
  set_tests_properties(blender.flamenco PROPERTIES LABELS blender TIMEOUT 600
    ENVIRONMENT "SDF_DISPLACE_MODULE_DIR=${SDF_PYTHON_BUILD_DIR}")
endif()
