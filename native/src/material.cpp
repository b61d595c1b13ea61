// Materials of the multi-layer renderer: textures decoded to linear once per render, and the
// surface (position, normal, uv, Principled inputs) of a fragment from its source triangle.
#include <algorithm>
#include <cmath>

#include "render_internal.hpp"

namespace strata::render_internal {
namespace {

using shading::Vec3;

// decodes sRGB through a table: the image values are mostly bytes / 255, so a fine table with
// linear interpolation is exact to far below 1/255 and much cheaper than pow per texel
struct SrgbTable {
  static constexpr int size = 4096;
  float values[size + 1];
  SrgbTable() {
    for (int i = 0; i <= size; ++i) values[i] = shading::srgb_to_linear(float(i) / size);
  }
  float operator()(float c) const {
    if (!(c > 0.0f)) return 0.0f;
    if (c >= 1.0f) return shading::srgb_to_linear(c);
    const float f = c * size;
    const int i = static_cast<int>(f);
    const float t = f - float(i);
    return values[i] + t * (values[i + 1] - values[i]);
  }
};

const SrgbTable& srgb_table() {
  static const SrgbTable table;
  return table;
}

// floor without a libm call (baseline x86-64 has no rounding instruction); |f| < 2^31
inline int floor_int(float f) {
  const int i = static_cast<int>(f);
  return f < float(i) ? i - 1 : i;
}

// repeat wrap; the division only for coordinates outside the image
inline int wrap(int i, int n) {
  if (i >= 0 && i < n) return i;
  i %= n;
  return i < 0 ? i + n : i;
}

// bilinear, repeat wrap, texel centres at (i + 0.5) / size, v = 0 at the bottom row; reads
// `count` channels from the texture's first channel
inline void sample(const Texture& t, float u, float v, float* result, int count) {
  float fx = u * float(t.width) - 0.5f, fy = v * float(t.height) - 0.5f;
  if (!(std::fabs(fx) < 1e7f)) fx = 0;  // NaN or absurd uv: any texel, never out of bounds
  if (!(std::fabs(fy) < 1e7f)) fy = 0;
  const int ix = floor_int(fx), iy = floor_int(fy);
  const float ax = fx - float(ix), ay = fy - float(iy);
  const int x0 = wrap(ix, t.width), y0 = wrap(iy, t.height);
  const int x1 = x0 + 1 == t.width ? 0 : x0 + 1, y1 = y0 + 1 == t.height ? 0 : y0 + 1;
  const float* base = t.texels + t.channel;
  const float* p00 = base + (std::size_t(y0) * t.width + x0) * 4;
  const float* p10 = base + (std::size_t(y0) * t.width + x1) * 4;
  const float* p01 = base + (std::size_t(y1) * t.width + x0) * 4;
  const float* p11 = base + (std::size_t(y1) * t.width + x1) * 4;
  for (int i = 0; i < count; ++i) {
    const float bottom = p00[i] + ax * (p10[i] - p00[i]);
    const float top = p01[i] + ax * (p11[i] - p01[i]);
    result[i] = bottom + ay * (top - bottom);
  }
}

Texture texture_of(const ImageView& view, int channel, const std::vector<DecodedImage>& decoded) {
  Texture t;
  if (view.empty()) return t;
  t.width = view.width;
  t.height = view.height;
  t.channel = channel;
  t.texels = view.rgba;
  if (view.srgb)
    for (const DecodedImage& d : decoded)
      if (d.source == view.rgba && d.width == view.width && d.height == view.height) t.texels = d.linear.data();
  return t;
}

Vec3 load3(const float* p) { return {p[0], p[1], p[2]}; }

}  // namespace

std::vector<DecodedImage> srgb_images(const std::vector<LayerView>& layers) {
  std::vector<DecodedImage> out;
  for (const LayerView& layer : layers)
    for (const MaterialView& m : layer.materials)
      for (const ImageView* view : {&m.base_color, &m.normal, &m.roughness, &m.metallic, &m.occlusion}) {
        if (view->empty() || !view->srgb) continue;
        bool known = false;
        for (const DecodedImage& d : out)
          known |= d.source == view->rgba && d.width == view->width && d.height == view->height;
        if (!known) out.push_back(DecodedImage{view->rgba, view->width, view->height, {}});
      }
  return out;
}

void decode_image(DecodedImage& image) {
  const std::size_t n = std::size_t(image.width) * std::size_t(image.height) * 4;
  image.linear.resize(n);
  const SrgbTable& table = srgb_table();
  for (std::size_t i = 0; i < n; ++i) image.linear[i] = (i % 4 == 3) ? image.source[i] : table(image.source[i]);
}

void prepare_material(const MaterialView& view, const std::vector<DecodedImage>& decoded, PreparedMaterial& out) {
  out = PreparedMaterial{};
  out.base_color = texture_of(view.base_color, 0, decoded);
  out.normal = texture_of(view.normal, 0, decoded);
  out.roughness = texture_of(view.roughness, view.roughness_channel, decoded);
  out.metallic = texture_of(view.metallic, view.metallic_channel, decoded);
  out.occlusion = texture_of(view.occlusion, view.occlusion_channel, decoded);
  out.orm_shared = !out.roughness.empty() && out.roughness.texels == out.metallic.texels &&
                   out.roughness.texels == out.occlusion.texels;
  out.base_color_factor = {view.base_color_factor[0], view.base_color_factor[1], view.base_color_factor[2]};
  out.normal_strength = view.normal_strength;
  out.roughness_factor = view.roughness_factor;
  out.metallic_factor = view.metallic_factor;
}

namespace {

// fragments per batch: the attributes of a batch stay in L1, and the lighting loop over it is
// long enough for the compiler's SIMD code to pay off
constexpr std::size_t batch_size = 32;

// one batch as a structure of arrays (what the vectorised lighting loop reads)
struct Batch {
  float position[3][batch_size];
  float normal[3][batch_size];   // interpolated, not normalized
  float tangent[3][batch_size];  // d position / d u (not normalized)
  float sign[batch_size];        // bitangent sign
  float facing[batch_size];      // +1 seen from outside, -1 from inside
  float base[3][batch_size];     // base colour, factor x texture
  float roughness[batch_size], metallic[batch_size], occlusion[batch_size];
  float texel[3][batch_size];    // normal-map texel
  float strength[batch_size];    // normal-map strength
  float mapped[batch_size];      // 1 where the normal map applies
};

// the material of triangle t (beyond the slots: the last one, as Blender does)
const PreparedMaterial& material_of(const PreparedLayer& layer, const MeshView& mesh, std::size_t t) {
  std::size_t m = mesh.tri_materials ? std::size_t(std::max(0, mesh.tri_materials[t])) : 0;
  return layer.materials[std::min(m, layer.materials.size() - 1)];
}

// geometry, material inputs and texels of one fragment into lane i of the batch
void gather(const PreparedLayer& layer, ShadingMode mode, const ShadeRequest& r, Batch& b, std::size_t i) {
  const MeshView& mesh = layer.view->mesh;
  const std::size_t t = r.tri;
  const float w[3] = {1.0f - r.b1 - r.b2, r.b1, r.b2};
  const std::size_t loops[3] = {mesh.loop(t, 0), mesh.loop(t, 1), mesh.loop(t, 2)};
  const Vec3 p0 = load3(mesh.position(mesh.vertex(t, 0))), p1 = load3(mesh.position(mesh.vertex(t, 1))),
             p2 = load3(mesh.position(mesh.vertex(t, 2)));
  const Vec3 position = p0 * w[0] + p1 * w[1] + p2 * w[2];
  const Vec3 face_cross = shading::cross(p1 - p0, p2 - p0);  // not normalized: only signs need it
  Vec3 normal = face_cross;
  if (mesh.loop_normals) {
    normal = Vec3{};
    for (int c = 0; c < 3; ++c) normal = normal + load3(mesh.loop_normals + loops[c] * 3) * w[c];
  }
  float uv[2] = {0, 0};
  if (mesh.loop_uvs)
    for (int c = 0; c < 3; ++c) {
      uv[0] += mesh.loop_uvs[loops[c] * 2] * w[c];
      uv[1] += mesh.loop_uvs[loops[c] * 2 + 1] * w[c];
    }
  const PreparedMaterial& mat = material_of(layer, mesh, t);

  Vec3 base = mat.base_color_factor;
  float roughness = mat.roughness_factor, metallic = mat.metallic_factor, occlusion = 1.0f;
  if (mode == ShadingMode::pbr && mesh.loop_uvs) {
    float texel[4];
    if (!mat.base_color.empty()) {
      sample(mat.base_color, uv[0], uv[1], texel, 3);
      base = base * load3(texel);
    }
    if (mat.orm_shared) {  // one image holds roughness, metallic and occlusion (glTF's ORM)
      Texture all = mat.roughness;
      all.channel = 0;
      sample(all, uv[0], uv[1], texel, 4);
      roughness *= texel[mat.roughness.channel];
      metallic *= texel[mat.metallic.channel];
      occlusion = texel[mat.occlusion.channel];
    } else {
      if (!mat.roughness.empty()) {
        sample(mat.roughness, uv[0], uv[1], texel, 1);
        roughness *= texel[0];
      }
      if (!mat.metallic.empty()) {
        sample(mat.metallic, uv[0], uv[1], texel, 1);
        metallic *= texel[0];
      }
      if (!mat.occlusion.empty()) {
        sample(mat.occlusion, uv[0], uv[1], texel, 1);
        occlusion = texel[0];
      }
    }
  }
  Vec3 tangent{1, 0, 0};
  float sign = 1.0f, texel[3] = {0.5f, 0.5f, 1.0f};
  const bool mapped = mode != ShadingMode::geometry && mesh.loop_uvs && !mat.normal.empty();
  if (mapped) {
    if (mesh.loop_tangents) {
      tangent = Vec3{};
      for (int c = 0; c < 3; ++c) tangent = tangent + load3(mesh.loop_tangents + loops[c] * 4) * w[c];
      sign = mesh.loop_tangents[loops[0] * 4 + 3];
    } else {
      // tangent = d position / d u of the triangle; sign from the uv winding
      const float* u0 = mesh.loop_uvs + loops[0] * 2;
      const float* u1 = mesh.loop_uvs + loops[1] * 2;
      const float* u2 = mesh.loop_uvs + loops[2] * 2;
      const float du1 = u1[0] - u0[0], dv1 = u1[1] - u0[1], du2 = u2[0] - u0[0], dv2 = u2[1] - u0[1];
      const float det = du1 * dv2 - du2 * dv1;
      const Vec3 e1 = p1 - p0, e2 = p2 - p0;
      tangent = (e1 * dv2 - e2 * dv1) * (det < 0 ? -1.0f : 1.0f);
      const Vec3 bitangent = (e2 * du1 - e1 * du2) * (det < 0 ? -1.0f : 1.0f);
      sign = shading::dot(shading::cross(face_cross, tangent), bitangent) < 0 ? -1.0f : 1.0f;
    }
    sample(mat.normal, uv[0], uv[1], texel, 3);
  }

  const float p[3] = {position.x, position.y, position.z}, n[3] = {normal.x, normal.y, normal.z},
              tg[3] = {tangent.x, tangent.y, tangent.z}, bc[3] = {base.x, base.y, base.z};
  for (int c = 0; c < 3; ++c) {
    b.position[c][i] = p[c];
    b.normal[c][i] = n[c];
    b.tangent[c][i] = tg[c];
    b.base[c][i] = bc[c];
    b.texel[c][i] = texel[c];
  }
  b.sign[i] = sign;
  b.facing[i] = r.front ? 1.0f : -1.0f;
  b.roughness[i] = roughness;
  b.metallic[i] = metallic;
  b.occlusion[i] = occlusion;
  b.strength[i] = mat.normal_strength;
  b.mapped[i] = mapped ? 1.0f : 0.0f;
}

// the lighting of lanes [0, count): plain float code without branches or calls, so the loop
// compiles to SIMD (the per-lane formulas are shading.hpp's, the one shading model)
template <bool perspective, bool tinted>
inline __attribute__((always_inline)) void light_lanes(const Scene& scene, const LayerView& view, const Batch& b, std::size_t count, Vec3* colors) {
  const Vec3 camera = perspective ? scene.camera_position : scene.camera_back;
  const Vec3 tint{view.tint[0], view.tint[1], view.tint[2]};
  const float tint_strength = std::min(view.tint_strength, 1.0f);
  float out[3][batch_size];
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 position{b.position[0][i], b.position[1][i], b.position[2][i]};
    const Vec3 to_viewer = perspective ? shading::normalize(camera - position) : camera;  // compile-time choice
    const Vec3 normal = shading::normalize(Vec3{b.normal[0][i], b.normal[1][i], b.normal[2][i]}) * b.facing[i];
    const Vec3 tangent = Vec3{b.tangent[0][i], b.tangent[1][i], b.tangent[2][i]} * b.facing[i];
    const float texel[3] = {b.texel[0][i], b.texel[1][i], b.texel[2][i]};
    const Vec3 perturbed = shading::perturb_normal(normal, tangent, b.sign[i], texel, b.strength[i]);
    shading::Surface s;
    s.base_color = Vec3{b.base[0][i], b.base[1][i], b.base[2][i]};
    s.roughness = b.roughness[i];
    s.metallic = b.metallic[i];
    s.occlusion = b.occlusion[i];
    s.normal = shading::select(b.mapped[i] != 0.0f, perturbed, normal);
    Vec3 color = shading::shade(s, to_viewer);
    if (tinted)  // a compile-time choice
      color = shading::mix(color, tint * shading::diffuse_lighting(s.normal, to_viewer, s.occlusion), tint_strength);
    out[0][i] = color.x;
    out[1][i] = color.y;
    out[2][i] = color.z;
  }
  for (std::size_t i = 0; i < count; ++i) colors[i] = Vec3{out[0][i], out[1][i], out[2][i]};
}

// the lighting of one batch, compiled twice where the compiler can: for AVX2 + FMA (8 lanes) and
// for the baseline (SSE2, 4 lanes); the loader picks the clone the processor runs
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void light_batch(const Scene& scene, const LayerView& view, bool tinted, const Batch& b, std::size_t count,
                 Vec3* colors) {
  if (scene.perspective) {
    if (tinted) light_lanes<true, true>(scene, view, b, count, colors);
    else light_lanes<true, false>(scene, view, b, count, colors);
  } else {
    if (tinted) light_lanes<false, true>(scene, view, b, count, colors);
    else light_lanes<false, false>(scene, view, b, count, colors);
  }
}

}  // namespace

void shade_fragments(const Scene& scene, std::size_t layer_index, const ShadeRequest* requests, std::size_t count,
                     Vec3* colors) {
  const PreparedLayer& layer = scene.layers[layer_index];
  const LayerView& view = *layer.view;
  const ShadingMode mode = scene.settings->shading;
  const bool tinted = view.has_tint && view.tint_strength > 0;
  Batch b;
  for (std::size_t first = 0; first < count; first += batch_size) {
    const std::size_t n = std::min(batch_size, count - first);
    for (std::size_t i = 0; i < n; ++i) gather(layer, mode, requests[first + i], b, i);
    light_batch(scene, view, tinted, b, n, colors + first);
  }
}

Vec3 shade_fragment(const Scene& scene, std::size_t layer, const Hit& hit, bool front) {
  const ShadeRequest request{hit.tri, hit.b1, hit.b2, 0, front};
  Vec3 color;
  shade_fragments(scene, layer, &request, 1, &color);
  return color;
}

}  // namespace strata::render_internal
