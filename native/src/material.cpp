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

// copies `channels` channels starting at `first` of an RGBA image, decoding sRGB when asked
void prepare_texture(const ImageView& view, int first, int channels, Texture& out) {
  out = Texture{};
  if (view.empty()) return;
  out.width = view.width;
  out.height = view.height;
  out.channels = channels;
  const std::size_t n = view.pixel_count();
  out.texels.resize(n * std::size_t(channels));
  const SrgbTable& table = srgb_table();
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < channels; ++c) {
      const float v = view.rgba[i * 4 + first + c];
      out.texels[i * channels + c] = view.srgb ? table(v) : v;
    }
}

// bilinear, repeat wrap, texel centres at (i + 0.5) / size, v = 0 at the bottom row
void sample(const Texture& t, float u, float v, float* result) {
  if (!std::isfinite(u) || !std::isfinite(v)) u = v = 0;
  const float fx = u * float(t.width) - 0.5f, fy = v * float(t.height) - 0.5f;
  const float flx = std::floor(fx), fly = std::floor(fy);
  const float ax = fx - flx, ay = fy - fly;
  const auto wrap = [](double i, int n) {
    const double m = std::fmod(i, double(n));
    int r = static_cast<int>(m < 0 ? m + n : m);
    return r >= n ? 0 : r;
  };
  const int x0 = wrap(flx, t.width), x1 = wrap(double(flx) + 1, t.width);
  const int y0 = wrap(fly, t.height), y1 = wrap(double(fly) + 1, t.height);
  const int c = t.channels;
  const float* p00 = t.texels.data() + (std::size_t(y0) * t.width + x0) * c;
  const float* p10 = t.texels.data() + (std::size_t(y0) * t.width + x1) * c;
  const float* p01 = t.texels.data() + (std::size_t(y1) * t.width + x0) * c;
  const float* p11 = t.texels.data() + (std::size_t(y1) * t.width + x1) * c;
  for (int i = 0; i < c; ++i) {
    const float bottom = p00[i] + ax * (p10[i] - p00[i]);
    const float top = p01[i] + ax * (p11[i] - p01[i]);
    result[i] = bottom + ay * (top - bottom);
  }
}

Vec3 load3(const float* p) { return {p[0], p[1], p[2]}; }

}  // namespace

Status prepare_material(const MaterialView& view, PreparedMaterial& out) {
  out = PreparedMaterial{};
  prepare_texture(view.base_color, 0, 3, out.base_color);
  prepare_texture(view.normal, 0, 3, out.normal);
  prepare_texture(view.roughness, view.roughness_channel, 1, out.roughness);
  prepare_texture(view.metallic, view.metallic_channel, 1, out.metallic);
  prepare_texture(view.occlusion, view.occlusion_channel, 1, out.occlusion);
  out.base_color_factor = {view.base_color_factor[0], view.base_color_factor[1], view.base_color_factor[2]};
  out.normal_strength = view.normal_strength;
  out.roughness_factor = view.roughness_factor;
  out.metallic_factor = view.metallic_factor;
  return {};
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
  const Vec3 face_normal = shading::normalize(shading::cross(p1 - p0, p2 - p0));

  Vec3 normal = face_normal;
  if (mesh.loop_normals) {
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
      sample(mat.base_color, uv[0], uv[1], texel);
      s.base_color = s.base_color * load3(texel);
    }
    if (!mat.roughness.empty()) {
      sample(mat.roughness, uv[0], uv[1], texel);
      s.roughness *= texel[0];
    }
    if (!mat.metallic.empty()) {
      sample(mat.metallic, uv[0], uv[1], texel);
      s.metallic *= texel[0];
    }
    if (!mat.occlusion.empty()) {
      sample(mat.occlusion, uv[0], uv[1], texel);
      s.occlusion = texel[0];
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
      sign = shading::dot(shading::cross(face_normal, tangent), bitangent) < 0 ? -1.0f : 1.0f;
    }
    if (!front) tangent = tangent * -1.0f;
    float texel[3];
    sample(mat.normal, uv[0], uv[1], texel);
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
