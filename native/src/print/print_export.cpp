// The print export: clip + texture rewrite per layer, then every writer, all or nothing.
#include "strata/print_export.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mutex>
#include <new>

#include "print_files.hpp"
#include "strata/image_io.hpp"
#include "strata/output_files.hpp"
#include "strata/workers.hpp"

namespace strata {
namespace {

struct Task {
  std::string name;
  std::function<Status()> run;
  std::vector<std::size_t> after;  // tasks that must have finished before this one starts
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// runs tasks on up to `threads` threads, each as soon as the tasks it comes after have finished
// (the first such in list order: list a task after the ones it needs); the first failure wins
// and stops the others early. Each task's wall time is appended to `timings`.
Status run_tasks(const std::vector<Task>& tasks, int threads, Progress* progress,
                 std::vector<std::pair<std::string, double>>& timings) {
  if (tasks.empty()) return {};
  std::vector<double> seconds(tasks.size(), 0.0);
  enum State : char { waiting, running, done };
  std::vector<State> state(tasks.size(), waiting);
  std::mutex mutex;
  std::condition_variable changed;
  bool failed = false;
  Status first_error;
  auto worker = [&](int) {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      if (failed) return;
      std::size_t pick = tasks.size();
      bool left = false;
      for (std::size_t i = 0; i < tasks.size() && pick == tasks.size(); ++i) {
        if (state[i] != waiting) continue;
        left = true;
        if (std::all_of(tasks[i].after.begin(), tasks[i].after.end(), [&](std::size_t a) { return state[a] == done; }))
          pick = i;
      }
      if (!left) return;
      if (pick == tasks.size()) {  // everything left waits for a running task
        changed.wait_for(lock, std::chrono::milliseconds(20));
        continue;
      }
      state[pick] = running;
      lock.unlock();
      Status s;
      if (Progress::cancelled(progress)) {
        s = Status::cancelled();
      } else {
        const auto t0 = std::chrono::steady_clock::now();
        s = guarded("exporting the print", [&] { return tasks[pick].run(); });
        seconds[pick] = seconds_since(t0);
      }
      lock.lock();
      state[pick] = done;
      if (!s.ok() && !failed) {
        failed = true;
        first_error = s;
      }
      changed.notify_all();
    }
  };
  const int n = std::max(1, std::min<int>(threads, int(tasks.size())));
  run_workers(n, worker);
  for (std::size_t i = 0; i < tasks.size(); ++i) timings.emplace_back(tasks[i].name, seconds[i]);
  return first_error;
}

std::string file_token(const std::string& s) {
  std::string t;
  for (unsigned char c : s) t += (std::isalnum(c) || c == '-' || c == '_' || c == '.') ? char(c) : '_';
  while (!t.empty() && t.front() == '.') t.erase(0, 1);
  if (t.size() > 80) t.resize(80);
  return t.empty() ? "layer" : t;
}

struct LayerWork {
  ClippedMesh clipped;
  ClipStats clip_stats;
  ImageRGBA8 texture;
  std::vector<float> uvs;
  PrintMesh mesh;
};

Status check_layer_input(const PrintLayerInput& in, const std::string& what) {
  STRATA_TRY(in.mesh.validate(what));
  for (std::size_t i = 0; i < in.mesh.vertex_count * 3; ++i)
    if (!std::isfinite(in.mesh.positions[i]))
      return Status::invalid(what + ": vertex " + std::to_string(i / 3) +
                             " has a non-finite coordinate (NaN or Inf); fix the mesh before exporting");
  if (in.mesh.triangle_count == 0) return Status::invalid(what + " has no triangles");
  if (!in.base_color.empty() && !in.mesh.has_uvs())
    return Status::invalid(what + " has a base-colour image but no UV map; add a UV map (or remove the image) "
                                  "so the window can be made transparent in the texture");
  if (!in.base_color.empty())
    STRATA_TRY(check_image_size(in.base_color.width, in.base_color.height, what + " base-colour image"));
  return {};
}

// welds by the written (millimetre) position, keeps only used vertices and drops triangles that
// collapsed onto an edge in the weld
void build_print_mesh(const PrintLayerInput& in, const ClippedMesh& clipped, const std::vector<float>& uvs,
                      double scale, PrintMesh& out) {
  out = PrintMesh{};
  out.name = in.name;
  out.material_names = in.material_names;
  const std::size_t nv = clipped.vertex_count();
  std::vector<float> mm(nv * 3);
  for (std::size_t i = 0; i < nv * 3; ++i) mm[i] = float(double(clipped.positions[i]) * scale);
  const std::vector<uint32_t> weld = weld_vertices(mm.data(), nv, 1.0f);
  std::vector<int32_t> remap(nv, -1);
  out.tri_vertices.reserve(clipped.tri_vertices.size());
  out.corner_uvs.reserve(uvs.size());
  out.tri_materials.reserve(clipped.triangle_count());
  for (std::size_t t = 0; t < clipped.triangle_count(); ++t) {
    uint32_t v[3];
    for (int k = 0; k < 3; ++k) v[k] = weld[std::size_t(clipped.tri_vertices[t * 3 + k])];
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    for (int k = 0; k < 3; ++k) {
      int32_t& r = remap[v[k]];
      if (r < 0) {
        r = int32_t(out.positions_mm.size() / 3);
        out.positions_mm.insert(out.positions_mm.end(), &mm[std::size_t(v[k]) * 3], &mm[std::size_t(v[k]) * 3] + 3);
      }
      out.tri_vertices.push_back(r);
    }
    out.corner_uvs.insert(out.corner_uvs.end(), &uvs[t * 6], &uvs[t * 6] + 6);
    out.tri_materials.push_back(clipped.tri_materials[t]);
  }
}

Status prepare_layer(const PrintLayerInput& in, std::size_t index, const std::vector<ClipWindow>& windows,
                     const PrintExportOptions& options, LayerWork& work, LayerReport& report, Progress* progress) {
  const std::string what = "layer '" + in.name + "'";
  report = LayerReport{};
  report.name = in.name;
  STRATA_TRY(check_layer_input(in, what));
  report.triangles_in = in.mesh.triangle_count;
  report.before = check_edges(in.mesh.positions, in.mesh.vertex_count, in.mesh.tri_vertices, in.mesh.triangle_count);
  if (options.require_closed && !report.before.watertight())
    return Status::invalid(what + " is not closed: " + std::to_string(report.before.open_edges) + " open and " +
                           std::to_string(report.before.non_manifold_edges) +
                           " non-manifold edges. A printer needs closed, manifold layers; repair the mesh "
                           "(e.g. Mesh > Clean Up > Fill Holes, Merge by Distance) or allow open layers");
  if (!report.before.watertight())
    report.notes.push_back("the input is not closed (" + std::to_string(report.before.open_edges) + " open, " +
                           std::to_string(report.before.non_manifold_edges) + " non-manifold edges)");

  std::vector<ClipWindow> layer_windows;
  for (const ClipWindow& w : windows) {
    ClipWindow shrunk;
    if (inset_window(w, int(index), options.inset, shrunk)) layer_windows.push_back(shrunk);
    else report.skipped_windows.push_back(w.name);
  }
  for (const std::string& name : report.skipped_windows)
    report.notes.push_back("window '" + name + "' shrinks to nothing for this layer (inset " +
                           std::to_string(options.inset) + " x layer " + std::to_string(index) + "): skipped");
  // a zero-progress range still checks Esc: layers run in parallel, the caller moves the bar
  STRATA_TRY(clip_mesh(in.mesh, layer_windows, work.clipped, work.clip_stats, progress, 0.0, 0.0));
  report.triangles_out = work.clip_stats.triangles_out;
  report.inside_triangles = work.clip_stats.inside_triangles;
  report.split_triangles = work.clip_stats.split_triangles;
  if (Progress::cancelled(progress)) return Status::cancelled();

  const std::size_t nt = work.clipped.triangle_count();
  if (!in.base_color.empty()) {
    std::size_t translucent = 0;
    STRATA_TRY(convert_to_rgba8(in.base_color, in.encoding, !options.keep_source_alpha, work.texture, &translucent));
    if (translucent > 0 && !options.keep_source_alpha)
      report.notes.push_back(std::to_string(translucent) +
                             " texels of the source had alpha below 1; written opaque (only the window is clear)");
    if (in.source_bits > 8)
      report.notes.push_back("the base-colour source has " + std::to_string(in.source_bits) +
                             " bits per channel; written at 8 bits per channel (what colour printers read)");
    if (!in.source_description.empty())
      report.notes.push_back("base colour from " + in.source_description + ", written as an 8-bit RGBA PNG");
    STRATA_TRY(rewrite_texture(work.texture, work.clipped.corner_uvs.data(), work.clipped.tri_windows.data(), nt,
                               work.uvs, report.texture, progress));
    if (report.texture.tile_fallback) {
      report.notes.push_back(std::to_string(report.texture.conflict_texels) +
                             " texels are used both inside and outside the window (overlapping or mirrored "
                             "UVs): the window uses a transparent strip added to the texture instead");
      if (report.texture.uvs_outside_unit_square)
        report.notes.push_back("some UVs lie outside [0, 1] and repeat the texture; with the added strip they "
                               "no longer repeat exactly");
    }
  } else {
    std::vector<std::array<uint8_t, 4>> colours;
    for (const auto& c : in.material_colors) colours.push_back(linear_to_srgb8(c.data()));
    if (colours.empty()) colours.push_back(linear_to_srgb8(in.base_color_factor.data()));
    for (auto& c : colours) c[3] = 255;
    STRATA_TRY(generate_texture(colours, work.clipped.tri_materials.data(), work.clipped.tri_windows.data(), nt,
                                work.texture, work.uvs, report.texture));
    report.notes.push_back("no base-colour texture: a generated one carries the base colour and the window");
  }
  report.texture_width = work.texture.width;
  report.texture_height = work.texture.height;

  build_print_mesh(in, work.clipped, work.uvs, options.unit_scale_mm, work.mesh);
  report.after = check_edges(work.mesh.positions_mm.data(), work.mesh.vertex_count(), work.mesh.tri_vertices.data(),
                             work.mesh.triangle_count());
  if (report.before.watertight() && !report.after.watertight())
    report.notes.push_back("the exported layer is not closed although the input was: please report this");
  const std::size_t nv = work.mesh.vertex_count();
  if (nv > 0) {
    for (int a = 0; a < 3; ++a) report.bbox_min_mm[a] = report.bbox_max_mm[a] = work.mesh.positions_mm[a];
    for (std::size_t v = 0; v < nv; ++v)
      for (int a = 0; a < 3; ++a) {
        const double x = work.mesh.positions_mm[v * 3 + a];
        report.bbox_min_mm[a] = std::min(report.bbox_min_mm[a], x);
        report.bbox_max_mm[a] = std::max(report.bbox_max_mm[a], x);
      }
  }
  return {};
}

Status check_options(const PrintExportOptions& o, std::size_t layer_count) {
  if (o.directory.empty()) return Status::invalid("directory: no export folder given");
  if (!std::isfinite(o.unit_scale_mm) || o.unit_scale_mm <= 0.0)
    return Status::invalid("unit_scale_mm must be a positive number (millimetres per scene unit)");
  if (!std::isfinite(o.inset) || o.inset < 0.0) return Status::invalid("inset must be a number >= 0 (scene units)");
  if (o.png_compression < 0 || o.png_compression > 9) return Status::invalid("png_compression must be 0..9");
  if (!o.write_stl && !o.write_png && !o.write_obj && !o.write_3mf)
    return Status::invalid("formats: choose at least one of STL, PNG, OBJ, 3MF");
  if (layer_count == 0) return Status::invalid("layers: there is no layer to export");
  if (o.basename.empty() || file_token(o.basename) != o.basename)
    return Status::invalid("basename must be a plain file name (letters, digits, '-', '_', '.')");
  return {};
}

}  // namespace

Status export_print(const std::vector<PrintLayerInput>& layers, const float* window_matrices, std::size_t window_count,
                    const std::vector<std::string>& window_names, const PrintExportOptions& options,
                    PrintReport& report, Progress* progress) {
  const auto started = std::chrono::steady_clock::now();
  report = PrintReport{};
  report.directory = options.directory;
  report.inset = options.inset;
  report.unit_scale_mm = options.unit_scale_mm;
  STRATA_TRY(check_options(options, layers.size()));
  std::vector<ClipWindow> windows;
  STRATA_TRY(make_windows(window_matrices, window_count, window_names, windows));
  for (const ClipWindow& w : windows) report.windows.push_back(w.name);
  if (windows.empty()) report.notes.push_back("no window: the layers are exported without a transparent opening");
  const int threads = worker_threads(options.threads);

  // every file under a temporary name in the (checked) folder; nothing is renamed before the end
  OutputFiles outputs(options.directory);
  STRATA_TRY(outputs.prepare());
  const bool need_png = options.write_png || options.write_obj || options.write_3mf;
  if (!options.write_png && need_png)
    report.notes.push_back("PNG textures are written too: the OBJ/3MF refer to them");
  const bool keep_png = options.write_png || options.write_obj;

  std::vector<std::string> png_temp(layers.size()), png_names(layers.size()), stl_temp(layers.size()),
      stl_names(layers.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const std::string base = "layer" + std::to_string(i) + "_" + file_token(layers[i].name);
    if (need_png) {
      png_names[i] = base + ".png";
      png_temp[i] = outputs.add(png_names[i], keep_png);
      if (keep_png) report.files.push_back(png_names[i]);
    }
    if (options.write_stl) {
      stl_names[i] = base + ".stl";
      stl_temp[i] = outputs.add(stl_names[i], true);
      report.files.push_back(stl_names[i]);
    }
  }
  std::vector<LayerWork> work(layers.size());
  report.layers.resize(layers.size());
  std::vector<const PrintMesh*> meshes;
  for (const LayerWork& w : work) meshes.push_back(&w.mesh);
  std::string obj_temp, mtl_temp, threemf_temp;
  const std::string obj_name = options.basename + ".obj", mtl_name = options.basename + ".mtl",
                    threemf_name = options.basename + ".3mf";
  if (options.write_obj) {
    obj_temp = outputs.add(obj_name, true);
    mtl_temp = outputs.add(mtl_name, true);
    report.files.push_back(obj_name);
    report.files.push_back(mtl_name);
  }
  if (options.write_3mf) {
    threemf_temp = outputs.add(threemf_name, true);
    report.files.push_back(threemf_name);
  }
  const std::string report_temp = outputs.add("report.json", true);
  report.files.push_back("report.json");

  // one pool: each layer is clipped and rewritten, then its PNG and STL are written while the
  // other layers are still being clipped; the 3MF's model XML (itself on every thread) and the
  // OBJ need every layer, the 3MF package also every PNG
  std::vector<Task> tasks;
  std::atomic<std::size_t> finished{0};
  auto step = [&] {
    const double f = 0.98 * double(++finished) / double(std::max<std::size_t>(1, tasks.size()));
    return Progress::step(progress, f) ? Status{} : Status::cancelled();
  };
  std::vector<std::size_t> prepared, pngs;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    prepared.push_back(tasks.size());
    tasks.push_back({"clip + texture, layer " + std::to_string(i), [&, i] {
      const std::size_t depth = layers[i].layer_index >= 0 ? std::size_t(layers[i].layer_index) : i;
      STRATA_TRY(prepare_layer(layers[i], depth, windows, options, work[i], report.layers[i], progress));
      return step();
    }, {}});
  }
  for (std::size_t i = 0; i < layers.size(); ++i) {
    if (need_png) {
      pngs.push_back(tasks.size());
      tasks.push_back({"PNG, layer " + std::to_string(i), [&, i] {
        STRATA_TRY(write_png_rgba8(png_temp[i], work[i].texture, options.png_compression));
        return step();
      }, {prepared[i]}});
    }
    if (options.write_stl)
      tasks.push_back({"STL, layer " + std::to_string(i), [&, i] {
        STRATA_TRY(write_stl(stl_temp[i], work[i].mesh));
        return step();
      }, {prepared[i]}});
  }
  ThreeMFPackage threemf;
  if (options.write_3mf) {
    tasks.push_back({"3MF model", [&] {
      STRATA_TRY(threemf.build_model(threemf_temp, meshes, png_temp, png_names, threads));
      return step();
    }, prepared});
    std::vector<std::size_t> after = pngs;
    after.push_back(tasks.size() - 1);
    tasks.push_back({"3MF package", [&] {
      STRATA_TRY(threemf.write(threads));
      return step();
    }, after});
  }
  if (options.write_obj)
    tasks.push_back({"OBJ + MTL", [&] {
      STRATA_TRY(write_obj(obj_temp, mtl_temp, mtl_name, meshes, png_names));
      return step();
    }, prepared});
  STRATA_TRY(run_tasks(tasks, threads, progress, report.timings));
  for (std::size_t i = 0; i < layers.size(); ++i) {  // prepare_layer started each report afresh
    if (keep_png) report.layers[i].png_file = png_names[i];
    report.layers[i].stl_file = stl_names[i];
  }
  if (Progress::cancelled(progress)) return Status::cancelled();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const std::string json = report_json(report);
  STRATA_TRY(detail::write_whole_file(report_temp, json.data(), json.size()));
  if (Progress::cancelled(progress)) return Status::cancelled();
  STRATA_TRY(outputs.commit());
  Progress::step(progress, 1.0);
  return {};
}

}  // namespace strata
