// The multi-layer renderer's entry point: checks every input before any work, prepares the
// scene (matrices, camera, weights, materials), then runs three parallel phases on
// the core's workers (strata/workers.hpp): vertex transform, binning beside the sRGB textures' decode, and the tiles of the
// chosen path.
// Each phase writes disjoint results, so the image does not depend on the thread count.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <limits>
#include <utility>

#include "render_internal.hpp"
#include "rti_shade.hpp"
#include "strata/image_io.hpp"
#include "strata/workers.hpp"

namespace strata {
namespace {

using namespace render_internal;

bool all_finite(const float* values, std::size_t count) {
  if (!values) return true;
  // without an early exit per value, so the loop vectorises (meshes have millions of values);
  // NaN fails the comparison as infinity does
  constexpr std::size_t run = 4096;
  for (std::size_t first = 0; first < count; first += run) {
    int32_t non_finite = 0;
    const std::size_t end = std::min(count, first + run);
    for (std::size_t i = first; i < end; ++i) non_finite += !(std::fabs(values[i]) <= std::numeric_limits<float>::max());
    if (non_finite) return false;
  }
  return true;
}

std::size_t first_non_finite(const float* values, std::size_t count) {
  if (all_finite(values, count)) return count;  // the common case, vectorised
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(values[i])) return i;
  return count;
}

Status check_map(const ImageView& image, const std::string& what) {
  if (!image.rgba && !image.bytes) return {};
  return check_image_size(image.width, image.height, what);
}

Status check_material(const MaterialView& m, const std::string& what) {
  STRATA_TRY(check_map(m.base_color, what + " base_color"));
  STRATA_TRY(check_map(m.normal, what + " normal"));
  STRATA_TRY(check_map(m.roughness, what + " roughness"));
  STRATA_TRY(check_map(m.metallic, what + " metallic"));
  STRATA_TRY(check_map(m.occlusion, what + " occlusion"));
  const float factors[] = {m.base_color_factor[0], m.base_color_factor[1], m.base_color_factor[2],
                           m.base_color_factor[3], m.normal_strength,      m.roughness_factor,
                           m.metallic_factor};
  if (!all_finite(factors, sizeof factors / sizeof factors[0]))
    return Status::invalid(what + ": a factor (base_color_factor, normal_strength, roughness_factor or "
                                  "metallic_factor) is not a finite number");
  const int channels[] = {m.roughness_channel, m.metallic_channel, m.occlusion_channel};
  for (int c : channels)
    if (c < 0 || c > 3) return Status::invalid(what + ": a map channel must be 0 (R) to 3 (A), got " + std::to_string(c));
  return {};
}

Status check_layer(const LayerView& layer, std::size_t index) {
  std::string what = "layers[" + std::to_string(index) + "]";
  if (!layer.name.empty()) what += " ('" + layer.name + "')";
  const MeshView& mesh = layer.mesh;
  STRATA_TRY(mesh.validate(what));
  if (mesh.triangle_count >= max_layer_triangles)
    return Status::invalid(what + ": " + std::to_string(mesh.triangle_count) + " triangles, more than one layer may have");
  const std::size_t bad = first_non_finite(mesh.positions, mesh.vertex_count * 3);
  if (mesh.positions && bad < mesh.vertex_count * 3)
    return Status::invalid(what + ": vertex " + std::to_string(bad / 3) +
                           " has a non-finite coordinate (NaN or infinity); fix the mesh before rendering");
  if (!all_finite(mesh.loop_uvs, mesh.loop_count * 2)) return Status::invalid(what + ": a UV coordinate is not finite");
  if (!all_finite(mesh.loop_normals, mesh.loop_count * 3)) return Status::invalid(what + ": a normal is not finite");
  if (!all_finite(mesh.loop_tangents, mesh.loop_count * 4)) return Status::invalid(what + ": a tangent is not finite");
  for (std::size_t m = 0; m < layer.materials.size(); ++m)
    STRATA_TRY(check_material(layer.materials[m], what + " materials[" + std::to_string(m) + "]"));
  if (layer.has_tint && (!all_finite(layer.tint, 3) || !std::isfinite(layer.tint_strength)))
    return Status::invalid(what + ": tint and tint_strength must be finite numbers");
  STRATA_TRY(check_rti_view(layer.rti, what));
  return {};
}

Status check_settings(const RenderSettings& s, std::size_t layer_count) {
  STRATA_TRY(check_image_size(s.width, s.height, "render size"));
  if (!all_finite(s.view, 16)) return Status::invalid("view_matrix has a non-finite value");
  if (!all_finite(s.projection, 16)) return Status::invalid("projection_matrix has a non-finite value");
  if (!(s.v_alpha >= 0.0f && s.v_alpha <= 1.0f))
    return Status::invalid("v_alpha must be between 0 and 1, got " + std::to_string(s.v_alpha));
  if (layer_count > max_render_layers)
    return Status::invalid("layers: " + std::to_string(layer_count) + " layers, at most " +
                           std::to_string(max_render_layers) + " can be rendered together");
  if (s.threads < 0) return Status::invalid("threads must be >= 0");
  if (!(s.blend_opacity <= 1.0f)) return Status::invalid("blend_opacity must be at most 1");
  if (s.has_section) {
    if (!all_finite(s.section, 4)) return Status::invalid("section: the plane has a non-finite value");
    if (s.section[0] == 0.0f && s.section[1] == 0.0f && s.section[2] == 0.0f)
      return Status::invalid("section: the plane's normal (a, b, c) is zero");
  }
  const std::size_t pixels = std::size_t(s.width) * std::size_t(s.height);
  if (s.diagnostics && pixels * std::max<std::size_t>(layer_count, 1) > (std::size_t(1) << 30))
    return Status::memory("diagnostics: per-layer depth maps of " + std::to_string(layer_count) + " layers at " +
                          std::to_string(s.width) + " x " + std::to_string(s.height) +
                          " would need more than 4 GiB; render smaller or without diagnostics");
  return {};
}

void multiply(const float* a, const float* b, float* out) {  // row-major 4x4: out = a * b
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      double v = 0;
      for (int i = 0; i < 4; ++i) v += double(a[r * 4 + i]) * b[i * 4 + c];
      out[r * 4 + c] = float(v);
    }
}

