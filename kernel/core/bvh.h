// The portable BVH of the kernel contract: a binary tree built on the host
// (host/portable_bvh.cpp, Embree's SAH builder) and flattened into one node
// array that every non-Embree device traverses with the same core code
// (scene_intersect.h).
//
// Node layout (64 bytes, one cache line). Both children's boxes sit in the
// parent so that one load tests both and orders them near-first:
//   child_bounds[6c .. 6c + 2]  child c's box, lo x y z
//   child_bounds[6c + 3 .. 6c + 5]  its hi x y z
//   child[c] >= 0   an inner node: index into bvh_nodes
//   child[c] <  0   a leaf: its entries are bvh_items[~child[c] .. ~child[c] + count[c])
//   count[c]        the leaf's entry count (0 for an inner child; an empty
//                   leaf, count 0, pads a root with a single child)
// The root is node 0; an instanced mesh's tree is a subtree of its own,
// rooted at its KernelInstance::bvh_root, reached only through instance items. Plain floats, no float3: the layout is the same in C++,
// CUDA and MSL (kernel/core/layout.h asserts it).
//
// Items name what a leaf entry intersects: the kind in the top three bits, an
// index below.
#pragma once
#include "compat.h"

#define SDF_BVH_ITEM_PIECE 0u     // shell piece index (the fast path)
#define SDF_BVH_ITEM_PRIM 1u      // displaced prim marched whole (reference strategy, sphere and box DE)
#define SDF_BVH_ITEM_TRIANGLE 2u  // plain triangle prim, closed form
#define SDF_BVH_ITEM_SURFACE 3u   // surface-space prism (surface_prism.h)
#define SDF_BVH_ITEM_INSTANCE 4u  // instance (instance.h): the top level's entry into a mesh's own BVH
#define SDF_BVH_ITEM_SHIFT 29
#define SDF_BVH_ITEM_INDEX_MASK 0x1fffffffu
// Deepest path the traversal's stack holds. The host builder caps the tree
// depth below it (SAH trees over a million boxes are about 40 deep).
#define SDF_BVH_STACK_SIZE 64
#define SDF_BVH_MAX_DEPTH 60

struct BvhNode {
  float child_bounds[12];
  int32_t child[2];
  uint32_t count[2];
};

SDF_DEVICE uint32_t make_bvh_item(uint32_t kind, uint32_t index) { return kind << SDF_BVH_ITEM_SHIFT | index; }
SDF_DEVICE uint32_t bvh_item_kind(uint32_t item) { return item >> SDF_BVH_ITEM_SHIFT; }
SDF_DEVICE uint32_t bvh_item_index(uint32_t item) { return item & SDF_BVH_ITEM_INDEX_MASK; }
