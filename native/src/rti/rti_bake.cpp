// Baking an RTI's normals and albedo into a layer's UV space.
//
// Every texel inside one of the layer's UV triangles gets a surface point (barycentric in UV
// space), then an RTI pixel: the same uv (RTI image = texture space) or the point's projection
// through the RTI camera (view + projection matrices of a Blender camera standing where the RTI
// camera stood). The RTI normal is in the RTI image's frame (+x right, +y up, +z to the camera);
// it is turned into the layer's tangent space (T along U, B along V, N the surface normal), which
// is what Blender's Normal Map node reads. In projection, texels facing away from the camera or
// hidden behind nearer geometry (a depth buffer of the layer seen from the camera) stay empty.
#include <algorithm>
#include <cmath>

#include "strata/image.hpp"
#include "strata/rti.hpp"

namespace strata {
namespace {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec3 normalized(Vec3 a) {
  const double l = std::sqrt(dot(a, a));
  return l > 1e-30 ? a * (1.0 / l) : Vec3{0, 0, 1};
}

// row-major 4x4 times (p, 1)
void transform(const std::array<float, 16>& m, Vec3 p, double out[4]) {
  for (int r = 0; r < 4; ++r) out[r] = m[r * 4] * p.x + m[r * 4 + 1] * p.y + m[r * 4 + 2] * p.z + m[r * 4 + 3];
}

struct Camera {
  std::array<float, 16> view{}, projection{};
  Vec3 position;     // camera centre in world space
  Vec3 axis[3];      // world directions of the camera's x (right), y (up), z (towards the viewer)
  bool orthographic = false;
  Vec3 forward;      // orthographic: direction the camera looks
  int width = 0, height = 0;
  std::vector<float> depth;  // ndc z of the nearest surface per RTI pixel

