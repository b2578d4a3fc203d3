# The CUDA device. Two targets so that nvcc compiles only the kernels, with
# nothing but the core on its include path (no TBB, Embree or OIIO flags),
# and the host side is plain C++ against the CUDA runtime's C API.

# The top-level add_compile_options (-Wall ..., -msse4.1, sanitizers) are
# host compiler flags: hand them to nvcc through -Xcompiler for its host pass.
get_directory_property(SDF_DIRECTORY_OPTIONS COMPILE_OPTIONS)
set(SDF_CXX_ONLY_OPTIONS)
foreach(opt IN LISTS SDF_DIRECTORY_OPTIONS)
  list(APPEND SDF_CXX_ONLY_OPTIONS "$<$<COMPILE_LANGUAGE:CXX>:${opt}>" "$<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=${opt}>")
endforeach()
set_directory_properties(PROPERTIES COMPILE_OPTIONS "${SDF_CXX_ONLY_OPTIONS}")

add_library(sdf_device_cuda_kernels STATIC cuda_kernels.cu)
target_link_libraries(sdf_device_cuda_kernels PRIVATE sdf_core CUDA::cudart)
if(SDF_CUDA_NO_FMAD)
  target_compile_options(sdf_device_cuda_kernels PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()

add_library(sdf_device_cuda STATIC cuda_device.cpp cuda_frame.cpp cuda_memory.cpp)
# cuda_device.h is plain C++: the CUDA headers stay private to this target.
target_link_libraries(sdf_device_cuda PUBLIC sdf_host PRIVATE CUDA::cudart sdf_device_cuda_kernels)
