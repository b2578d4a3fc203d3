// `sdfdisplace bench --instances` (instancing.cpp).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace sdf::bench {

struct InstancingOptions {
  std::string models_dir;
  std::string size = "320x240";
  int runs = 3;
  int threads = 0;
  std::string device = "embree";
  std::vector<int> counts = {1, 10, 100, 1000, 10000};
  size_t mesh_triangles = 3872;                  // Suzanne subdivided to about this many
  size_t max_realized_triangles = size_t(4) << 20;  // realized copies only up to this many triangles
  std::string json_path;
};

int run_instancing(const InstancingOptions& o);

}  // namespace sdf::bench