  // world -> RTI pixel coordinates (continuous, pixel centres at +0.5) and ndc depth
  bool project(Vec3 p, double& s, double& t, double& z) const {
    double v[4], c[4];
    transform(view, p, v);
    double pv[4];
    for (int r = 0; r < 4; ++r) pv[r] = projection[r * 4] * v[0] + projection[r * 4 + 1] * v[1] + projection[r * 4 + 2] * v[2] + projection[r * 4 + 3] * v[3];
    for (int r = 0; r < 4; ++r) c[r] = pv[r];
    if (!(c[3] > 1e-12)) return false;
    const double nx = c[0] / c[3], ny = c[1] / c[3];
    z = c[2] / c[3];
    s = (nx + 1.0) * 0.5 * width;
    t = (ny + 1.0) * 0.5 * height;  // ndc y up = bottom row first
    return std::isfinite(s) && std::isfinite(t) && std::isfinite(z);
  }
};

// a pixel index from a coordinate that may lie far outside [0, size) (finite, e.g. 1e18, or
// NaN): clamped to [-1, size] before the conversion to int, which is undefined out of range
int to_index(double t, int size) {
  if (!(t > -1.0)) return -1;
  if (!(t < double(size))) return size;
  return int(t);
}

bool setup_camera(const RtiBakeOptions& o, int width, int height, Camera& cam) {
  cam.view = o.view;
  cam.projection = o.projection;
  cam.width = width;
  cam.height = height;
  for (float v : o.view)
    if (!std::isfinite(v)) return false;
  for (float v : o.projection)
    if (!std::isfinite(v)) return false;
  // view = [R | t] (camera from world, maybe scaled): centre = -R^-1 t; axes = rows of R
  const auto& m = o.view;
  Vec3 r0{m[0], m[1], m[2]}, r1{m[4], m[5], m[6]}, r2{m[8], m[9], m[10]};
  const double det = dot(r0, cross(r1, r2));
  if (!(std::fabs(det) > 1e-20)) return false;
  // inverse of a 3x3 by cofactors: columns of the inverse are cross products of rows / det
  const Vec3 c0 = cross(r1, r2) * (1.0 / det), c1 = cross(r2, r0) * (1.0 / det), c2 = cross(r0, r1) * (1.0 / det);
  const Vec3 t{m[3], m[7], m[11]};
  cam.position = (c0 * t.x + c1 * t.y + c2 * t.z) * -1.0;
  cam.axis[0] = normalized(r0);
  cam.axis[1] = normalized(r1);
  cam.axis[2] = normalized(r2);
  cam.orthographic = std::fabs(o.projection[15] - 1.0f) < 1e-6f && std::fabs(o.projection[14]) < 1e-6f;
  cam.forward = cam.axis[2] * -1.0;
  return true;
}

// the layer's depth as the RTI camera sees it (nearest ndc z per RTI pixel)
void render_depth(const MeshView& mesh, Camera& cam) {
  cam.depth.assign(static_cast<std::size_t>(cam.width) * cam.height, HUGE_VALF);
  for (std::size_t tri = 0; tri < mesh.triangle_count; ++tri) {
    double s[3], t[3], z[3];
    bool ok = true;
    for (int c = 0; c < 3; ++c) {
      const float* p = mesh.position(mesh.vertex(tri, c));
      ok = ok && cam.project({p[0], p[1], p[2]}, s[c], t[c], z[c]);
    }
    if (!ok) continue;  // crosses the camera plane: skipped (it cannot hide the layer's own texels reliably)
    const double area = (s[1] - s[0]) * (t[2] - t[0]) - (s[2] - s[0]) * (t[1] - t[0]);
    if (std::fabs(area) < 1e-12) continue;
    const int x0 = std::max(0, to_index(std::floor(std::min({s[0], s[1], s[2]})), cam.width)),
              x1 = std::min(cam.width - 1, to_index(std::ceil(std::max({s[0], s[1], s[2]})), cam.width));
    const int y0 = std::max(0, to_index(std::floor(std::min({t[0], t[1], t[2]})), cam.height)),
              y1 = std::min(cam.height - 1, to_index(std::ceil(std::max({t[0], t[1], t[2]})), cam.height));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double l0 = ((s[1] - px) * (t[2] - py) - (s[2] - px) * (t[1] - py)) / area;
        const double l1 = ((s[2] - px) * (t[0] - py) - (s[0] - px) * (t[2] - py)) / area;
        const double l2 = 1.0 - l0 - l1;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
        float& d = cam.depth[static_cast<std::size_t>(y) * cam.width + x];
        d = std::min(d, float(l0 * z[0] + l1 * z[1] + l2 * z[2]));
      }
  }
}

// bilinear lookup of an n-channel map at continuous pixel coordinates (centres at +0.5)
void sample_n(const float* map, int n, int w, int h, double s, double t, double* out) {
  const double x = std::min(std::max(s - 0.5, 0.0), double(w - 1)), y = std::min(std::max(t - 0.5, 0.0), double(h - 1));
  const int x0 = int(x), y0 = int(y), x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int xx, int yy, int c) { return double(map[(static_cast<std::size_t>(yy) * w + xx) * n + c]); };
  for (int c = 0; c < n; ++c)
    out[c] = (at(x0, y0, c) * (1 - fx) + at(x1, y0, c) * fx) * (1 - fy) + (at(x0, y1, c) * (1 - fx) + at(x1, y1, c) * fx) * fy;
}

void sample3(const std::vector<float>& map, int w, int h, double s, double t, double out[3]) {
  sample_n(map.data(), 3, w, h, s, t, out);
}

// the coefficient planes of a bake: value k of texel i (layout at rti_texel_floats)
struct CoefficientMaps {
  float* rgba = nullptr;
  std::size_t texels = 0;
  int floats = 0;  // per texel
  float& at(std::size_t texel, int k) const { return rgba[(std::size_t(k / 3) * texels + texel) * 4 + k % 3]; }
};

