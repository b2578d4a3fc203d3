// The kernel contract's layouts, asserted with the same numbers in every
// language the core compiles as (C++17, CUDA, MSL): a host fills these
// structs and a device reads the bytes, so a size or an offset that differs
// between two compilers is a silent misread. The classic cause is float3
// (12 bytes in C++, 16 and 16-aligned in MSL): no struct asserted here may
// hold one, and a float3 put into one fails these asserts under the MSL check
// (tests/portability/msl). float4 members (ShellPiece::planes) are 16 bytes
// everywhere; their alignment differs (4 in C++, 16 on GPUs) but every struct
// holding them is a multiple of 16 bytes, so sizes and offsets agree.
//
// Included by the host code that fills the contract (kernel_data_builder.cpp),
// the CUDA and MSL portability checks and the Metal kernels. Regenerate the
// numbers only with a layout change that every device follows.
#pragma once
#include "bvh.h"
#include "kernel_data.h"
#include "primitive_intersect.h"
#include "shell_piece.h"

#define SDF_ASSERT_SIZE(T, n) static_assert(sizeof(T) == n, #T " is " #n " bytes in every language")
#define SDF_ASSERT_OFFSET(T, f, n) static_assert(SDF_OFFSETOF(T, f) == n, #T "::" #f " is at byte " #n)

SDF_ASSERT_SIZE(PackedPrimitive, 64);
SDF_ASSERT_OFFSET(PackedPrimitive, v0, 0);
SDF_ASSERT_OFFSET(PackedPrimitive, v1, 12);
SDF_ASSERT_OFFSET(PackedPrimitive, v2, 24);
SDF_ASSERT_OFFSET(PackedPrimitive, n0, 36);
SDF_ASSERT_OFFSET(PackedPrimitive, n1, 40);
SDF_ASSERT_OFFSET(PackedPrimitive, n2, 44);
SDF_ASSERT_OFFSET(PackedPrimitive, base_color, 48);
SDF_ASSERT_OFFSET(PackedPrimitive, rough_metal, 52);
SDF_ASSERT_OFFSET(PackedPrimitive, emission, 56);
SDF_ASSERT_OFFSET(PackedPrimitive, flags, 60);

SDF_ASSERT_SIZE(ShellPiece, 96);
SDF_ASSERT_OFFSET(ShellPiece, planes, 0);
SDF_ASSERT_OFFSET(ShellPiece, owner, 64);
SDF_ASSERT_OFFSET(ShellPiece, more_planes, 68);
SDF_ASSERT_OFFSET(ShellPiece, plane_count, 72);
SDF_ASSERT_OFFSET(ShellPiece, kind, 76);
SDF_ASSERT_OFFSET(ShellPiece, slab_lo, 80);
SDF_ASSERT_OFFSET(ShellPiece, slab_hi, 84);
SDF_ASSERT_OFFSET(ShellPiece, back_lo, 88);
SDF_ASSERT_OFFSET(ShellPiece, back_hi, 92);

SDF_ASSERT_SIZE(OctaveTable, 392);
SDF_ASSERT_OFFSET(OctaveTable, shift_x, 0);
SDF_ASSERT_OFFSET(OctaveTable, shift_y, 64);
SDF_ASSERT_OFFSET(OctaveTable, shift_z, 128);
SDF_ASSERT_OFFSET(OctaveTable, seed_hash, 192);
SDF_ASSERT_OFFSET(OctaveTable, freq, 256);
SDF_ASSERT_OFFSET(OctaveTable, weight, 320);
SDF_ASSERT_OFFSET(OctaveTable, norm, 384);
SDF_ASSERT_OFFSET(OctaveTable, count, 388);

SDF_ASSERT_SIZE(KernelLight, 92);
SDF_ASSERT_OFFSET(KernelLight, type, 0);
SDF_ASSERT_OFFSET(KernelLight, position, 4);
SDF_ASSERT_OFFSET(KernelLight, direction, 16);
SDF_ASSERT_OFFSET(KernelLight, emission, 28);
SDF_ASSERT_OFFSET(KernelLight, radius, 40);
SDF_ASSERT_OFFSET(KernelLight, cos_inner, 44);
SDF_ASSERT_OFFSET(KernelLight, cos_outer, 48);
SDF_ASSERT_OFFSET(KernelLight, sun_one_minus_cos, 52);
SDF_ASSERT_OFFSET(KernelLight, u_axis, 56);
SDF_ASSERT_OFFSET(KernelLight, v_axis, 68);
SDF_ASSERT_OFFSET(KernelLight, area, 80);
SDF_ASSERT_OFFSET(KernelLight, spread_tan_half, 84);
SDF_ASSERT_OFFSET(KernelLight, spread_norm, 88);

