// tinygltf compiled into the fuzzer itself (instrumented, so libFuzzer sees
// its coverage) instead of Debian's shared library. Debian ships no stb
// headers (TINYGLTF_NO_STB_IMAGE, set for the whole target): images go through
// the loader's own OpenImageIO callback, as in the real build.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
