// Materials of the multi-layer renderer: textures decoded to linear once per render, and the
// surface (position, normal, uv, Principled inputs) of a fragment from its source triangle.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "lanes.hpp"
#include "render_internal.hpp"
#include "rti_shade.hpp"

namespace strata::render_internal {
namespace {

using shading::Vec3;

Texture texture_of(const ImageView& view, int channel, const std::vector<DecodedImage>& decoded,
                   const ByteTables& tables) {
  Texture t;
  if (view.empty()) return t;
  t.width = view.width;
  t.height = view.height;
  t.channel = channel;
  if (view.bytes) {
    t.bytes = view.bytes;
    t.table = view.srgb ? tables.srgb : tables.linear;
    return t;
  }
  t.texels = view.rgba;
  if (view.srgb)
    for (const DecodedImage& d : decoded)
      if (d.source == view.rgba && d.width == view.width && d.height == view.height) t.texels = d.linear.get();
  return t;
}


}  // namespace

std::vector<DecodedImage> srgb_images(const std::vector<LayerView>& layers) {
  std::vector<DecodedImage> out;
  for (const LayerView& layer : layers)
    for (const MaterialView& m : layer.materials)
      for (const ImageView* view : {&m.base_color, &m.normal, &m.roughness, &m.metallic, &m.occlusion}) {
        if (view->empty() || !view->srgb || view->bytes) continue;
        bool known = false;
        for (const DecodedImage& d : out)
          known |= d.source == view->rgba && d.width == view->width && d.height == view->height;
        if (!known) out.push_back(DecodedImage{view->rgba, view->width, view->height, {}});
      }
  return out;
}

STRATA_CPU_CLONES void decode_texels(DecodedImage& image, std::size_t first, std::size_t count) {
  // 8 texels at a time: rgba quads to channel vectors, rgb decoded, alpha kept (it is linear)
  auto decode_group = [](Float4 (&q)[group]) {
    Float8 channel[4];
    quads_to_channels(q, channel);
    for (int c = 0; c < 3; ++c) channel[c] = decode_srgb(channel[c]);
    channels_to_quads(channel, q);
  };
  const float* in = image.source + first * 4;
  float* out = image.linear.get() + first * 4;
  Float4 q[group];
  std::size_t i = 0;
  for (; i + group <= count; i += group) {
    std::memcpy(q, in + i * 4, sizeof q);
    decode_group(q);
    std::memcpy(out + i * 4, q, sizeof q);
  }
  if (i == count) return;
  const std::size_t rest = (count - i) * sizeof q[0];  // the last texels, padded
  std::memset(q, 0, sizeof q);
  std::memcpy(q, in + i * 4, rest);
  decode_group(q);
  std::memcpy(out + i * 4, q, rest);
}

void make_byte_tables(ByteTables& out) {
  // the sRGB values through decode_texels itself, on every byte's float in all four channels
  std::vector<float> floats(256 * 4);
  for (int b = 0; b < 256; ++b)
    for (int c = 0; c < 4; ++c) floats[std::size_t(b) * 4 + std::size_t(c)] = byte_to_float(uint8_t(b));
  DecodedImage image{floats.data(), 256, 1, {}};
  image.linear.reset(floats.size());
  decode_texels(image, 0, 256);
  for (int b = 0; b < 256; ++b)
    for (int c = 0; c < 4; ++c) {
      out.srgb[c][b] = image.linear.get()[std::size_t(b) * 4 + std::size_t(c)];
      out.linear[c][b] = byte_to_float(uint8_t(b));
    }
}

void prepare_material(const MaterialView& view, const std::vector<DecodedImage>& decoded, const ByteTables& tables,
                      PreparedMaterial& out) {
  out = PreparedMaterial{};
  out.base_color = texture_of(view.base_color, 0, decoded, tables);
  out.normal = texture_of(view.normal, 0, decoded, tables);
  out.roughness = texture_of(view.roughness, view.roughness_channel, decoded, tables);
  out.metallic = texture_of(view.metallic, view.metallic_channel, decoded, tables);
  out.occlusion = texture_of(view.occlusion, view.occlusion_channel, decoded, tables);
  out.base_color_factor = {view.base_color_factor[0], view.base_color_factor[1], view.base_color_factor[2]};
  out.normal_strength = view.normal_strength;
  out.roughness_factor = view.roughness_factor;
  out.metallic_factor = view.metallic_factor;
}

namespace {

// fragments per batch: the attributes of a batch stay in L1, and the loops over it are long
// enough for the compiler's SIMD code to pay off
constexpr std::size_t batch_size = 32;
using Lanes = float[batch_size];

// one batch as a structure of arrays (what the vectorised loops read and write)
struct Batch {
  Lanes position[3];
  Lanes normal[3];   // interpolated, not normalized
  Lanes tangent[3];  // d position / d u (not normalized)
  Lanes sign;        // bitangent sign
  Lanes facing;      // +1 seen from outside, -1 from inside
  Lanes uv[2];
  Lanes base[3];     // base colour, factor x texture
  Lanes roughness, metallic, occlusion;
  Lanes texel[4];    // normal-map texel, rgba (where the material has a normal map; alpha unused)
  Lanes relit[3];    // the RTI's colour, where the layer has one (rti_shade.cpp)
  Lanes has_relit;   // 1 where `relit` replaces the PBR result (set for RTI layers only)
};

// the shading normal of a batch, one choice for all its fragments (all of one material)
enum class NormalSource {
  geometric,  // no normal map: the mesh's normal
  mapped,     // a normal map at strength 1: its normal (no blend)
  blended,    // a normal map at another strength: Blender's blend towards the mesh's normal
};

// the material index of triangle t (beyond the slots: the last one, as Blender does)
std::size_t material_index(const PreparedLayer& layer, const MeshView& mesh, std::size_t t) {
  const std::size_t m = mesh.tri_materials ? std::size_t(std::max(0, mesh.tri_materials[t])) : 0;
  return std::min(m, layer.materials.size() - 1);
}

static_assert(batch_size % group == 0, "a batch is whole groups of lanes");

// the rgba of the texel at `offset` (its index x 4) and of the one after it: 8 floats, of a float
// texture or, through its table, of an 8-bit one
template <bool bytes>
inline Float8 texel_pair(const Texture& t, uint32_t offset) {
  if constexpr (!bytes) {
    return load8(t.texels + offset);
  } else {
    const uint8_t* b = t.bytes + offset;
    Float8 v;
    for (int i = 0; i < 8; ++i) v[i] = t.table[i & 3][b[i]];
    return v;
  }
}
template <bool bytes>
inline Float4 texel_quad(const Texture& t, uint32_t offset) {
  Float4 q;
  if constexpr (!bytes) {
    std::memcpy(&q, t.texels + offset, sizeof q);  // may be unaligned
  } else {
    const uint8_t* b = t.bytes + offset;
    for (int i = 0; i < 4; ++i) q[i] = t.table[i][b[i]];
  }
  return q;
}

// the four channels of the 8 texels at offsets `offset` (texel index x 4), one vector per channel
template <bool bytes>
inline void texels_by_channel(const Texture& t, const uint32_t* offset, Float8 (&channel)[4]) {
  Float4 q[8];
  for (std::size_t i = 0; i < group; ++i) q[i] = texel_quad<bytes>(t, offset[i]);
  quads_to_channels(q, channel);
}

// (lane k | lane k + 4) quads to one vector per channel: the in-lane 4 x 4 transposes of
// quads_to_channels
inline void pairs_to_channels(const Float8 (&q)[4], Float8 (&channel)[4]) {
  const Float8 ab_low = __builtin_shufflevector(q[0], q[1], 0, 8, 1, 9, 4, 12, 5, 13);
  const Float8 ab_high = __builtin_shufflevector(q[0], q[1], 2, 10, 3, 11, 6, 14, 7, 15);
  const Float8 cd_low = __builtin_shufflevector(q[2], q[3], 0, 8, 1, 9, 4, 12, 5, 13);
  const Float8 cd_high = __builtin_shufflevector(q[2], q[3], 2, 10, 3, 11, 6, 14, 7, 15);
  channel[0] = __builtin_shufflevector(ab_low, cd_low, 0, 1, 8, 9, 4, 5, 12, 13);
  channel[1] = __builtin_shufflevector(ab_low, cd_low, 2, 3, 10, 11, 6, 7, 14, 15);
  channel[2] = __builtin_shufflevector(ab_high, cd_high, 0, 1, 8, 9, 4, 5, 12, 13);
  channel[3] = __builtin_shufflevector(ab_high, cd_high, 2, 3, 10, 11, 6, 7, 14, 15);
}

// lanes k and k + 4 of a group, bilinear, as (rgba of lane k | rgba of lane k + 4) in each map,
// where x1 = x0 + 1: a row's two texels are one 32-byte load at (x0, y)
template <int k, bool bytes, std::size_t maps>
inline void pair_lanes(const Texture* const (&t)[maps], const uint32_t (&offset)[4][group], Float8 ax8, Float8 ay8,
                       Float8 (&pairs)[maps][4]) {
  const Float8 ax = __builtin_shufflevector(ax8, ax8, k, k, k, k, k + 4, k + 4, k + 4, k + 4);
  const Float8 ay = __builtin_shufflevector(ay8, ay8, k, k, k, k, k + 4, k + 4, k + 4, k + 4);
  for (std::size_t m = 0; m < maps; ++m) {
    const Texture& p = *t[m];
    const Float8 r0a = texel_pair<bytes>(p, offset[0][k]), r0b = texel_pair<bytes>(p, offset[0][k + 4]);
    const Float8 r1a = texel_pair<bytes>(p, offset[2][k]), r1b = texel_pair<bytes>(p, offset[2][k + 4]);
    const Float8 p00 = __builtin_shufflevector(r0a, r0b, 0, 1, 2, 3, 8, 9, 10, 11);
    const Float8 p10 = __builtin_shufflevector(r0a, r0b, 4, 5, 6, 7, 12, 13, 14, 15);
    const Float8 p01 = __builtin_shufflevector(r1a, r1b, 0, 1, 2, 3, 8, 9, 10, 11);
    const Float8 p11 = __builtin_shufflevector(r1a, r1b, 4, 5, 6, 7, 12, 13, 14, 15);
    const Float8 bottom = p00 + ax * (p10 - p00), top = p01 + ax * (p11 - p01);
    pairs[m][k] = bottom + ay * (top - bottom);
  }
}

// bilinear, repeat wrap, texel centres at (i + 0.5) / size, v = 0 at the bottom row: all four
// channels of lanes [0, n) of each of `maps` textures of one size (t[0]'s) into out[m]
// (channel-major), 8 lanes at a time; the maps share the texel offsets and weights, and are all
// float textures or all 8-bit ones (`bytes`). Lanes past n up to the group's end are computed too
// (from whatever their uv holds: every index is in range whatever the input).
template <bool bytes, std::size_t maps>
inline __attribute__((always_inline)) void sample_lanes_of(const Texture* const (&t)[maps], const Lanes& u,
                                                           const Lanes& v, std::size_t n,
                                                           Lanes (*const (&out)[maps])[4]) {
  const int32_t w = t[0]->width, h = t[0]->height;
  const Float8 fw = Float8{} + float(w), fh = Float8{} + float(h), zero = Float8{}, limit = zero + 1e6f;
  for (std::size_t g = 0; g < batch_size && g < n; g += group) {  // (the first bound for the compiler)
    // repeat: the fractional part first (exact in floats), so every index below is in range;
    // a NaN or absurd uv reads texel 0, never out of bounds
    Float8 fu = load8(u + g), fv = load8(v + g);
    fu = (fu < limit && fu > -limit) ? fu : zero;
    fv = (fv < limit && fv > -limit) ? fv : zero;
    fu -= to_float(floor8(fu));
    fv -= to_float(floor8(fv));
    const Float8 fx = fu * fw - 0.5f, fy = fv * fh - 0.5f;  // in [-0.5, size - 0.5]
    const Int8 ix = floor8(fx), iy = floor8(fy);           // in [-1, size - 1]
    const Float8 ax = fx - to_float(ix), ay = fy - to_float(iy);
    const Int8 x0 = ix < 0 ? ix + w : ix, x1 = ix + 1 >= w ? ix + 1 - w : ix + 1;
    const Int8 y0 = (iy < 0 ? iy + h : iy) * w, y1 = (iy + 1 >= h ? iy + 1 - h : iy + 1) * w;
    // float offsets of (x0, y0), (x1, y0), (x0, y1), (x1, y1): below 2^31 (the largest image has
    // 2^28 texels), and unsigned, so the loads need no sign extension
    uint32_t offset[4][group];
    store8(offset[0], (y0 + x0) * 4);
    store8(offset[1], (y0 + x1) * 4);
    store8(offset[2], (y1 + x0) * 4);
    store8(offset[3], (y1 + x1) * 4);
    const Int8 wraps = ix < 0 || ix + 1 >= w;  // -1 where x1 is not x0 + 1
    uint64_t any_wrap[4];
    std::memcpy(any_wrap, &wraps, sizeof any_wrap);
    if ((any_wrap[0] | any_wrap[1] | any_wrap[2] | any_wrap[3]) == 0) {
      // every lane's two texels of a row are neighbours in memory: one 32-byte load, blended as
      // rgba quads, lanes k and k + 4 in one vector (per channel the operations below)
      Float8 pairs[maps][4];
      pair_lanes<0, bytes>(t, offset, ax, ay, pairs);
      pair_lanes<1, bytes>(t, offset, ax, ay, pairs);
      pair_lanes<2, bytes>(t, offset, ax, ay, pairs);
      pair_lanes<3, bytes>(t, offset, ax, ay, pairs);
      for (std::size_t m = 0; m < maps; ++m) {
        Float8 channel[4];
        pairs_to_channels(pairs[m], channel);
        for (int c = 0; c < 4; ++c) store8((*out[m])[c] + g, channel[c]);
      }
      continue;
    }
    for (std::size_t m = 0; m < maps; ++m) {
      Float8 p00[4], p10[4], p01[4], p11[4];
      texels_by_channel<bytes>(*t[m], offset[0], p00);
      texels_by_channel<bytes>(*t[m], offset[1], p10);
      texels_by_channel<bytes>(*t[m], offset[2], p01);
      texels_by_channel<bytes>(*t[m], offset[3], p11);
      for (int c = 0; c < 4; ++c) {
        const Float8 bottom = p00[c] + ax * (p10[c] - p00[c]), top = p01[c] + ax * (p11[c] - p01[c]);
        store8((*out[m])[c] + g, bottom + ay * (top - bottom));
      }
    }
  }
}
template <std::size_t maps>
inline __attribute__((always_inline)) void sample_lanes(const Texture* const (&t)[maps], const Lanes& u, const Lanes& v,
                                                        std::size_t n, Lanes (*const (&out)[maps])[4]) {
  if (t[0]->bytes)
    sample_lanes_of<true>(t, u, v, n, out);
  else
    sample_lanes_of<false>(t, u, v, n, out);
}
inline __attribute__((always_inline)) void sample_lanes(const Texture& t, const Lanes& u, const Lanes& v, std::size_t n,
                                                        Lanes (&out)[4]) {
  sample_lanes<1>({&t}, u, v, n, {&out});
}

// lanes of whole groups of 16 (what the gathers below fill: a uv quad holds two lanes)
constexpr std::size_t gather_width = 2 * group;
static_assert(batch_size % gather_width == 0, "a batch is whole gather groups");

// the xyz of 8 lanes' 3-float records (vertex positions, corner normals) at float offsets
// `index[i] * 3`, one vector per component: each record read as 12 bytes (never past the
// array's end), then transposed
typedef double Double2 __attribute__((vector_size(16)));
// the quad (a[0], a[1], b[0], b[1]): two 8-byte loads
inline Float4 pair_quad(const float* a, const float* b) {
  double low, high;
  std::memcpy(&low, a, sizeof low);
  std::memcpy(&high, b, sizeof high);
  const Double2 d{low, high};
  Float4 q;
  std::memcpy(&q, &d, sizeof q);
  return q;
}

template <class Index>
inline void gather_xyz(const float* data, const Index* index, Lanes (&out)[3], std::size_t g) {
  Float4 q[group];
  for (std::size_t i = 0; i < group; ++i) {
    const float* p = data + std::size_t(index[g + i]) * 3;
    q[i] = pair_quad(p, p);  // x y x y
    q[i][2] = p[2];
  }
  Float8 channel[4];
  quads_to_channels(q, channel);
  for (int k = 0; k < 3; ++k) store8(out[k] + g, channel[k]);
}

// geometry of lanes [0, n): the corners' indices loaded per fragment, their records gathered 8
// or 16 lanes at a time and transposed to one vector per component, then interpolated
// (position, normal, uv) and the tangent frame derived in loops without branches, which vectorise
inline __attribute__((always_inline)) void gather_geometry(const MeshView& mesh, bool want_tangents, const ShadeRequests& requests,
                                                         std::size_t first, std::size_t n, Batch& b) {
  const bool has_uvs = mesh.loop_uvs != nullptr, has_normals = mesh.loop_normals != nullptr;
  const bool loop_tangents = want_tangents && mesh.loop_tangents != nullptr;
  const bool derived_tangents = want_tangents && !loop_tangents;
  Lanes position[3][3], uv[3][2], normal[3][3], tangent[3][3], b1, b2;  // [corner][component]
  uint32_t vertices[3][batch_size];  // the corners' vertex indices (int32 in the mesh)
  std::size_t loops[3][batch_size];  // the corners' loop indices
  const bool want_loops = has_uvs || has_normals || loop_tangents;
  const uint32_t* tri = requests.tri + first;
  for (std::size_t i = 0; i < n; ++i) {
    b1[i] = requests.b1[first + i];
    b2[i] = requests.b2[first + i];
  }
  if (!requests.facing)
    for (std::size_t i = 0; i < n; ++i) b.facing[i] = 1.0f;
  else
    for (std::size_t i = 0; i < n; ++i) b.facing[i] = requests.facing[first + i];
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) vertices[c][i] = uint32_t(mesh.tri_vertices[std::size_t(tri[i]) * 3 + c]);
  if (want_loops) {
    if (mesh.tri_loops)
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) loops[c][i] = std::size_t(mesh.tri_loops[std::size_t(tri[i]) * 3 + c]);
    else
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) loops[c][i] = std::size_t(tri[i]) * 3 + c;
  }
  // the lanes past n up to the last gather group's end repeat lane 0 (valid indices; their
  // results are never read)
  const std::size_t padded = (n + gather_width - 1) / gather_width * gather_width;
  for (std::size_t i = n; i < padded; ++i)
    for (int c = 0; c < 3; ++c) {
      vertices[c][i] = vertices[c][0];
      loops[c][i] = want_loops ? loops[c][0] : 0;
    }
  for (std::size_t g = 0; g < padded; g += group)
    for (int c = 0; c < 3; ++c) gather_xyz(mesh.positions, vertices[c], position[c], g);
  if (has_uvs)  // 16 lanes per corner: lanes g + j and g + 8 + j share a quad (u, v, u, v)
    for (std::size_t g = 0; g < padded; g += gather_width)
      for (int c = 0; c < 3; ++c) {
        Float4 q[group];
        for (std::size_t j = 0; j < group; ++j) {
          q[j] = pair_quad(mesh.loop_uvs + loops[c][g + j] * 2, mesh.loop_uvs + loops[c][g + group + j] * 2);
        }
        Float8 channel[4];
        quads_to_channels(q, channel);
        store8(uv[c][0] + g, channel[0]);
        store8(uv[c][1] + g, channel[1]);
        store8(uv[c][0] + g + group, channel[2]);
        store8(uv[c][1] + g + group, channel[3]);
      }
  else
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 2; ++k)
        for (std::size_t i = 0; i < n; ++i) uv[c][k][i] = 0.0f;
  if (has_normals)
    for (std::size_t g = 0; g < padded; g += group)
      for (int c = 0; c < 3; ++c) gather_xyz(mesh.loop_normals, loops[c], normal[c], g);
  for (std::size_t i = 0; i < n; ++i) b.sign[i] = 1.0f;
  if (loop_tangents)
    for (std::size_t i = 0; i < n; ++i) {
      b.sign[i] = mesh.loop_tangents[loops[0][i] * 4 + 3];
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) tangent[c][k][i] = mesh.loop_tangents[loops[c][i] * 4 + k];
    }
  auto at = [](const Lanes (&v)[3], std::size_t i) { return Vec3{v[0][i], v[1][i], v[2][i]}; };
  auto store = [](Lanes (&v)[3], std::size_t i, Vec3 x) {
    v[0][i] = x.x;
    v[1][i] = x.y;
    v[2][i] = x.z;
  };
  Lanes w0;  // the first corner's weight
  for (std::size_t i = 0; i < n; ++i) w0[i] = 1.0f - b1[i] - b2[i];
  // a vector attribute of the three corners at the fragment
  auto interpolate = [&](const Lanes (&corners)[3][3], std::size_t i) {
    return at(corners[0], i) * w0[i] + at(corners[1], i) * b1[i] + at(corners[2], i) * b2[i];
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p0 = at(position[0], i), p1 = at(position[1], i), p2 = at(position[2], i);
    store(b.position, i, interpolate(position, i));
    store(b.normal, i, shading::cross(p1 - p0, p2 - p0));  // the face's; not normalized: only signs need it
    for (int k = 0; k < 2; ++k) b.uv[k][i] = uv[0][k][i] * w0[i] + uv[1][k][i] * b1[i] + uv[2][k][i] * b2[i];
    store(b.tangent, i, Vec3{1, 0, 0});
  }
  if (derived_tangents)  // tangent = d position / d u of the triangle; sign from the uv winding
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p0 = at(position[0], i), e1 = at(position[1], i) - p0, e2 = at(position[2], i) - p0;
      const float du1 = uv[1][0][i] - uv[0][0][i], dv1 = uv[1][1][i] - uv[0][1][i];
      const float du2 = uv[2][0][i] - uv[0][0][i], dv2 = uv[2][1][i] - uv[0][1][i];
      const float winding = du1 * dv2 - du2 * dv1 < 0 ? -1.0f : 1.0f;
      const Vec3 t = (e1 * dv2 - e2 * dv1) * winding;
      const Vec3 bitangent = (e2 * du1 - e1 * du2) * winding;
      store(b.tangent, i, t);
      b.sign[i] = shading::dot(shading::cross(at(b.normal, i), t), bitangent) < 0 ? -1.0f : 1.0f;
    }
  if (loop_tangents)
    for (std::size_t i = 0; i < n; ++i) store(b.tangent, i, interpolate(tangent, i));
  if (has_normals)  // after the tangents: those derived from the face use its normal
    for (std::size_t i = 0; i < n; ++i) store(b.normal, i, interpolate(normal, i));
}