SDF_ASSERT_SIZE(KernelCamera, 100);
SDF_ASSERT_OFFSET(KernelCamera, position, 0);
SDF_ASSERT_OFFSET(KernelCamera, right, 12);
SDF_ASSERT_OFFSET(KernelCamera, up, 24);
SDF_ASSERT_OFFSET(KernelCamera, forward, 36);
SDF_ASSERT_OFFSET(KernelCamera, tan_half_fov_y, 48);
SDF_ASSERT_OFFSET(KernelCamera, aspect, 52);
SDF_ASSERT_OFFSET(KernelCamera, shift_x, 56);
SDF_ASSERT_OFFSET(KernelCamera, shift_y, 60);
SDF_ASSERT_OFFSET(KernelCamera, clip_near, 64);
SDF_ASSERT_OFFSET(KernelCamera, clip_far, 68);
SDF_ASSERT_OFFSET(KernelCamera, projection, 72);
SDF_ASSERT_OFFSET(KernelCamera, ortho_half_height, 76);
SDF_ASSERT_OFFSET(KernelCamera, aperture_radius, 80);
SDF_ASSERT_OFFSET(KernelCamera, focus_distance, 84);
SDF_ASSERT_OFFSET(KernelCamera, aperture_blades, 88);
SDF_ASSERT_OFFSET(KernelCamera, aperture_rotation, 92);
SDF_ASSERT_OFFSET(KernelCamera, inv_aperture_ratio, 96);

SDF_ASSERT_SIZE(KernelFilm, 28);
SDF_ASSERT_OFFSET(KernelFilm, filter_type, 0);
SDF_ASSERT_OFFSET(KernelFilm, filter_width, 4);
SDF_ASSERT_OFFSET(KernelFilm, exposure_scale, 8);
SDF_ASSERT_OFFSET(KernelFilm, mist_start, 12);
SDF_ASSERT_OFFSET(KernelFilm, mist_inv_depth, 16);
SDF_ASSERT_OFFSET(KernelFilm, mist_falloff, 20);
SDF_ASSERT_OFFSET(KernelFilm, transparent, 24);

SDF_ASSERT_SIZE(KernelEmitters, 32);
SDF_ASSERT_OFFSET(KernelEmitters, prims, 0);
SDF_ASSERT_OFFSET(KernelEmitters, cdf, 8);
SDF_ASSERT_OFFSET(KernelEmitters, count, 16);
SDF_ASSERT_OFFSET(KernelEmitters, total_weight, 20);
SDF_ASSERT_OFFSET(KernelEmitters, exclude_flags, 24);

SDF_ASSERT_SIZE(KernelEnvironment, 96);
SDF_ASSERT_OFFSET(KernelEnvironment, color, 0);
SDF_ASSERT_OFFSET(KernelEnvironment, strength, 12);
SDF_ASSERT_OFFSET(KernelEnvironment, pixels, 16);
SDF_ASSERT_OFFSET(KernelEnvironment, marginal, 24);
SDF_ASSERT_OFFSET(KernelEnvironment, conditional, 32);
SDF_ASSERT_OFFSET(KernelEnvironment, width, 40);
SDF_ASSERT_OFFSET(KernelEnvironment, height, 44);
SDF_ASSERT_OFFSET(KernelEnvironment, inv_mean_weight, 48);
SDF_ASSERT_OFFSET(KernelEnvironment, sampled, 52);
SDF_ASSERT_OFFSET(KernelEnvironment, rotation, 56);
SDF_ASSERT_OFFSET(KernelEnvironment, rotated, 92);

SDF_ASSERT_SIZE(DisplacementParams, 40);
SDF_ASSERT_OFFSET(DisplacementParams, op, 0);
SDF_ASSERT_OFFSET(DisplacementParams, scale, 4);
SDF_ASSERT_OFFSET(DisplacementParams, freq, 8);
SDF_ASSERT_OFFSET(DisplacementParams, octaves, 12);
SDF_ASSERT_OFFSET(DisplacementParams, lacunarity, 16);
SDF_ASSERT_OFFSET(DisplacementParams, gain, 20);
SDF_ASSERT_OFFSET(DisplacementParams, offset, 24);
SDF_ASSERT_OFFSET(DisplacementParams, bound, 28);
SDF_ASSERT_OFFSET(DisplacementParams, lipschitz, 32);
SDF_ASSERT_OFFSET(DisplacementParams, seed, 36);