// the RTI's coefficients, lrgb colour and normal at continuous RTI pixel coordinates (s, t)
void sample_coefficients(const Rti& rti, const std::vector<float>& normals, double s, double t,
                         const CoefficientMaps& maps, std::size_t texel) {
  double values[max_rti_planes * 3];
  const int stride = rti.stride();
  sample_n(rti.coefficients.data(), stride, rti.width, rti.height, s, t, values);
  int k = stride;
  if (rti.color == RtiColor::lrgb) {
    sample_n(rti.rgb.data(), 3, rti.width, rti.height, s, t, values + k);
    k += 3;
  }
  double n[3];
  sample3(normals, rti.width, rti.height, s, t, n);
  const Vec3 unit = normalized({n[0], n[1], n[2]});
  values[k] = unit.x, values[k + 1] = unit.y, values[k + 2] = unit.z;
  for (int i = 0; i < maps.floats; ++i) maps.at(texel, i) = float(values[i]);
}

}  // namespace

int rti_texel_floats(RtiColor color, int terms) {
  return (color == RtiColor::rgb ? 3 * terms : terms) + (color == RtiColor::lrgb ? 3 : 0) + 3;
}

Status rti_bake(const Rti& rti, const MeshView& mesh, const RtiBakeOptions& options, RtiBakeResult& out,
                Progress* progress) {
  out = RtiBakeResult{};
  STRATA_TRY(rti.validate());
  STRATA_TRY(mesh.validate("layer"));
  if (!mesh.has_uvs()) return Status::invalid("layer: the mesh has no UV map to bake the RTI into");
  for (std::size_t i = 0; i < mesh.vertex_count * 3; ++i)
    if (!std::isfinite(mesh.positions[i]))
      return Status::invalid("layer: vertex " + std::to_string(i / 3) + " has a non-finite coordinate (NaN or Inf)");
  STRATA_TRY(check_image_size(options.width, options.height, "baked RTI maps"));
  if (options.dilate < 0 || options.dilate > 64) return Status::invalid("bake: dilate must be 0 to 64 texels");
  Camera cam;
  const bool projection = options.mapping == RtiMapping::projection;
  if (projection) {
    if (!setup_camera(options, rti.width, rti.height, cam))
      return Status::invalid("bake: the camera's view and projection matrices must be finite and invertible");
    render_depth(mesh, cam);
  }
  const int W = options.width, H = options.height;
  const std::size_t texels = static_cast<std::size_t>(W) * H;
  CoefficientMaps maps;
  if (options.coefficients) {
    const int planes = rti_coefficient_planes(rti.color, rti.terms);
    const double gib = double(texels) * planes * 16.0 / double(1u << 30);
    if (gib > 4.0)
      return Status::memory("bake: " + std::to_string(W) + " x " + std::to_string(H) + " coefficient maps of " +
                            std::to_string(planes) + " planes would need " + std::to_string(int(gib)) +
                            " GiB; the limit is 4 GiB (choose a smaller map size)");
    out.coefficient_planes = planes;
    out.coefficient_rgba.assign(texels * planes * 4, 0.0f);
    for (std::size_t i = 3; i < out.coefficient_rgba.size(); i += 4) out.coefficient_rgba[i] = 1.0f;
    maps = {out.coefficient_rgba.data(), texels, rti_texel_floats(rti.color, rti.terms)};
  }
  std::vector<float> normals, albedo;
  STRATA_TRY(rti_normals_albedo(rti, normals, albedo, nullptr));
  if (!Progress::step(progress, 0.3)) return Status::cancelled();

  out.width = W;
  out.height = H;
  out.normal_rgba.assign(texels * 4, 1.0f);
  for (std::size_t i = 0; i < texels; ++i) out.normal_rgba[i * 4] = out.normal_rgba[i * 4 + 1] = 0.5f;
  out.albedo_rgba.assign(texels * 4, 0.0f);
  std::vector<uint8_t> state(texels, 0);  // 0 outside the UVs, 1 inside but unseen, 2 baked

  for (std::size_t tri = 0; tri < mesh.triangle_count; ++tri) {
    if ((tri & 0x3ff) == 0 && !Progress::step(progress, 0.3 + 0.6 * double(tri) / double(mesh.triangle_count)))
      return Status::cancelled();
    Vec3 p[3], n[3];
    double u[3], v[3];
    Vec3 tan[3];
    double sign[3] = {1, 1, 1};
    for (int c = 0; c < 3; ++c) {
      const float* q = mesh.position(mesh.vertex(tri, c));
      p[c] = {q[0], q[1], q[2]};
      const std::size_t loop = mesh.loop(tri, c);
      u[c] = mesh.loop_uvs[loop * 2];
      v[c] = mesh.loop_uvs[loop * 2 + 1];
    }
    const Vec3 face = normalized(cross(p[1] - p[0], p[2] - p[0]));
    // per-triangle tangent from positions and UVs (used when the mesh brings none)
    const double du1 = u[1] - u[0], dv1 = v[1] - v[0], du2 = u[2] - u[0], dv2 = v[2] - v[0];
    const double uv_area = du1 * dv2 - du2 * dv1;
    if (!std::isfinite(uv_area) || std::fabs(uv_area) < 1e-14) continue;
    const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    const Vec3 face_t = (e1 * dv2 - e2 * dv1) * (1.0 / uv_area);
    const Vec3 face_b = (e2 * du1 - e1 * du2) * (1.0 / uv_area);
    for (int c = 0; c < 3; ++c) {
      const std::size_t loop = mesh.loop(tri, c);
      n[c] = mesh.has_normals() ? Vec3{mesh.loop_normals[loop * 3], mesh.loop_normals[loop * 3 + 1], mesh.loop_normals[loop * 3 + 2]}
                                : face;
      if (mesh.has_tangents()) {
        const float* tg = mesh.loop_tangents + loop * 4;
        tan[c] = {tg[0], tg[1], tg[2]};
        sign[c] = tg[3] < 0 ? -1.0 : 1.0;
      } else {
        tan[c] = face_t;
        sign[c] = dot(cross(n[c], face_t), face_b) < 0 ? -1.0 : 1.0;
      }
    }
    double tx[3], ty[3];
    for (int c = 0; c < 3; ++c) tx[c] = u[c] * W, ty[c] = v[c] * H;
    const double area = (tx[1] - tx[0]) * (ty[2] - ty[0]) - (tx[2] - tx[0]) * (ty[1] - ty[0]);
    const int x0 = std::max(0, to_index(std::floor(std::min({tx[0], tx[1], tx[2]})), W)),
              x1 = std::min(W - 1, to_index(std::ceil(std::max({tx[0], tx[1], tx[2]})), W));
    const int y0 = std::max(0, to_index(std::floor(std::min({ty[0], ty[1], ty[2]})), H)),
              y1 = std::min(H - 1, to_index(std::ceil(std::max({ty[0], ty[1], ty[2]})), H));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double l0 = ((tx[1] - px) * (ty[2] - py) - (tx[2] - px) * (ty[1] - py)) / area;
        const double l1 = ((tx[2] - px) * (ty[0] - py) - (tx[0] - px) * (ty[2] - py)) / area;
        const double l2 = 1.0 - l0 - l1;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
        const std::size_t texel = static_cast<std::size_t>(y) * W + x;
        if (state[texel] == 2) continue;
        state[texel] = std::max<uint8_t>(state[texel], 1);
        const Vec3 P = p[0] * l0 + p[1] * l1 + p[2] * l2;
        const Vec3 N = normalized(n[0] * l0 + n[1] * l1 + n[2] * l2);
        Vec3 T = tan[0] * l0 + tan[1] * l1 + tan[2] * l2;
        T = normalized(T - N * dot(N, T));  // Gram-Schmidt against the interpolated normal
        const Vec3 B = cross(N, T) * (l0 * sign[0] + l1 * sign[1] + l2 * sign[2] < 0 ? -1.0 : 1.0);
        double s, t;
        Vec3 n_world;
        double rti_n[3], rgb[3];
        if (!projection) {
          s = (l0 * u[0] + l1 * u[1] + l2 * u[2]) * rti.width;
          t = (l0 * v[0] + l1 * v[1] + l2 * v[2]) * rti.height;
          sample3(normals, rti.width, rti.height, s, t, rti_n);
          // image frame = tangent frame
          const Vec3 nt = normalized({rti_n[0], rti_n[1], rti_n[2]});
          n_world = T * nt.x + B * nt.y + N * nt.z;
        } else {
          double z;
          if (!cam.project(P, s, t, z) || s < 0 || t < 0 || s > rti.width || t > rti.height) continue;
          const Vec3 to_camera = cam.orthographic ? cam.forward * -1.0 : cam.position - P;
          if (dot(N, to_camera) <= 0) continue;  // faces away from the RTI camera
          const int ix = std::min(rti.width - 1, int(s)), iy = std::min(rti.height - 1, int(t));
          const float nearest = cam.depth[static_cast<std::size_t>(iy) * rti.width + ix];
          if (z > nearest + 1e-3 * std::max(1.0, std::fabs(double(nearest)))) continue;  // hidden
          sample3(normals, rti.width, rti.height, s, t, rti_n);
          n_world = normalized(cam.axis[0] * rti_n[0] + cam.axis[1] * rti_n[1] + cam.axis[2] * rti_n[2]);
        }
        sample3(albedo, rti.width, rti.height, s, t, rgb);
        if (maps.rgba) sample_coefficients(rti, normals, s, t, maps, texel);
        const Vec3 ts = normalized({dot(n_world, T), dot(n_world, B), dot(n_world, N)});
        float* dn = out.normal_rgba.data() + texel * 4;
        dn[0] = float(0.5 * ts.x + 0.5);
        dn[1] = float(0.5 * ts.y + 0.5);
        dn[2] = float(0.5 * ts.z + 0.5);
        float* da = out.albedo_rgba.data() + texel * 4;
        for (int c = 0; c < 3; ++c) da[c] = float(std::min(1.0, std::max(0.0, rgb[c])));
        da[3] = 1.0f;
        state[texel] = 2;
      }
  }
  for (uint8_t s : state) {
    out.texels_in_uv += s > 0;
    out.texels_covered += s == 2;
  }
  // grow the baked texels a little past the islands' borders (seams under filtering)
  for (int pass = 0; pass < options.dilate; ++pass) {
    std::vector<uint8_t> next = state;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t texel = static_cast<std::size_t>(y) * W + x;
        if (state[texel] == 2) continue;
        double sum_n[3] = {0, 0, 0}, sum_a[3] = {0, 0, 0}, sum_k[max_rti_planes * 3] = {};
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
            const std::size_t nb = static_cast<std::size_t>(yy) * W + xx;
            if (state[nb] != 2) continue;
            for (int c = 0; c < 3; ++c) sum_n[c] += out.normal_rgba[nb * 4 + c], sum_a[c] += out.albedo_rgba[nb * 4 + c];
            for (int k = 0; k < maps.floats; ++k) sum_k[k] += maps.at(nb, k);
            ++count;
          }
        if (count == 0) continue;
        for (int k = 0; k < maps.floats; ++k) maps.at(texel, k) = float(sum_k[k] / count);
        for (int c = 0; c < 3; ++c) {
          out.normal_rgba[texel * 4 + c] = float(sum_n[c] / count);
          out.albedo_rgba[texel * 4 + c] = float(sum_a[c] / count);
        }
        out.albedo_rgba[texel * 4 + 3] = 1.0f;
        next[texel] = 3;  // grown: counts as baked for the next pass
      }
    for (uint8_t& s : next)
      if (s == 3) s = 2;
    state.swap(next);
  }
  Progress::step(progress, 1.0);
  return {};
}

}  // namespace strata