// material inputs and texels of lanes [0, n), all of one material
inline __attribute__((always_inline)) void gather_material(const PreparedMaterial& mat, bool textured, bool mapped, std::size_t n, Batch& b) {
  Lanes texel[4];
  const float factor[3] = {mat.base_color_factor.x, mat.base_color_factor.y, mat.base_color_factor.z};
  const bool base_map = textured && !mat.base_color.empty();
  // base colour and normal map of one size (as often): one pass, the offsets and weights shared
  const bool together = base_map && mapped && mat.base_color.width == mat.normal.width &&
                        mat.base_color.height == mat.normal.height &&
                        (mat.base_color.bytes == nullptr) == (mat.normal.bytes == nullptr);
  if (together) sample_lanes<2>({&mat.base_color, &mat.normal}, b.uv[0], b.uv[1], n, {&texel, &b.texel});
  else if (base_map) sample_lanes(mat.base_color, b.uv[0], b.uv[1], n, texel);
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < n; ++i) b.base[c][i] = base_map ? factor[c] * texel[c][i] : factor[c];
  for (std::size_t i = 0; i < n; ++i) {
    b.roughness[i] = mat.roughness_factor;
    b.metallic[i] = mat.metallic_factor;
    b.occlusion[i] = 1.0f;
  }
  if (textured) {
    // one fetch when one image holds roughness, metallic and occlusion (glTF's ORM)
    const Texture* maps[3] = {&mat.roughness, &mat.metallic, &mat.occlusion};
    const Texture* fetched = nullptr;
    for (int k = 0; k < 3; ++k) {
      const Texture& map = *maps[k];
      if (map.empty()) continue;
      if (!fetched || fetched->data() != map.data() || fetched->table != map.table || fetched->width != map.width ||
          fetched->height != map.height) {
        sample_lanes(map, b.uv[0], b.uv[1], n, texel);
        fetched = &map;
      }
      const float* channel = texel[map.channel];
      if (k == 0)
        for (std::size_t i = 0; i < n; ++i) b.roughness[i] *= channel[i];
      else if (k == 1)
        for (std::size_t i = 0; i < n; ++i) b.metallic[i] *= channel[i];
      else
        for (std::size_t i = 0; i < n; ++i) b.occlusion[i] = channel[i];
    }
  }
  if (!mapped) return;  // (the lighting reads no texel then)
  if (!together) sample_lanes(mat.normal, b.uv[0], b.uv[1], n, b.texel);
}

