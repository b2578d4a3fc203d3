// `sdfdisplace bench --ttfp` (ttfp.cpp).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace sdf::bench {

struct TtfpOptions {
  std::string models_dir;
  size_t triangles = 1000000;      // Suzanne is subdivided to about this many
  int runs = 3;
  int threads = 0;
  std::vector<std::string> cases;  // empty: all (triangles mode always runs: it is the reference)
  std::string json_path;
  bool compact_shell = false;  // RenderSettings::compact_shell for every case
  bool lazy_build = true;      // RenderSettings::lazy_build for every case (the product default)
};

int run_ttfp(const TtfpOptions& o);

}  // namespace sdf::bench
