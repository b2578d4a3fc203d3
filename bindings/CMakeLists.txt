# The sdfdisplace Python package: the native extension sdfdisplace._native
# (pybind11) plus the pure-Python files, laid out in <build>/python/sdfdisplace
# so that PYTHONPATH=<build>/python imports it straight from the build tree.
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

set(SDF_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "Build-tree directory to put on PYTHONPATH")
set(SDF_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "The interpreter the module is built for")
set(SDF_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
  CACHE STRING "Install directory of the sdfdisplace package, relative to CMAKE_INSTALL_PREFIX")
set(package_dir ${SDF_PYTHON_BUILD_DIR}/sdfdisplace)

file(GLOB SDF_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no LTO (the hot code is in sdf_kernel, which is not LTO-built) and a quicker link.
pybind11_add_module(sdfdisplace_native MODULE NO_EXTRAS ${SDF_BINDING_SOURCES})
target_link_libraries(sdfdisplace_native PRIVATE sdf_kernel)
target_compile_definitions(sdfdisplace_native PRIVATE SDF_VERSION_STRING="${PROJECT_VERSION}")
set_target_properties(sdfdisplace_native PROPERTIES OUTPUT_NAME _native LIBRARY_OUTPUT_DIRECTORY ${package_dir})

# The pure-Python files, copied next to the extension on every build.
set(python_files __init__.py __init__.pyi py.typed)
set(python_outputs)
foreach(f IN LISTS python_files)
  add_custom_command(OUTPUT ${package_dir}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/python/sdfdisplace/${f}
            ${package_dir}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/sdfdisplace/${f})
  list(APPEND python_outputs ${package_dir}/${f})
endforeach()
add_custom_target(sdfdisplace_python ALL DEPENDS ${python_outputs})
add_dependencies(sdfdisplace_native sdfdisplace_python)

# cmake --install <build> --prefix /usr/local  ->  /usr/local/lib/python3.11/dist-packages/sdfdisplace
install(TARGETS sdfdisplace_native LIBRARY DESTINATION ${SDF_PYTHON_INSTALL_DIR}/sdfdisplace COMPONENT python)
list(TRANSFORM python_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/python/sdfdisplace/)
install(FILES ${python_files} DESTINATION ${SDF_PYTHON_INSTALL_DIR}/sdfdisplace COMPONENT python)