// the lighting of lanes [0, count) into `out` (and the shading normal and the direction to the
// viewer, which the tint needs): plain float code without branches or calls, so the loop compiles
// to SIMD (the per-lane formulas are shading.hpp's, the one shading model). The batch's choices
// are compile-time ones, so the loop does no work whose result it would discard.
template <bool perspective, NormalSource source>
inline __attribute__((always_inline)) void light_lanes(const Scene& scene, const Batch& b, float strength, std::size_t count,
                                                       Lanes (&out)[3], Lanes (&normal_out)[3], Lanes (&viewer_out)[3]) {
  const Vec3 camera = perspective ? scene.camera_position : scene.camera_back;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 position{b.position[0][i], b.position[1][i], b.position[2][i]};
    const Vec3 to_viewer = perspective ? shading::normalize(camera - position) : camera;
    const Vec3 normal = shading::normalize(Vec3{b.normal[0][i], b.normal[1][i], b.normal[2][i]}) * b.facing[i];
    shading::Surface s;
    s.base_color = Vec3{b.base[0][i], b.base[1][i], b.base[2][i]};
    s.roughness = b.roughness[i];
    s.metallic = b.metallic[i];
    s.occlusion = b.occlusion[i];
    s.normal = normal;
    if (source != NormalSource::geometric) {
      const Vec3 tangent = Vec3{b.tangent[0][i], b.tangent[1][i], b.tangent[2][i]} * b.facing[i];
      const float texel[3] = {b.texel[0][i], b.texel[1][i], b.texel[2][i]};
      s.normal = source == NormalSource::mapped ? shading::map_unit_normal(normal, tangent, b.sign[i], texel)
                                                : shading::perturb_unit_normal(normal, tangent, b.sign[i], texel, strength);
    }
    const Vec3 color = shading::shade(s, to_viewer);
    out[0][i] = color.x;
    out[1][i] = color.y;
    out[2][i] = color.z;
    normal_out[0][i] = s.normal.x;
    normal_out[1][i] = s.normal.y;
    normal_out[2][i] = s.normal.z;
    viewer_out[0][i] = to_viewer.x;
    viewer_out[1][i] = to_viewer.y;
    viewer_out[2][i] = to_viewer.z;
  }
}

