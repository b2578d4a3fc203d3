// The glTF 2.0 metallic-roughness BRDF (glTF spec, Appendix B; that appendix
// is non-normative and calls its dielectric mix an approximation):
//
//   material   = mix(dielectric, metal, metallic)
//   dielectric = GGX * Fd  +  Lambert(base_color) * (what the coat lets through)
//   metal      = GGX * conductor Fresnel (F0 = base_color)
//
// With Schlick's s(c) = (1 - c)^5, h the half vector:
//   Fd(c) = 0.04 + 0.96 s(c)                  dielectric Fresnel, F0 = 0.04 (ior 1.5)
//   F     = mix(Fd, base + (1 - base) s, metallic) at c = v.h
//         = F0 + (1 - F0) s,  F0 = mix(0.04, base, metallic)
//   f     = F D G2 / (4 |n.l| |n.v|)
//         + (1 - metallic) base / pi * (1 - E(n.v)) (1 - E(n.l)) / (1 - E_avg)
//
// D is GGX (Trowbridge-Reitz) with alpha = roughness^2, G2 the height-
// correlated Smith term (Heitz 2014).
//
// The diffuse weight. The appendix's fresnel_mix weights Lambert by
// (1 - Fd(v.h)), which creates energy: a smooth white dielectric at grazing
// view reflects Fd(n.v) ~ 1 in the coat while the diffuse, whose v.h is large
// for most l, still returns ~0.96 (albedo 1.85 measured at n.v = 0.02). A
// pure (1 - Fd(n.v)) weight conserves energy for smooth coats but makes
// rough ones 5x too dark at grazing angles, because a rough coat reflects far
// less than Fd(n.v). So the diffuse takes exactly what the coat does not
// reflect: E(c) is the coat's directional albedo (the GGX lobe weighted by
// Fd, tabulated below) and E_avg its cosine-weighted average (Kelemen &
// Szirmay-Kalos 2001; Kulla & Conty 2017). The diffuse albedo is then
// (1 - metallic) base (1 - E(n.v)), a white dielectric reflects 1 at every
// angle and roughness (to the table's 0.3%), and f stays reciprocal.
//
// alpha is clamped to SDF_BSDF_MIN_ALPHA: at 1e-3 the peak of D is 3e5 and
// the sampling pdf stays well inside float range, while the lobe (about 0.06
// degrees wide) is indistinguishable from a mirror at any pixel size we
// render; smaller alphas only add NaN risk.
//
// Single-scattering GGX loses energy at high roughness: at alpha = 1 and
// normal incidence a white metal reflects 1 - ln 2 = 0.307. There is no
// multiple-scattering compensation for the metal, as in the glTF sample
// viewer and Blender's Principled v1 with "GGX".
//
// `specular` is KHR_materials_specular's specularFactor: it scales Fd (and so
// E and what the diffuse loses to it). 1 is core glTF; 0 leaves a pure
// Lambert dielectric, which the tests use.
//
// Conventions: all directions are unit vectors pointing away from the
// surface; n is the shading normal, oriented by the caller to the side wo is
// on. bsdf_eval returns f * cos(n, wi) (the integrand of the rendering
// equation), bsdf_pdf the solid-angle density of bsdf_sample over the whole
// sphere, and bsdf_sample the weight f * cos / pdf.
#pragma once
#include "math.h"
#include "sampling.h"

#define SDF_BSDF_MIN_ALPHA 1e-3f
#define SDF_DIELECTRIC_F0 0.04f

struct BsdfParams {
  float3 base_color;  // linear
  float metallic;     // [0, 1]
  float alpha;        // GGX alpha = max(roughness^2, SDF_BSDF_MIN_ALPHA)
  float specular;     // dielectric specular weight, 1 = core glTF
};

SDF_DEVICE BsdfParams make_bsdf_params(float3 base_color, float roughness, float metallic) {
  BsdfParams b;
  b.base_color = max(base_color, make_f3(0.0f));
  b.metallic = saturate(metallic);
  float r = saturate(roughness);
  b.alpha = fmaxf(r * r, SDF_BSDF_MIN_ALPHA);
  b.specular = 1.0f;
  return b;
}

