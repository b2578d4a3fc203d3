# The Metal device (Apple platforms only; cmake/metal.cmake adds this
# directory when SDF_METAL is on). Not built or run on the Linux machines
# this was written on: tests/portability/msl type-checks sdf_kernels.metal
# there, and nothing checks this file or metal_device.mm.
enable_language(OBJCXX)
find_program(SDF_XCRUN xcrun REQUIRED)

# sdf_kernels.metal -> .air -> .metallib with Apple's compiler. Fast math
# off: the core's bounds and NaN guards (!(x > 0)) assume IEEE arithmetic.
# MSL 3.0 is what the MSL check compiles against (__METAL_VERSION__ 300).
set(SDF_METAL_AIR ${CMAKE_CURRENT_BINARY_DIR}/sdf_kernels.air)
set(SDF_METAL_LIB ${CMAKE_CURRENT_BINARY_DIR}/sdf_kernels.metallib)
file(GLOB SDF_CORE_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernel/core/*.h)
add_custom_command(OUTPUT ${SDF_METAL_AIR}
  COMMAND ${SDF_XCRUN} -sdk macosx metal -std=metal3.0 -fno-fast-math -Wall
    -I ${PROJECT_SOURCE_DIR}/kernel -c ${CMAKE_CURRENT_SOURCE_DIR}/sdf_kernels.metal -o ${SDF_METAL_AIR}
  DEPENDS sdf_kernels.metal metal_bindings.h ${SDF_CORE_HEADERS}
  COMMENT "Compiling the Metal kernels (sdf_kernels.metal)")
add_custom_command(OUTPUT ${SDF_METAL_LIB}
  COMMAND ${SDF_XCRUN} -sdk macosx metallib ${SDF_METAL_AIR} -o ${SDF_METAL_LIB}
  DEPENDS ${SDF_METAL_AIR}
  COMMENT "Linking sdf_kernels.metallib")
add_custom_target(sdf_metal_kernels DEPENDS ${SDF_METAL_LIB})

add_library(sdf_device_metal STATIC metal_device.mm)
add_dependencies(sdf_device_metal sdf_metal_kernels)
set_source_files_properties(metal_device.mm PROPERTIES COMPILE_OPTIONS "-fobjc-arc")
target_compile_definitions(sdf_device_metal PRIVATE SDF_METAL_LIBRARY="${SDF_METAL_LIB}")
target_link_libraries(sdf_device_metal PUBLIC sdf_host "-framework Metal" "-framework Foundation")
