// libFuzzer target for the glTF loader: arbitrary bytes as a .gltf/.glb in
// memory. A SceneError (or any std::exception) is the expected outcome for
// garbage; only crashes, sanitizer reports, timeouts and out-of-memory count.
// External files are resolved against fuzz/ext_dir (see CMakeLists.txt) so the
// URI policy is exercised too.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"

#ifndef SDF_FUZZ_BASE_DIR
#define SDF_FUZZ_BASE_DIR ""
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    sdf::Scene scene = sdf::load_gltf_from_memory(data, size, "fuzz.glb", SDF_FUZZ_BASE_DIR);
    for (sdf::Mesh& m : scene.meshes) sdf::drop_bad_triangles(m);
    (void)scene.bounds();
  } catch (const std::exception&) {
  }
  return 0;
}
