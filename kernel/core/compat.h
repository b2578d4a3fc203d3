// Qualifier macros so the core headers compile unchanged as C++17, CUDA and
// Metal Shading Language. Algorithms never use #ifdef; only this file does.
#pragma once

#if defined(__METAL_VERSION__)
#  include <metal_stdlib>
using namespace metal;
#  define SDF_DEVICE inline
#  define SDF_GLOBAL device
#  define SDF_CONSTANT constant
#  define SDF_PRIVATE thread
#  define SDF_KERNEL_GPU 1
typedef uint uint32_t;
typedef int int32_t;
#elif defined(__CUDACC__)
#  define SDF_DEVICE __host__ __device__ inline
#  define SDF_GLOBAL
#  define SDF_CONSTANT __constant__
// Core tables are const and statically initialised, so the host shadow copy
// nvcc keeps holds the same values: reading it from host code is correct.
#  pragma nv_diag_suppress 20091
#  define SDF_PRIVATE
#  define SDF_KERNEL_GPU 1
#  define SDF_KERNEL_CUDA 1
#  include <stdint.h>
#else
#  include <cmath>
#  include <cstdint>
#  define SDF_DEVICE inline
#  define SDF_GLOBAL
#  define SDF_CONSTANT
#  define SDF_PRIVATE
#  define SDF_KERNEL_CPU 1
#endif
