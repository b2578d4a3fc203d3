// The portable BVH: Embree's SAH builder (rtcBuildBVH) makes a binary tree
// through our callbacks, which is then flattened depth-first into the
// contract's node array (core/bvh.h).
#include <embree3/rtcore.h>

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

#include "host/kernel_geometry.h"
#include "scene/instances.h"

namespace sdf {
namespace {

// The builder's tree, in memory from its thread-local allocator (freed with
// the RTCBVH). A leaf holds the builder's primIDs, which index the items.
struct TreeNode {
  bool leaf;
};
struct TreeInner : TreeNode {
  TreeNode* child[2];
  RTCBounds bounds[2];
};
struct TreeLeaf : TreeNode {
  uint32_t count;
  uint32_t ids[1];  // count entries (allocated past the struct)
};

void* create_inner(RTCThreadLocalAllocator alloc, unsigned int /*child_count*/, void* /*user*/) {
  auto* n = static_cast<TreeInner*>(rtcThreadLocalAlloc(alloc, sizeof(TreeInner), 16));
  n->leaf = false;
  n->child[0] = n->child[1] = nullptr;
  std::memset(n->bounds, 0, sizeof n->bounds);
  return n;
}

void set_children(void* node, void** children, unsigned int count, void* /*user*/) {
  auto* n = static_cast<TreeInner*>(node);
  for (unsigned i = 0; i < count && i < 2; ++i) n->child[i] = static_cast<TreeNode*>(children[i]);
}

void set_bounds(void* node, const RTCBounds** bounds, unsigned int count, void* /*user*/) {
  auto* n = static_cast<TreeInner*>(node);
  for (unsigned i = 0; i < count && i < 2; ++i) n->bounds[i] = *bounds[i];
}

void* create_leaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count, void* /*user*/) {
  size_t bytes = sizeof(TreeLeaf) + (count > 0 ? count - 1 : 0) * sizeof(uint32_t);
  auto* n = static_cast<TreeLeaf*>(rtcThreadLocalAlloc(alloc, bytes, 16));
  n->leaf = true;
  n->count = uint32_t(count);
  for (size_t i = 0; i < count; ++i) n->ids[i] = prims[i].primID;
  return n;
}

bool build_progress(void* user, double /*fraction*/) {
  return user == nullptr || !static_cast<const BuildMonitor*>(user)->cancelled();
}

void put_box(float* dst, const RTCBounds& b) {
  const float v[6] = {b.lower_x, b.lower_y, b.lower_z, b.upper_x, b.upper_y, b.upper_z};
  std::memcpy(dst, v, sizeof v);
}

// Depth-first flattening: a node's children follow it, so the near child's
// subtree is usually close in memory.
struct Flattener {
  const std::vector<uint32_t>& items;
  std::vector<BvhNode>& nodes;
  std::vector<uint32_t>& out_items;

  void leaf_child(BvhNode& node, int c, const TreeLeaf* leaf) {
    node.child[c] = ~int32_t(out_items.size());
    node.count[c] = leaf->count;
    for (uint32_t i = 0; i < leaf->count; ++i) out_items.push_back(items[leaf->ids[i]]);
  }

