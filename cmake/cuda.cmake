# SDF_CUDA (default: on when nvcc is found): the CUDA device, kernel/device/cuda.
# The build needs only nvcc, never a GPU; without one the device reports so
# when asked for. Included from the top-level CMakeLists.txt, so
# enable_language(CUDA) here is at top-level scope, as CMake requires.
include(CheckLanguage)
check_language(CUDA)
set(SDF_CUDA_DEFAULT OFF)
if(CMAKE_CUDA_COMPILER)
  set(SDF_CUDA_DEFAULT ON)
endif()
option(SDF_CUDA "Build the CUDA device (needs nvcc)" ${SDF_CUDA_DEFAULT})
# ON (default): keep multiplies and adds separately rounded, as the CPU build
# (SSE, no FMA) does, so GPU and CPU agree to the last bit wherever the math
# library does (sqrt and division are IEEE on both; sinf and friends are not).
option(SDF_CUDA_NO_FMAD "Compile the CUDA kernels with --fmad=false" ON)
if(SDF_CUDA AND NOT CMAKE_CUDA_COMPILER)
  message(FATAL_ERROR "SDF_CUDA is ON but no CUDA compiler was found: put nvcc on PATH, set "
                      "CMAKE_CUDA_COMPILER=/usr/local/cuda/bin/nvcc, or use -DSDF_CUDA=OFF")
endif()
if(SDF_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/kernel/device/cuda/CMakeLists.txt)
  # Ampere (sm_80, whose code also runs on sm_86 / sm_89) and Hopper (sm_90);
  # newer GPUs JIT the compute_90 PTX. "native" would fail on a machine
  # without a GPU (scripts/gpu-check.sh passes it where there is one).
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES "80;90")
  endif()
  set(CMAKE_CUDA_STANDARD 17)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  add_subdirectory(kernel/device/cuda)
  message(STATUS "CUDA device: on (nvcc ${CMAKE_CUDA_COMPILER_VERSION}, architectures ${CMAKE_CUDA_ARCHITECTURES})")
else()
  set(SDF_CUDA OFF)
endif()