// --- microfacet pieces (local frame, +z = n) ----------------------------------

// GGX NDF. Written as alpha^2 / (pi (cos^2 alpha^2 + sin^2)^2) with sin^2
// from the tangent components: the textbook cos^2 (alpha^2 - 1) + 1 loses
// all precision at the peak when alpha^2 is ~1e-6.
SDF_DEVICE float ggx_d(float3 h, float alpha) {
  if (h.z <= 0.0f) return 0.0f;
  float a2 = alpha * alpha;
  float k = h.z * h.z * a2 + (h.x * h.x + h.y * h.y);
  return a2 / (SDF_PI * k * k);
}

// Smith Lambda for GGX: (sqrt(1 + alpha^2 tan^2) - 1) / 2, with tan^2 from
// the tangent components to stay accurate near the pole.
SDF_DEVICE float ggx_lambda(float3 w, float alpha) {
  float c2 = w.z * w.z;
  if (c2 <= 0.0f) return SDF_FLT_MAX;
  float t2 = (w.x * w.x + w.y * w.y) / c2;
  return 0.5f * (sqrtf(1.0f + alpha * alpha * t2) - 1.0f);
}

SDF_DEVICE float ggx_g1(float3 w, float alpha) { return 1.0f / (1.0f + ggx_lambda(w, alpha)); }