  uint32_t inner(const TreeInner* t) {
    uint32_t index = uint32_t(nodes.size());
    nodes.push_back(BvhNode{});
    for (int c = 0; c < 2; ++c) {
      put_box(nodes[index].child_bounds + 6 * c, t->bounds[c]);
      const TreeNode* ch = t->child[c];
      if (ch == nullptr) {
        nodes[index].child[c] = -1;
        nodes[index].count[c] = 0u;
      } else if (ch->leaf) {
        leaf_child(nodes[index], c, static_cast<const TreeLeaf*>(ch));
      } else {
        int32_t child = int32_t(inner(static_cast<const TreeInner*>(ch)));
        nodes[index].child[c] = child;  // nodes may have grown: index, not a reference
        nodes[index].count[c] = 0u;
      }
    }
    return index;
  }
};

// One tree over items (boxes: 6 floats each) appended to nodes / out_items;
// returns its root node's index. items must not be empty.
uint32_t append_tree(const std::vector<uint32_t>& items, const std::vector<float>& boxes, float intersection_cost,
                     BuildMonitor* monitor, std::vector<BvhNode>& nodes, std::vector<uint32_t>& out_items) {
  std::vector<RTCBuildPrimitive> prims(items.size());
  for (size_t i = 0; i < items.size(); ++i) {
    const float* b = &boxes[i * 6];
    prims[i] = RTCBuildPrimitive{b[0], b[1], b[2], 0u, b[3], b[4], b[5], uint32_t(i)};
  }
  RTCDevice device = rtcNewDevice(nullptr);
  if (!device) throw std::runtime_error("Embree: cannot create a device for the portable BVH build");
  RTCBVH bvh = rtcNewBVH(device);
  RTCBuildArguments args = rtcDefaultBuildArguments();
  args.buildQuality = RTC_BUILD_QUALITY_MEDIUM;  // HIGH (spatial splits) needs spare primitive capacity
  args.maxBranchingFactor = 2;
  args.maxDepth = SDF_BVH_MAX_DEPTH;  // the traversal's stack holds depth + 1 entries
  args.minLeafSize = 1;
  args.maxLeafSize = 4;
  args.traversalCost = 1.0f;
  args.intersectionCost = intersection_cost;
  args.bvh = bvh;
  args.primitives = prims.data();
  args.primitiveCount = prims.size();
  args.primitiveArrayCapacity = prims.size();
  args.createNode = create_inner;
  args.setNodeChildren = set_children;
  args.setNodeBounds = set_bounds;
  args.createLeaf = create_leaf;
  args.buildProgress = build_progress;
  args.userPtr = monitor;
  void* root = rtcBuildBVH(&args);
  RTCError err = rtcGetDeviceError(device);
  uint32_t root_index = uint32_t(nodes.size());
  try {
    if (build_cancelled(monitor) || err == RTC_ERROR_CANCELLED) throw Cancelled();
    if (!root || err != RTC_ERROR_NONE)
      throw std::runtime_error("Embree: rtcBuildBVH failed for the portable BVH (error " + std::to_string(int(err)) +
                               ")");
    Flattener f{items, nodes, out_items};
    const TreeNode* r = static_cast<const TreeNode*>(root);
    if (r->leaf) {
      // A single leaf: the root holds it as child 0 beside an empty child 1.
      BvhNode node{};
      Bounds all;
      for (size_t i = 0; i < items.size(); ++i) {
        all.grow(make_f3(boxes[i * 6], boxes[i * 6 + 1], boxes[i * 6 + 2]));
        all.grow(make_f3(boxes[i * 6 + 3], boxes[i * 6 + 4], boxes[i * 6 + 5]));
      }
      const float b[6] = {all.lo.x, all.lo.y, all.lo.z, all.hi.x, all.hi.y, all.hi.z};
      std::memcpy(node.child_bounds, b, sizeof b);
      nodes.push_back(node);
      f.leaf_child(nodes[root_index], 0, static_cast<const TreeLeaf*>(r));
      nodes[root_index].child[1] = -1;
      nodes[root_index].count[1] = 0u;
    } else {
      f.inner(static_cast<const TreeInner*>(r));
    }
  } catch (...) {
    rtcReleaseBVH(bvh);
    rtcReleaseDevice(device);
    throw;
  }
  rtcReleaseBVH(bvh);
  rtcReleaseDevice(device);
  return root_index;
}

struct ItemList {
  std::vector<uint32_t> items;
  std::vector<float> boxes;
  Bounds bounds;
  void add(uint32_t item, const float* box) {
    items.push_back(item);
    boxes.insert(boxes.end(), box, box + 6);
    bounds.grow(make_f3(box[0], box[1], box[2]));
    bounds.grow(make_f3(box[3], box[4], box[5]));
  }
};

}  // namespace

void build_portable_bvh(KernelGeometry& g, const PackedScene& packed, BuildMonitor* monitor) {
  enter_phase(monitor, RenderPhase::Bvh);
  std::vector<uint32_t> items;
  std::vector<float> boxes;
  geometry_items(g, packed, items, boxes);
  g.bvh_nodes.clear();
  g.bvh_items.clear();
  // A marched item costs several field evaluations against one box test:
  // the SAH then splits further than for triangles.
  const float cost = g.marched.empty() ? 1.0f : 4.0f;
  if (g.instances.empty()) {
    if (!items.empty()) append_tree(items, boxes, cost, monitor, g.bvh_nodes, g.bvh_items);
    return;
  }
  // Two levels: the world's items and the instances at the top, each
  // instanced mesh's items under their own root.
  KernelData kd{};  // for bvh_item_prim over the host arrays
  g.bind(kd, packed);
  ItemList top;
  std::vector<ItemList> meshes(packed.mesh_instanced.size());
  for (size_t i = 0; i < items.size(); ++i) {
    const int64_t mesh = packed.instanced_mesh(bvh_item_prim(kd, items[i]));
    (mesh < 0 ? top : meshes[size_t(mesh)]).add(items[i], &boxes[i * 6]);
  }
  items.clear();
  boxes.clear();
  for (uint32_t i = 0; i < g.instances.size(); ++i) {
    const KernelInstance& inst = g.instances[i];
    if (inst.mesh >= meshes.size() || meshes[inst.mesh].items.empty()) continue;
    Bounds w = transformed_bounds(meshes[inst.mesh].bounds, inst.to_world);
    const float box[6] = {w.lo.x, w.lo.y, w.lo.z, w.hi.x, w.hi.y, w.hi.z};
    top.add(make_bvh_item(SDF_BVH_ITEM_INSTANCE, i), box);
  }
  if (top.items.empty()) return;
  append_tree(top.items, top.boxes, cost, monitor, g.bvh_nodes, g.bvh_items);  // node 0
  std::vector<uint32_t> roots(meshes.size(), 0u);
  for (size_t m = 0; m < meshes.size(); ++m)
    if (!meshes[m].items.empty())
      roots[m] = append_tree(meshes[m].items, meshes[m].boxes, cost, monitor, g.bvh_nodes, g.bvh_items);
  for (KernelInstance& inst : g.instances)
    if (inst.mesh < roots.size()) inst.bvh_root = roots[inst.mesh];
}

}  // namespace sdf