SDF_ASSERT_SIZE(MarchSettings, 24);
SDF_ASSERT_OFFSET(MarchSettings, step_rate, 0);
SDF_ASSERT_OFFSET(MarchSettings, abs_eps, 4);
SDF_ASSERT_OFFSET(MarchSettings, cone_fraction, 8);
SDF_ASSERT_OFFSET(MarchSettings, relax, 12);
SDF_ASSERT_OFFSET(MarchSettings, max_steps, 16);
SDF_ASSERT_OFFSET(MarchSettings, any_hit, 20);

SDF_ASSERT_SIZE(IntersectParams, 72);
SDF_ASSERT_OFFSET(IntersectParams, de_kind, 0);
SDF_ASSERT_OFFSET(IntersectParams, strategy, 4);
SDF_ASSERT_OFFSET(IntersectParams, disp, 8);
SDF_ASSERT_OFFSET(IntersectParams, march, 48);

SDF_ASSERT_SIZE(KernelHeightMap, 96);
SDF_ASSERT_OFFSET(KernelHeightMap, texels, 0);
SDF_ASSERT_OFFSET(KernelHeightMap, width, 4);
SDF_ASSERT_OFFSET(KernelHeightMap, height, 8);
SDF_ASSERT_OFFSET(KernelHeightMap, levels, 12);
SDF_ASSERT_OFFSET(KernelHeightMap, wrap_s, 16);
SDF_ASSERT_OFFSET(KernelHeightMap, wrap_t, 20);
SDF_ASSERT_OFFSET(KernelHeightMap, midlevel, 24);
SDF_ASSERT_OFFSET(KernelHeightMap, scale, 28);
SDF_ASSERT_OFFSET(KernelHeightMap, level_offset, 32);

SDF_ASSERT_SIZE(SurfacePrism, 144);
SDF_ASSERT_OFFSET(SurfacePrism, a0, 0);
SDF_ASSERT_OFFSET(SurfacePrism, grad, 12);
SDF_ASSERT_OFFSET(SurfacePrism, d_lo, 120);
SDF_ASSERT_OFFSET(SurfacePrism, d_hi, 124);
SDF_ASSERT_OFFSET(SurfacePrism, prim, 128);
SDF_ASSERT_OFFSET(SurfacePrism, map, 132);
SDF_ASSERT_OFFSET(SurfacePrism, order, 136);

SDF_ASSERT_SIZE(KernelSurface, 64);
SDF_ASSERT_OFFSET(KernelSurface, prisms, 0);
SDF_ASSERT_OFFSET(KernelSurface, prim_prisms, 8);
SDF_ASSERT_OFFSET(KernelSurface, maps, 16);
SDF_ASSERT_OFFSET(KernelSurface, texels, 24);
SDF_ASSERT_OFFSET(KernelSurface, minmax, 32);
SDF_ASSERT_OFFSET(KernelSurface, prism_count, 40);
SDF_ASSERT_OFFSET(KernelSurface, map_count, 44);
SDF_ASSERT_OFFSET(KernelSurface, layer_lo, 48);
SDF_ASSERT_OFFSET(KernelSurface, layer_hi, 52);
SDF_ASSERT_OFFSET(KernelSurface, prim_uvs, 56);

SDF_ASSERT_SIZE(KernelMaterial, 64);
SDF_ASSERT_OFFSET(KernelMaterial, base_color, 0);
SDF_ASSERT_OFFSET(KernelMaterial, emission, 16);
SDF_ASSERT_OFFSET(KernelMaterial, roughness, 28);
SDF_ASSERT_OFFSET(KernelMaterial, metallic, 32);
SDF_ASSERT_OFFSET(KernelMaterial, normal_scale, 36);
SDF_ASSERT_OFFSET(KernelMaterial, alpha_cutoff, 40);
SDF_ASSERT_OFFSET(KernelMaterial, alpha_mode, 44);
SDF_ASSERT_OFFSET(KernelMaterial, base_color_texture, 48);
SDF_ASSERT_OFFSET(KernelMaterial, metallic_roughness_texture, 52);
SDF_ASSERT_OFFSET(KernelMaterial, emissive_texture, 56);
SDF_ASSERT_OFFSET(KernelMaterial, normal_texture, 60);