// inverse of a row-major 4x4 (Gauss-Jordan, partial pivoting); false when singular
bool invert(const float* m, double* inv) {
  double a[4][8];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 8; ++c) a[r][c] = c < 4 ? m[r * 4 + c] : (c - 4 == r ? 1.0 : 0.0);
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[pivot][c])) pivot = r;
    if (std::fabs(a[pivot][c]) < 1e-300) return false;
    for (int i = 0; i < 8; ++i) std::swap(a[c][i], a[pivot][i]);
    const double d = a[c][c];
    for (int i = 0; i < 8; ++i) a[c][i] /= d;
    for (int r = 0; r < 4; ++r)
      if (r != c) {
        const double f = a[r][c];
        for (int i = 0; i < 8; ++i) a[r][i] -= f * a[c][i];
      }
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) inv[r * 4 + c] = a[r][c + 4];
  return true;
}

// the render itself, into `out`, whose pixel buffer has the caller's previous size (or none)
Status render_into(const std::vector<LayerView>& layers, const RenderSettings& settings, RenderResult& out,
                   Progress* progress) {
  STRATA_TRY(check_settings(settings, layers.size()));
  const int threads = worker_threads(settings.threads);
  // every value of every mesh is read: layers in parallel (the first failing layer's message wins)
  STRATA_TRY(parallel_for("checking the layers", layers.size(), threads,
                          [&](std::size_t i, int) { return check_layer(layers[i], i); }));
  if (Progress::cancelled(progress)) return Status::cancelled();

  Scene scene;
  scene.settings = &settings;
  scene.width = settings.width;
  scene.height = settings.height;
  scene.tiles_x = (settings.width + tile_size - 1) / tile_size;
  scene.tiles_y = (settings.height + tile_size - 1) / tile_size;
  multiply(settings.projection, settings.view, scene.clip_from_world);
  scene.perspective = std::fabs(settings.projection[14]) > 1e-12f;
  double inv_view[16];
  if (!invert(settings.view, inv_view)) return Status::invalid("view_matrix is singular (not invertible)");
  scene.camera_position = {float(inv_view[3]), float(inv_view[7]), float(inv_view[11])};
  scene.camera_back = shading::normalize({float(inv_view[2]), float(inv_view[6]), float(inv_view[10])});

  if (settings.has_section) {
    const float* q = settings.section;
    const double length = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2]);
    scene.section = true;
    for (int i = 0; i < 4; ++i) scene.section_plane[i] = q[i] / length;
    float clip_from_world[16];
    std::copy(scene.clip_from_world, scene.clip_from_world + 16, clip_from_world);
    if (!invert(clip_from_world, scene.world_from_clip))
      return Status::invalid("section: projection_matrix * view_matrix is singular, so the view rays that meet the plane are unknown");
    // a cap is lit with its layer's tint, or (no tint given) its first material's base colour
    scene.cap_tint.resize(layers.size());
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const LayerView& l = layers[i];
      const float* c = l.has_tint ? l.tint : l.materials.empty() ? nullptr : l.materials[0].base_color_factor;
      scene.cap_tint[i] = c ? shading::Vec3{c[0], c[1], c[2]} : shading::Vec3{0.8f, 0.8f, 0.8f};
    }
  }

  std::size_t highlighted = 0;
  for (const LayerView& l : layers) highlighted += l.highlight ? 1 : 0;
  scene.layers.resize(layers.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    PreparedLayer& p = scene.layers[i];
    p.view = &layers[i];
    p.highlight = layers[i].highlight;
    p.weight = layer_weight(p.highlight, highlighted, layers.size(), settings.v_alpha);
  }

  const std::size_t pixels = std::size_t(settings.width) * settings.height;
  out.width = settings.width;
  out.height = settings.height;
  out.rgba.resize(pixels * 4);  // not cleared: the tiles write every pixel
  if (settings.diagnostics) {
    out.fragment_count.assign(pixels, 0);
    out.front_layer.assign(pixels, -1);
    out.layer_depth.assign(pixels * layers.size(), 1.0f);
  }

  // the materials, pointing at the linear copies of their sRGB images (decoded in phase 1)
  scene.decoded = srgb_images(layers);
  for (DecodedImage& d : scene.decoded) d.linear.reset(d.texel_count() * 4);
  make_byte_tables(scene.byte_tables);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    PreparedLayer& p = scene.layers[i];
    const std::vector<MaterialView>& views = layers[i].materials;
    p.materials.resize(std::max<std::size_t>(views.size(), 1));
    for (std::size_t m = 0; m < views.size(); ++m) prepare_material(views[m], scene.decoded, scene.byte_tables, p.materials[m]);
  }

  // phase 0: the vertices' clip and window positions, in runs over all layers so both threads
  // get work
  constexpr std::size_t vertex_run = 65536;
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // (layer, first vertex)
  scene.projected.resize(layers.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const std::size_t n = layers[i].mesh.vertex_count;
    scene.projected[i].clip.reset(n * 4);
    scene.projected[i].outcode.reset(n);
    scene.projected[i].window.reset(n);
    for (std::size_t first = 0; first < n; first += vertex_run) runs.emplace_back(i, first);
  }
  STRATA_TRY(parallel_for(
      "projecting the vertices", runs.size(), threads,
      [&](std::size_t r, int) -> Status {
        const auto [layer, first] = runs[r];
        transform_vertices(scene, layer, first, std::min(vertex_run, layers[layer].mesh.vertex_count - first),
                           scene.projected[layer]);
        return {};
      },
      progress, 0.0, 0.05));

  // phase 1: clipping and binning in chunks of source triangles (submission order), and beside
  // them the sRGB images' decode in runs of texels (independent work in one phase: neither
  // waits for the other, and one large image keeps both threads busy)
  constexpr std::size_t chunk_triangles = 4096;  // a chunk's work stays in the cache for binning
  static_assert((chunk_triangles << item_triangle_shift) <= (std::size_t(1) << 32) &&
                    chunk_triangles * 8 < (std::size_t(1) << item_triangle_shift),
                "a chunk's items hold its triangle and piece numbers");
  const std::size_t triangles = total_triangles(scene);
  scene.chunks.resize((triangles + chunk_triangles - 1) / chunk_triangles);
  for (std::size_t l = 0, end = 0; l < layers.size(); ++l) scene.layer_end.push_back(end += layers[l].mesh.triangle_count);
  constexpr std::size_t texel_run = 1 << 18;
  std::vector<std::pair<std::size_t, std::size_t>> texel_runs;  // (image, first texel)
  for (std::size_t i = 0; i < scene.decoded.size(); ++i)
    for (std::size_t first = 0; first < scene.decoded[i].texel_count(); first += texel_run) texel_runs.emplace_back(i, first);
  STRATA_TRY(parallel_for(
      "binning the triangles", texel_runs.size() + scene.chunks.size(), threads,
      [&](std::size_t item, int) -> Status {
        if (item < texel_runs.size()) {  // the decode first: its runs are the longest
          const auto [image, first] = texel_runs[item];
          DecodedImage& d = scene.decoded[image];
          decode_texels(d, first, std::min(texel_run, d.texel_count() - first));
          return {};
        }
        const std::size_t c = item - texel_runs.size();
        build_chunk(scene, c * chunk_triangles, std::min(chunk_triangles, triangles - c * chunk_triangles),
                    scene.chunks[c]);
        return {};
      },
      progress, 0.05, 0.25));

  // phase 2: tiles
  const int tiles = scene.tiles_x * scene.tiles_y;
  std::vector<TileScratch> scratch(static_cast<std::size_t>(threads));
  MemoryBudget fragment_budget;
  scene.fragment_budget = &fragment_budget;
  STRATA_TRY(parallel_for(
      "rendering the tiles", std::size_t(tiles), threads,
      [&](std::size_t t, int worker) {
        TileScratch& s = scratch[std::size_t(worker)];
        if (settings.mode == ViewMode::alpha_blend) return alpha_blend_tile(scene, int(t), s, out);
        if (settings.path == RenderPath::abuffer) return abuffer_tile(scene, int(t), s, out);
        return layer_pass_tile(scene, int(t), s, out);
      },
      progress, 0.25, 1.0));
  if (settings.diagnostics)
    for (uint32_t c : out.fragment_count) out.fragments += c;
  return {};
}

}  // namespace

