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

Vec3 shade_fragment(const Scene& scene, std::size_t layer_index, const Hit& hit, bool front) {
  const PreparedLayer& layer = scene.layers[layer_index];
  const MeshView& mesh = layer.view->mesh;
  const std::size_t t = hit.tri;
  const float w[3] = {1.0f - hit.b1 - hit.b2, hit.b1, hit.b2};
  const float* p[3] = {mesh.position(mesh.vertex(t, 0)), mesh.position(mesh.vertex(t, 1)),
                       mesh.position(mesh.vertex(t, 2))};
  const std::size_t loops[3] = {mesh.loop(t, 0), mesh.loop(t, 1), mesh.loop(t, 2)};
  const Vec3 p0 = load3(p[0]), p1 = load3(p[1]), p2 = load3(p[2]);
  const Vec3 position = p0 * w[0] + p1 * w[1] + p2 * w[2];
  const Vec3 face_cross = shading::cross(p1 - p0, p2 - p0);  // not normalized: only signs need it

  Vec3 normal;
  if (!mesh.loop_normals) {
    normal = shading::normalize(face_cross);
  } else {
    Vec3 n{};
    for (int c = 0; c < 3; ++c) n = n + load3(mesh.loop_normals + loops[c] * 3) * w[c];
    normal = shading::normalize(n);
  }
  float uv[2] = {0, 0};
  if (mesh.loop_uvs)
    for (int c = 0; c < 3; ++c) {
      uv[0] += mesh.loop_uvs[loops[c] * 2] * w[c];
      uv[1] += mesh.loop_uvs[loops[c] * 2 + 1] * w[c];
    }

  std::size_t m = mesh.tri_materials ? std::size_t(std::max(0, mesh.tri_materials[t])) : 0;
  m = std::min(m, layer.materials.size() - 1);  // beyond the slots: the last one, as Blender does
  const PreparedMaterial& mat = layer.materials[m];
  const ShadingMode mode = scene.settings->shading;
  const bool textured = mode == ShadingMode::pbr && mesh.loop_uvs;

  const Vec3 to_viewer =
      scene.perspective ? shading::normalize(scene.camera_position - position) : scene.camera_back;
  if (!front) normal = normal * -1.0f;  // seen from inside (alpha blending draws back faces)

  shading::Surface s;
  s.base_color = mat.base_color_factor;
  s.roughness = mat.roughness_factor;
  s.metallic = mat.metallic_factor;
  if (textured) {
    float texel[3];
    if (!mat.base_color.empty()) {
      sample(mat.base_color, uv[0], uv[1], texel, 3);
      s.base_color = s.base_color * load3(texel);
    }
    if (mat.orm_shared) {  // one image holds roughness, metallic and occlusion (glTF's ORM)
      Texture all = mat.roughness;
      all.channel = 0;
      float rgba[4];
      sample(all, uv[0], uv[1], rgba, 4);
      s.roughness *= rgba[mat.roughness.channel];
      s.metallic *= rgba[mat.metallic.channel];
      s.occlusion = rgba[mat.occlusion.channel];
    } else {
      if (!mat.roughness.empty()) {
        sample(mat.roughness, uv[0], uv[1], texel, 1);
        s.roughness *= texel[0];
      }
      if (!mat.metallic.empty()) {
        sample(mat.metallic, uv[0], uv[1], texel, 1);
        s.metallic *= texel[0];
      }
      if (!mat.occlusion.empty()) {
        sample(mat.occlusion, uv[0], uv[1], texel, 1);
        s.occlusion = texel[0];
      }
    }
  }
  if (mode != ShadingMode::geometry && mesh.loop_uvs && !mat.normal.empty()) {
    Vec3 tangent;
    float sign = 1.0f;
    if (mesh.loop_tangents) {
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
    if (!front) tangent = tangent * -1.0f;
    float texel[3];
    sample(mat.normal, uv[0], uv[1], texel, 3);
    s.normal = shading::perturb_normal(normal, tangent, sign, texel, mat.normal_strength);
  } else {
    s.normal = normal;
  }

  const LayerView& view = *layer.view;
  Vec3 color = shading::shade(s, to_viewer);
  if (view.has_tint && view.tint_strength > 0) {
    const Vec3 tinted = Vec3{view.tint[0], view.tint[1], view.tint[2]} *
                        shading::diffuse_lighting(s.normal, to_viewer, s.occlusion);
    color = shading::mix(color, tinted, std::min(view.tint_strength, 1.0f));
  }
  return color;
}

}  // namespace strata::render_internal
