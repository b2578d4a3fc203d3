cmake_minimum_required(VERSION 3.25)
project(sdfdisplace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SDF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SDF_BUILD_PYTHON "Build the sdfdisplace Python module" ON)
option(SDF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SDF_FUZZ "Build the libFuzzer scene-loader target (clang only; see fuzz/)" OFF)

# Host compiler flags only: nvcc (kernel/device/cuda) takes its own.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>
  $<$<COMPILE_LANGUAGE:CXX>:-Wno-unused-parameter>)

# The fractal noises run their octaves in SIMD lanes (kernel/core/lanes.h).
# With SSE4.1 (x86-64 CPUs since 2008) the lanes' 32-bit multiplies and
# selects are single instructions, and fbm renders 10-16% faster than with
# the SSE2 baseline; the float results are the same (SSE4.1 has no FMA).
# On by default where the building machine has it, as it runs what it builds.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS -msse4.1)
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"sse4.1\") ? 0 : 1; }"
    SDF_HOST_HAS_SSE41)
  unset(CMAKE_REQUIRED_FLAGS)
  option(SDF_SSE41 "Compile for SSE4.1 (x86-64)" ${SDF_HOST_HAS_SSE41})
  if(SDF_SSE41)
    add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-msse4.1>)
  endif()
endif()
if(SDF_SANITIZE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=address,undefined>
    $<$<COMPILE_LANGUAGE:CXX>:-fno-omit-frame-pointer> $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=undefined>)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO target names a non-existent /usr/include/opencv4 (see platform notes).
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "/usr/include" INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "")
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The layers, each a target that links only the ones below it (the arrows
# run down; scripts/check_layers.py, run by ctest, checks the includes):
#   core (header-only, every device) <- scene <- host <- io
#                                               host <- device_cpu, device_cuda <- session
add_library(sdf_core INTERFACE)
target_include_directories(sdf_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/kernel)

# Scene description, loading and packing into the kernel's primitives.
file(GLOB SDF_SCENE_SOURCES CONFIGURE_DEPENDS kernel/scene/*.cpp)
add_library(sdf_scene STATIC ${SDF_SCENE_SOURCES})
target_link_libraries(sdf_scene PUBLIC sdf_core TBB::tbb TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO
  nlohmann_json::nlohmann_json)

# Host orchestration: render settings and results, the kernel contract's
# arrays (kernel data, geometry, the portable BVH built with Embree's builder).
file(GLOB SDF_HOST_SOURCES CONFIGURE_DEPENDS kernel/host/*.cpp)
add_library(sdf_host STATIC ${SDF_HOST_SOURCES})
target_link_libraries(sdf_host PUBLIC sdf_scene embree TBB::tbb)

# Image files of rendered results.
file(GLOB SDF_IO_SOURCES CONFIGURE_DEPENDS kernel/io/*.cpp)
add_library(sdf_io STATIC ${SDF_IO_SOURCES})
target_link_libraries(sdf_io PUBLIC sdf_host OpenImageIO::OpenImageIO)

# CPU devices: Embree (the default) and the portable BVH traversal.
file(GLOB SDF_DEVICE_CPU_SOURCES CONFIGURE_DEPENDS kernel/device/cpu/*.cpp)
add_library(sdf_device_cpu STATIC ${SDF_DEVICE_CPU_SOURCES})
target_link_libraries(sdf_device_cpu PUBLIC sdf_host embree TBB::tbb)

include(cmake/cuda.cmake)  # SDF_CUDA: the sdf_device_cuda target
include(cmake/metal.cmake) # SDF_METAL (Apple only): the sdf_device_metal target

# Sessions: build once, render many, on the device the settings name.
file(GLOB SDF_SESSION_SOURCES CONFIGURE_DEPENDS kernel/session/*.cpp)
add_library(sdf_session STATIC ${SDF_SESSION_SOURCES})
target_link_libraries(sdf_session PUBLIC sdf_device_cpu)
if(SDF_CUDA)
  target_link_libraries(sdf_session PUBLIC sdf_device_cuda)
  target_compile_definitions(sdf_session PRIVATE SDF_HAVE_CUDA=1)
endif()
if(SDF_METAL)
  target_link_libraries(sdf_session PUBLIC sdf_device_metal)
  target_compile_definitions(sdf_session PRIVATE SDF_HAVE_METAL=1)
endif()

# Everything a program links: the CLI, the Python module and the tests.
add_library(sdf_kernel INTERFACE)
target_link_libraries(sdf_kernel INTERFACE sdf_session sdf_io)

# Command-line program.
file(GLOB SDF_APP_SOURCES CONFIGURE_DEPENDS kernel/app/*.cpp bench/*.cpp)
add_executable(sdfdisplace_cli ${SDF_APP_SOURCES})
set_target_properties(sdfdisplace_cli PROPERTIES OUTPUT_NAME sdfdisplace)
target_link_libraries(sdfdisplace_cli PRIVATE sdf_kernel CLI11::CLI11)
target_include_directories(sdfdisplace_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sdfdisplace_cli PRIVATE
  SDF_DEFAULT_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data/models")

if(SDF_BUILD_PYTHON)
  add_subdirectory(bindings)
  add_subdirectory(addon)  # target blender_addon_zip
endif()

if(SDF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SDF_FUZZ)
  add_subdirectory(fuzz)
endif()