// Height-correlated masking-shadowing: 1 / (1 + Lambda(o) + Lambda(i)).
SDF_DEVICE float ggx_g2(float3 wo, float3 wi, float alpha) {
  return 1.0f / (1.0f + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

SDF_DEVICE float schlick_weight(float cos_theta) {
  float m = saturate(1.0f - cos_theta);
  float m2 = m * m;
  return m2 * m2 * m;
}

// Visible-normal sampling (Heitz 2018, "Sampling the GGX Distribution of
// Visible Normals") in the spherical-cap form of Dupuy & Benyoub 2023: the
// same distribution, fewer branches. Returns a microfacet normal h with
// density G1(wo) max(0, wo.h) D(h) / wo.z.
SDF_DEVICE float3 ggx_sample_vndf(float3 wo, float alpha, float2 u) {
  float3 v = normalize(make_f3(wo.x * alpha, wo.y * alpha, wo.z));  // to the hemisphere configuration
  float phi = 2.0f * SDF_PI * u.x;
  float z = (1.0f - u.y) * (1.0f + v.z) - v.z;
  float s = sqrtf(saturate(1.0f - z * z));
  float3 c = make_f3(s * cosf(phi), s * sinf(phi), z) + v;  // a point on the cap, plus v: the half vector
  return normalize(make_f3(c.x * alpha, c.y * alpha, fmaxf(c.z, 0.0f)));
}

// --- the coat's albedo E(cos, roughness) -------------------------------------

// E(c) = integral of Fd(v.h) D G2 / (4 c) over the hemisphere, for v at cos c
// and specular = 1, on a 24 x 24 grid: row j is roughness
// r = r_min + (1 - r_min) (j/23)^2 with r_min = sqrt(SDF_BSDF_MIN_ALPHA)
// (alpha = r^2), column i is cos = (i/23)^2; both are squared so nodes crowd
// where E bends (grazing, smooth). Computed by 512^2 stratified visible-
// normal samples each; bilinear lookup is within 0.3% of the exact albedo for
// cos > 0.02. Avg[j] = 2 * integral of the *interpolated* row times c dc, so the
// diffuse normalisation matches the lookup exactly.
#define SDF_GGX_TABLE_N 24
// clang-format off
SDF_CONSTANT const float kSdfGgxDielectricAlbedo[SDF_GGX_TABLE_N * SDF_GGX_TABLE_N] = {
    .9735f, .8933f, .9517f, .9182f, .8623f, .7932f, .7147f, .6303f, .5437f, .4582f, .3767f, .3020f,
    .2360f, .1801f, .1349f, .1002f, .0751f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .9710f, .8850f, .9485f, .9175f, .8620f, .7930f, .7146f, .6303f, .5437f, .4581f, .3767f, .3020f,
    .2360f, .1801f, .1349f, .1002f, .0751f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .9629f, .8686f, .9359f, .9145f, .8609f, .7924f, .7143f, .6302f, .5436f, .4581f, .3767f, .3020f,
    .2360f, .1801f, .1349f, .1002f, .0751f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .9482f, .8603f, .9061f, .9057f, .8576f, .7909f, .7134f, .6296f, .5434f, .4580f, .3766f, .3019f,
    .2360f, .1801f, .1349f, .1002f, .0751f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .9254f, .8593f, .8590f, .8836f, .8490f, .7868f, .7112f, .6283f, .5425f, .4574f, .3764f, .3018f,
    .2359f, .1801f, .1349f, .1002f, .0752f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .8931f, .8503f, .8142f, .8404f, .8281f, .7767f, .7057f, .6252f, .5406f, .4563f, .3756f, .3014f,
    .2358f, .1801f, .1349f, .1002f, .0752f, .0585f, .0484f, .0431f, .0408f, .0401f, .0400f, .0400f,
    .8508f, .8249f, .7812f, .7833f, .7872f, .7541f, .6933f, .6180f, .5363f, .4537f, .3741f, .3005f,
    .2353f, .1799f, .1349f, .1003f, .0753f, .0586f, .0485f, .0432f, .0408f, .0401f, .0400f, .0400f,
    .7985f, .7831f, .7479f, .7286f, .7287f, .7126f, .6679f, .6028f, .5272f, .4483f, .3709f, .2988f,
    .2344f, .1795f, .1348f, .1003f, .0754f, .0587f, .0486f, .0432f, .0409f, .0401f, .0400f, .0400f,
    .7375f, .7282f, .7036f, .6782f, .6656f, .6540f, .6249f, .5746f, .5095f, .4374f, .3644f, .2950f,
    .2324f, .1786f, .1345f, .1004f, .0756f, .0589f, .0487f, .0433f, .0409f, .0401f, .0400f, .0400f,
    .6696f, .6638f, .6471f, .6245f, .6047f, .5887f, .5669f, .5307f, .4794f, .4179f, .3523f, .2879f,
    .2285f, .1767f, .1338f, .1003f, .0758f, .0591f, .0489f, .0434f, .0410f, .0401f, .0400f, .0399f,
    .5975f, .5935f, .5819f, .5641f, .5437f, .5240f, .5028f, .4748f, .4361f, .3872f, .3321f, .2753f,
    .2213f, .1729f, .1322f, .0998f, .0759f, .0594f, .0492f, .0436f, .0410f, .0401f, .0399f, .0399f,
    .5241f, .5212f, .5126f, .4986f, .4808f, .4609f, .4395f, .4149f, .3845f, .3468f, .3030f, .2560f,
    .2094f, .1663f, .1289f, .0986f, .0757f, .0597f, .0495f, .0438f, .0411f, .0401f, .0398f, .0398f,
    .4523f, .4501f, .4432f, .4321f, .4172f, .3992f, .3790f, .3565f, .3309f, .3012f, .2672f, .2301f,
    .1921f, .1557f, .1232f, .0960f, .0748f, .0596f, .0497f, .0439f, .0411f, .0400f, .0397f, .0397f,
    .3849f, .3830f, .3773f, .3681f, .3556f, .3401f, .3222f, .3022f, .2801f, .2558f, .2290f, .2002f,
    .1705f, .1414f, .1145f, .0913f, .0727f, .0589f, .0495f, .0439f, .0409f, .0397f, .0394f, .0394f,
    .3238f, .3221f, .3172f, .3094f, .2988f, .2857f, .2703f, .2530f, .2342f, .2140f, .1925f, .1700f,
    .1471f, .1245f, .1034f, .0846f, .0691f, .0571f, .0487f, .0434f, .0405f, .0392f, .0389f, .0389f,
    .2703f, .2688f, .2645f, .2577f, .2487f, .2375f, .2245f, .2099f, .1941f, .1773f, .1600f, .1422f,
    .1245f, .1071f, .0909f, .0763f, .0640f, .0542f, .0470f, .0423f, .0396f, .0384f, .0380f, .0380f,
    .2250f, .2237f, .2198f, .2139f, .2060f, .1964f, .1854f, .1731f, .1600f, .1463f, .1322f, .1181f,
    .1042f, .0909f, .0786f, .0674f, .0579f, .0502f, .0445f, .0405f, .0381f, .0370f, .0366f, .0367f,
    .1878f, .1865f, .1830f, .1777f, .1708f, .1625f, .1531f, .1428f, .1319f, .1206f, .1092f, .0980f,
    .0871f, .0768f, .0673f, .0588f, .0516f, .0457f, .0411f, .0379f, .0359f, .0349f, .0346f, .0347f,
    .1580f, .1567f, .1535f, .1486f, .1424f, .1351f, .1270f, .1183f, .1092f, .0999f, .0906f, .0816f,
    .0730f, .0649f, .0575f, .0510f, .0455f, .0409f, .0373f, .0348f, .0331f, .0322f, .0318f, .0319f,
    .1347f, .1334f, .1303f, .1257f, .1201f, .1136f, .1065f, .0989f, .0912f, .0834f, .0757f, .0684f,
    .0614f, .0550f, .0492f, .0441f, .0398f, .0362f, .0333f, .0312f, .0297f, .0289f, .0284f, .0284f,
    .1168f, .1155f, .1124f, .1080f, .1027f, .0967f, .0903f, .0837f, .0770f, .0703f, .0639f, .0578f,
    .0521f, .0469f, .0422f, .0381f, .0346f, .0316f, .0293f, .0274f, .0261f, .0252f, .0246f, .0243f,
    .1033f, .1019f, .0987f, .0944f, .0893f, .0837f, .0777f, .0717f, .0657f, .0599f, .0544f, .0492f,
    .0444f, .0400f, .0362f, .0328f, .0298f, .0273f, .0253f, .0236f, .0223f, .0213f, .0206f, .0201f,
    .0932f, .0917f, .0883f, .0840f, .0789f, .0735f, .0679f, .0623f, .0568f, .0516f, .0467f, .0421f,
    .0380f, .0342f, .0309f, .0280f, .0254f, .0233f, .0214f, .0199f, .0186f, .0175f, .0167f, .0160f,
    .0857f, .0840f, .0805f, .0760f, .0709f, .0655f, .0601f, .0547f, .0496f, .0448f, .0403f, .0362f,
    .0325f, .0292f, .0263f, .0237f, .0214f, .0195f, .0178f, .0163f, .0151f, .0140f, .0131f, .0123f,
};
SDF_CONSTANT const float kSdfGgxDielectricAlbedoAvg[SDF_GGX_TABLE_N] = {
    .0860f, .0860f, .0860f, .0860f, .0859f, .0858f, .0855f, .0850f, .0841f, .0826f, .0804f, .0775f,
    .0737f, .0692f, .0642f, .0588f, .0533f, .0478f, .0424f, .0371f, .0321f, .0274f, .0230f, .0190f,
};
// clang-format on

// Bilinear lookup in the squared-node grid: fractional indices from sqrt.
SDF_DEVICE float ggx_table_row(float alpha) {
  const float r_min = 0.0316227766f;  // sqrt(SDF_BSDF_MIN_ALPHA)
  float q = saturate((sqrtf(alpha) - r_min) / (1.0f - r_min));
  return sqrtf(q) * float(SDF_GGX_TABLE_N - 1);
}

SDF_DEVICE float coat_albedo(float cos_theta, float alpha) {
  float x = sqrtf(saturate(cos_theta)) * float(SDF_GGX_TABLE_N - 1);
  float y = ggx_table_row(alpha);
  int i = int(x), j = int(y);
  i = i < SDF_GGX_TABLE_N - 2 ? i : SDF_GGX_TABLE_N - 2;
  j = j < SDF_GGX_TABLE_N - 2 ? j : SDF_GGX_TABLE_N - 2;
  float fx = x - float(i), fy = y - float(j);
  int k = j * SDF_GGX_TABLE_N + i;
  float e0 = mix(kSdfGgxDielectricAlbedo[k], kSdfGgxDielectricAlbedo[k + 1], fx);
  float e1 =
      mix(kSdfGgxDielectricAlbedo[k + SDF_GGX_TABLE_N], kSdfGgxDielectricAlbedo[k + SDF_GGX_TABLE_N + 1], fx);
  return mix(e0, e1, fy);
}

SDF_DEVICE float coat_albedo_avg(float alpha) {
  float y = ggx_table_row(alpha);
  int j = int(y);
  j = j < SDF_GGX_TABLE_N - 2 ? j : SDF_GGX_TABLE_N - 2;
  return mix(kSdfGgxDielectricAlbedoAvg[j], kSdfGgxDielectricAlbedoAvg[j + 1], y - float(j));
}

// The diffuse factor (1 - E(c_o)) (1 - E(c_i)) / (1 - E_avg), with E scaled
// by `specular` (Fd is linear in it, so E is too).
SDF_DEVICE float bsdf_diffuse_weight(const SDF_PRIVATE BsdfParams& b, float cos_o, float cos_i) {
  float eo = b.specular * coat_albedo(cos_o, b.alpha);
  float ei = b.specular * coat_albedo(cos_i, b.alpha);
  float eavg = b.specular * coat_albedo_avg(b.alpha);
  return (1.0f - eo) * (1.0f - ei) / (1.0f - eavg);
}

// --- lobe selection -------------------------------------------------------------

// The energy that goes to the specular lobe (coat albedo, or the metal's
// Fresnel at the view angle) and to the diffuse one; the sampler picks lobes
// in that ratio. Any ratio is unbiased (the pdf is the mixture); a good one
// lowers variance. The [0.1, 0.9] clamp keeps both lobes reachable when both
// exist, so a near-mirror dielectric is not left to cosine samples alone.
SDF_DEVICE float bsdf_specular_probability(const SDF_PRIVATE BsdfParams& b, float cos_o) {
  float s = schlick_weight(cos_o);
  float e = b.specular * coat_albedo(cos_o, b.alpha);
  float3 fm = b.base_color + (make_f3(1.0f) - b.base_color) * s;
  float ws = mix(e, luminance(fm), b.metallic);
  float wd = (1.0f - b.metallic) * (1.0f - e) * luminance(b.base_color);  // the diffuse albedo exactly
  if (!(wd > 0.0f)) return 1.0f;
  if (!(ws > 0.0f)) return 0.0f;
  return clamp(ws / (ws + wd), 0.1f, 0.9f);
}

// --- evaluation -----------------------------------------------------------------

// f * cos(theta_i) in the local frame. Zero unless both directions are above
// the surface: there is no transmission.
SDF_DEVICE float3 bsdf_eval_local(const SDF_PRIVATE BsdfParams& b, float3 wo, float3 wi) {
  if (!(wo.z > 0.0f) || !(wi.z > 0.0f)) return make_f3(0.0f);
  float3 hv = wo + wi;
  float hl = length(hv);
  if (!(hl > 0.0f)) return make_f3(0.0f);
  float3 h = hv / hl;
  float voh = saturate(dot(wo, h));
  float s = schlick_weight(voh);
  float fd = b.specular * (SDF_DIELECTRIC_F0 + (1.0f - SDF_DIELECTRIC_F0) * s);
  float3 fm = b.base_color + (make_f3(1.0f) - b.base_color) * s;
  float3 f = mix(make_f3(fd), fm, b.metallic);
  // Specular: F D G2 / (4 cos_o cos_i), times cos_i.
  float3 spec = f * (ggx_d(h, b.alpha) * ggx_g2(wo, wi, b.alpha) / (4.0f * wo.z));
  float3 diff = b.base_color * ((1.0f - b.metallic) * bsdf_diffuse_weight(b, wo.z, wi.z) * SDF_INV_PI * wi.z);
  return spec + diff;
}

// Density of bsdf_sample_local over the sphere. The specular part is also
// defined below the surface (reflections off visible microfacets can point
// there; the sampler returns those with zero weight), so it integrates to
// exactly 1 over the sphere.
SDF_DEVICE float bsdf_pdf_local(const SDF_PRIVATE BsdfParams& b, float3 wo, float3 wi) {
  if (!(wo.z > 0.0f)) return 0.0f;
  float ps = bsdf_specular_probability(b, wo.z);
  float pdf = 0.0f;
  if (ps > 0.0f) {
    float3 hv = wo + wi;
    float hl = length(hv);
    if (hl > 0.0f) {
      float3 h = hv / hl;
      pdf += ps * ggx_g1(wo, b.alpha) * ggx_d(h, b.alpha) / (4.0f * wo.z);
    }
  }
  if (ps < 1.0f && wi.z > 0.0f) pdf += (1.0f - ps) * wi.z * SDF_INV_PI;
  return pdf;
}

// Picks the specular lobe with probability bsdf_specular_probability (by
// u_lobe) and the cosine lobe otherwise; returns f * cos / pdf with pdf the
// mixture's density, the value MIS needs. Returns zero (and pdf 0 when
// nothing could be sampled) for directions below the surface.
SDF_DEVICE float3 bsdf_sample_local(const SDF_PRIVATE BsdfParams& b, float3 wo, float2 u, float u_lobe,
                                    SDF_PRIVATE float3& wi, SDF_PRIVATE float& pdf) {
  wi = make_f3(0.0f, 0.0f, 1.0f);
  pdf = 0.0f;
  if (!(wo.z > 0.0f)) return make_f3(0.0f);
  float ps = bsdf_specular_probability(b, wo.z);
  if (u_lobe < ps) {
    float3 h = ggx_sample_vndf(wo, b.alpha, u);
    wi = h * (2.0f * dot(wo, h)) - wo;
  } else {
    wi = sample_cosine_hemisphere(u);
  }
  wi = normalize(wi);
  pdf = bsdf_pdf_local(b, wo, wi);
  if (!(wi.z > 0.0f) || !(pdf > 0.0f)) return make_f3(0.0f);
  float3 w = bsdf_eval_local(b, wo, wi) / pdf;
  // eval and pdf share their D and G terms, so w is bounded (the specular part
  // by F G2 / (G1 ps) <= 10); this only guards against rounding at extremes.
  if (!(max_component(w) < 1e6f)) return make_f3(0.0f);
  return w;
}

// --- world-space entry points -----------------------------------------------------

SDF_DEVICE float3 bsdf_eval(const SDF_PRIVATE BsdfParams& b, float3 n, float3 wo, float3 wi) {
  return bsdf_eval_local(b, to_local(wo, n), to_local(wi, n));
}

SDF_DEVICE float bsdf_pdf(const SDF_PRIVATE BsdfParams& b, float3 n, float3 wo, float3 wi) {
  return bsdf_pdf_local(b, to_local(wo, n), to_local(wi, n));
}

SDF_DEVICE float3 bsdf_sample(const SDF_PRIVATE BsdfParams& b, float3 n, float3 wo, float2 u, float u_lobe,
                              SDF_PRIVATE float3& wi, SDF_PRIVATE float& pdf) {
  float3 wi_local;
  float3 w = bsdf_sample_local(b, to_local(wo, n), u, u_lobe, wi_local, pdf);
  wi = to_world(wi_local, n);
  return w;
}
