# SDF_METAL (Apple platforms only, default on there): the Metal device,
# kernel/device/metal. Elsewhere only the MSL portability check runs
# (tests/portability).
set(SDF_METAL_DEFAULT OFF)
if(APPLE)
  set(SDF_METAL_DEFAULT ON)
endif()
option(SDF_METAL "Build the Metal device (Apple platforms)" ${SDF_METAL_DEFAULT})
if(SDF_METAL AND NOT APPLE)
  message(FATAL_ERROR "SDF_METAL needs an Apple platform (Metal.framework); use -DSDF_METAL=OFF")
endif()
if(SDF_METAL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/kernel/device/metal/CMakeLists.txt)
  add_subdirectory(kernel/device/metal)
else()
  set(SDF_METAL OFF)
endif()
