# SDF_CUDA (default: on when nvcc is found): the CUDA device, kernel/device/cuda.
# The build needs only nvcc, never a GPU; without one the device reports so
# when asked for.
include(CheckLanguage)
check_language(CUDA)
set(SDF_CUDA_DEFAULT OFF)
if(CMAKE_CUDA_COMPILER)
  set(SDF_CUDA_DEFAULT ON)
endif()
option(SDF_CUDA "Build the CUDA device (needs nvcc)" ${SDF_CUDA_DEFAULT})
if(SDF_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/kernel/device/cuda/CMakeLists.txt)
  add_subdirectory(kernel/device/cuda)
else()
  set(SDF_CUDA OFF)
endif()