SDF_ASSERT_SIZE(KernelTexture, 80);
SDF_ASSERT_OFFSET(KernelTexture, width, 0);
SDF_ASSERT_OFFSET(KernelTexture, height, 4);
SDF_ASSERT_OFFSET(KernelTexture, level_count, 8);
SDF_ASSERT_OFFSET(KernelTexture, flags, 12);
SDF_ASSERT_OFFSET(KernelTexture, level_offset, 16);

SDF_ASSERT_SIZE(KernelData, 624);
SDF_ASSERT_OFFSET(KernelData, prims, 0);
SDF_ASSERT_OFFSET(KernelData, prim_count, 8);
SDF_ASSERT_OFFSET(KernelData, pieces, 16);
SDF_ASSERT_OFFSET(KernelData, piece_count, 24);
SDF_ASSERT_OFFSET(KernelData, piece_planes, 32);
SDF_ASSERT_OFFSET(KernelData, octaves, 40);
SDF_ASSERT_OFFSET(KernelData, bvh_nodes, 48);
SDF_ASSERT_OFFSET(KernelData, bvh_node_count, 56);
SDF_ASSERT_OFFSET(KernelData, bvh_items, 64);
SDF_ASSERT_OFFSET(KernelData, bvh_item_count, 72);
SDF_ASSERT_OFFSET(KernelData, intersect, 76);
SDF_ASSERT_OFFSET(KernelData, march_displaced, 148);
SDF_ASSERT_OFFSET(KernelData, lights, 152);
SDF_ASSERT_OFFSET(KernelData, light_count, 160);
SDF_ASSERT_OFFSET(KernelData, emitters, 168);
SDF_ASSERT_OFFSET(KernelData, env, 200);
SDF_ASSERT_OFFSET(KernelData, camera, 296);
SDF_ASSERT_OFFSET(KernelData, film, 396);
SDF_ASSERT_OFFSET(KernelData, pass_indices, 424);
SDF_ASSERT_OFFSET(KernelData, visibility_flags, 432);
SDF_ASSERT_OFFSET(KernelData, bounces, 436);
SDF_ASSERT_OFFSET(KernelData, width, 440);
SDF_ASSERT_OFFSET(KernelData, height, 444);
SDF_ASSERT_OFFSET(KernelData, seed, 448);
SDF_ASSERT_OFFSET(KernelData, scene_scale, 452);
SDF_ASSERT_OFFSET(KernelData, ray_offset_scale, 456);
SDF_ASSERT_OFFSET(KernelData, texture_mode, 460);
SDF_ASSERT_OFFSET(KernelData, prim_uvs, 464);
SDF_ASSERT_OFFSET(KernelData, prim_materials, 472);
SDF_ASSERT_OFFSET(KernelData, prim_tangents, 480);
SDF_ASSERT_OFFSET(KernelData, object_uvs, 488);
SDF_ASSERT_OFFSET(KernelData, materials, 496);
SDF_ASSERT_OFFSET(KernelData, textures, 504);
SDF_ASSERT_OFFSET(KernelData, texels, 512);
SDF_ASSERT_OFFSET(KernelData, material_count, 520);
SDF_ASSERT_OFFSET(KernelData, texture_count, 524);
SDF_ASSERT_OFFSET(KernelData, alpha_masked, 528);
SDF_ASSERT_OFFSET(KernelData, texel_count, 532);
SDF_ASSERT_OFFSET(KernelData, object_count, 536);
SDF_ASSERT_OFFSET(KernelData, surface, 544);
SDF_ASSERT_OFFSET(KernelData, instances, 608);
SDF_ASSERT_OFFSET(KernelData, instance_count, 616);

SDF_ASSERT_SIZE(KernelInstance, 112);
SDF_ASSERT_OFFSET(KernelInstance, to_world, 0);
SDF_ASSERT_OFFSET(KernelInstance, to_object, 48);
SDF_ASSERT_OFFSET(KernelInstance, bvh_root, 96);
SDF_ASSERT_OFFSET(KernelInstance, mesh, 100);
SDF_ASSERT_OFFSET(KernelInstance, world_scale, 104);
SDF_ASSERT_OFFSET(KernelInstance, mirrored, 108);

SDF_ASSERT_SIZE(BvhNode, 64);
SDF_ASSERT_OFFSET(BvhNode, child_bounds, 0);
SDF_ASSERT_OFFSET(BvhNode, child, 48);
SDF_ASSERT_OFFSET(BvhNode, count, 56);

#undef SDF_ASSERT_SIZE
#undef SDF_ASSERT_OFFSET
