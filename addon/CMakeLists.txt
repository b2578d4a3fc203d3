# The Blender add-on's installable zip (add `add_subdirectory(addon)` after bindings/ in the
# top-level CMakeLists.txt):  cmake --build build --target blender_addon_zip
#   -> build/sdf_displace_addon.zip (addon/sdf_displace with the built module in lib/)
if(TARGET sdfdisplace_native)
  set(SDF_ADDON_ZIP ${CMAKE_BINARY_DIR}/sdf_displace_addon.zip CACHE INTERNAL "The add-on zip")
  file(GLOB_RECURSE addon_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sdf_displace/*.py)
  add_custom_command(OUTPUT ${SDF_ADDON_ZIP}
    COMMAND ${SDF_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_zip.py
            --module-dir ${SDF_PYTHON_BUILD_DIR}/sdfdisplace --out ${SDF_ADDON_ZIP}
    DEPENDS sdfdisplace_native sdfdisplace_python ${addon_sources} ${CMAKE_CURRENT_SOURCE_DIR}/make_zip.py
    COMMENT "Blender add-on zip: ${SDF_ADDON_ZIP}")
  add_custom_target(blender_addon_zip DEPENDS ${SDF_ADDON_ZIP})
endif()