Status render(const std::vector<LayerView>& layers, const RenderSettings& settings, RenderResult& out,
              Progress* progress) {
  // a caller that renders again into the same result (a viewport, an animation, the benchmark)
  // keeps its pixel buffer, so a repeated render at one size touches no fresh memory for it
  std::vector<float> rgba = std::move(out.rgba);
  out = RenderResult{};
  out.rgba = std::move(rgba);
  const Status status = guarded("rendering the layer view", [&] { return render_into(layers, settings, out, progress); });
  if (!status.ok()) out = RenderResult{};  // nothing partial
  return status;
}

Status write_render_image(const std::string& path, const float* rgba, int width, int height) {
  STRATA_TRY(check_image_size(width, height, "image"));
  std::string ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.') + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == "png") return write_image_float(path, rgba, width, height, "png");
  if (ext == "exr") {
    // EXR holds linear light: decode the sRGB colour, keep alpha
    std::vector<float> linear(std::size_t(width) * height * 4);
    for (std::size_t i = 0; i < linear.size(); ++i)
      linear[i] = (i % 4 == 3) ? rgba[i] : shading::srgb_to_linear(rgba[i]);
    return write_image_float(path, linear.data(), width, height, "exr");
  }
  return Status::invalid("filepath '" + path + "' must end in .png or .exr");
}

}  // namespace strata