// the RTI's relit colour of lanes [0, n) where the layer shows an RTI (a scalar call per lane: only
// RTI layers pay for it); false when the layer shows none (then `relit` and `has_relit` are unset)
bool gather_rti(const LayerView& view, ShadingMode mode, std::size_t n, Batch& b) {
  const bool rti = !view.rti.empty() && view.mesh.loop_uvs;
  if (!rti) return false;
  for (std::size_t i = 0; i < n; ++i) {
    b.has_relit[i] = 0.0f;
    const float uv[2] = {b.uv[0][i], b.uv[1][i]};
    Vec3 color;
    if (!rti_shade_fragment(view.rti, mode, uv, color)) continue;
    b.relit[0][i] = color.x;
    b.relit[1][i] = color.y;
    b.relit[2][i] = color.z;
    b.has_relit[i] = 1.0f;
  }
  return true;
}

// one batch of fragments of one material: gather, then light, then the RTI's colour and the tint
// where the layer has them (compiled per instruction set; the helpers are forced inline so that
// all of it is in the clone's)
STRATA_CPU_CLONES __attribute__((flatten)) void shade_batch(const Scene& scene, const LayerView& view, const PreparedMaterial& mat,
                                                             const ShadeRequests& requests, std::size_t first, std::size_t n) {
  const MeshView& mesh = view.mesh;
  const ShadingMode mode = scene.settings->shading;
  const bool mapped = mode != ShadingMode::geometry && mesh.loop_uvs && !mat.normal.empty();
  Batch b;
  gather_geometry(mesh, mapped, requests, first, n, b);
  gather_material(mat, mode == ShadingMode::pbr && mesh.loop_uvs, mapped, n, b);
  const bool relit = gather_rti(view, mode, n, b);
  Lanes out[3], normal[3], viewer[3];
  const NormalSource source = !mapped ? NormalSource::geometric
                              : mat.normal_strength == 1.0f ? NormalSource::mapped : NormalSource::blended;
  const float strength = mat.normal_strength;
  if (scene.perspective) {
    if (source == NormalSource::geometric) light_lanes<true, NormalSource::geometric>(scene, b, strength, n, out, normal, viewer);
    else if (source == NormalSource::mapped) light_lanes<true, NormalSource::mapped>(scene, b, strength, n, out, normal, viewer);
    else light_lanes<true, NormalSource::blended>(scene, b, strength, n, out, normal, viewer);
  } else {
    if (source == NormalSource::geometric) light_lanes<false, NormalSource::geometric>(scene, b, strength, n, out, normal, viewer);
    else if (source == NormalSource::mapped) light_lanes<false, NormalSource::mapped>(scene, b, strength, n, out, normal, viewer);
    else light_lanes<false, NormalSource::blended>(scene, b, strength, n, out, normal, viewer);
  }
  if (relit)
    for (int c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < n; ++i) out[c][i] = b.has_relit[i] != 0.0f ? b.relit[c][i] : out[c][i];
  if (view.has_tint && view.tint_strength > 0) {
    const Vec3 tint{view.tint[0], view.tint[1], view.tint[2]};
    const float tint_strength = std::min(view.tint_strength, 1.0f);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 shading_normal{normal[0][i], normal[1][i], normal[2][i]}, to_viewer{viewer[0][i], viewer[1][i], viewer[2][i]};
      const Vec3 color = shading::mix(Vec3{out[0][i], out[1][i], out[2][i]},
                                      tint * shading::diffuse_lighting(shading_normal, to_viewer, b.occlusion[i]), tint_strength);
      out[0][i] = color.x;
      out[1][i] = color.y;
      out[2][i] = color.z;
    }
  }
  for (int c = 0; c < 3; ++c) std::copy(out[c], out[c] + n, requests.color[c] + first);
}

}  // namespace

void shade_fragments(const Scene& scene, std::size_t layer_index, const ShadeRequests& requests, std::size_t first,
                     std::size_t count) {
  const PreparedLayer& layer = scene.layers[layer_index];
  const MeshView& mesh = layer.view->mesh;
  const uint32_t* tri = requests.tri;
  // batches of consecutive fragments of one material (most layers have one: then any run is)
  const bool one_material = layer.materials.size() == 1;
  const std::size_t end = first + count;
  while (first < end) {
    const std::size_t m = one_material ? 0 : material_index(layer, mesh, tri[first]);
    std::size_t n = one_material ? std::min(batch_size, end - first) : 1;
    while (n < batch_size && first + n < end && material_index(layer, mesh, tri[first + n]) == m) ++n;
    shade_batch(scene, *layer.view, layer.materials[m], requests, first, n);
    first += n;
  }
}

}  // namespace strata::render_internal
