// What `sdfdisplace bench` renders, shared by its ratio table (bench.cpp)
// and its time-to-first-pixel table (ttfp.cpp): the cases, their
// displacement scaled to a model's bounding-box diagonal, and the process
// memory readings.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "host/render.h"
#include "scene/scene.h"

namespace sdf::bench {

struct BenchCase {
  std::string name;
  RenderMode mode;
  std::string op;   // "none", an operator's name, or "map" (surface space, the bench's height map)
  float amplitude;  // fraction of the bounding-box diagonal
};

const std::vector<BenchCase>& bench_cases();
std::vector<std::string> bench_case_names();
// Whether `c` is in `names` (empty: every case is).
bool case_selected(const BenchCase& c, const std::vector<std::string>& names);

DisplacementParams case_displacement(const BenchCase& c, float diagonal);
SurfaceDisplacement case_surface(const BenchCase& c, float diagonal);

// Meshes without UVs get a planar projection of the scene's box (x, y) for
// the height-map cases.
void add_planar_uvs(Scene& scene);
// Flat subdivision of every mesh, as many levels as keep it at or below
// 5/4 of `target` triangles.
void subdivide_to(Scene& scene, size_t target);

// Resident memory now and its peak since the last reset, in bytes (Linux).
size_t rss_bytes();
size_t peak_rss_bytes();
void reset_peak_rss();

double median(std::vector<double> v);

// Writes a report's JSON text to path (std::runtime_error naming it when it cannot).
void write_json(const std::string& path, const std::string& text);

}  // namespace sdf::bench
