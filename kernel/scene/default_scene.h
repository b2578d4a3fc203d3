// The built-in scene, generated in code so the renderer works without any
// files: a smooth head-like clay model on a large floor, lit by a sun and sky.
#pragma once
#include "scene/scene.h"

namespace sdf {

// Units: the model is about 2 units tall (Suzanne-sized), centred on x = z = 0
// and resting on the floor at y = 0, facing +Z (Y up). At this size the
// displacement defaults (scale 0.01, frequency 40: a period of about 0.16) give
// a dozen bumps across the model. Mesh 0 is the model (20,480 triangles,
// smooth vertex normals, displaced), mesh 1 the floor (60 x 60 units, two
// triangles, not displaced). Materials: 0 warm clay (roughness 0.5), 1 neutral
// grey. Includes the default sun and sky and a three-quarter camera.
Scene make_default_scene();

// The model alone (positions, normals, material id 0), at the same place as in
// make_default_scene; subdivision levels of the underlying icosphere (each
// level x4 triangles, 20 * 4^levels).
Mesh make_default_model(int levels = 5);

}  // namespace sdf
