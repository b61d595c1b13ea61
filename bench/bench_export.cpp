// Print export benchmark: the paper's three-plates artifact at 744,480 triangles (3 layers),
// 2 windows, a 4096 x 4096 base-colour texture per layer. Measures the whole export (clip +
// texture rewrite + STL, PNG, OBJ+MTL, 3MF, report.json) and its stages, and as the baseline
// what any exporter pays anyway: writing the unclipped meshes as STL and their textures as PNG.
//
//   build-bench/bench_export [--benchmark_repetitions=3]
//
// Results go to BENCHMARKS.md ("Print export").
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "strata/clip.hpp"
#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "strata/sample.hpp"
#include "strata/texture_rewrite.hpp"

namespace {

struct Layer {
  std::vector<float> positions;
  std::vector<int32_t> tris;
  std::vector<float> uvs;  // per corner, 3 per triangle
};

struct Scene {
  std::vector<Layer> layers;
  std::vector<float> texture;  // 4096^2 sRGB float RGBA, shared by the three layers
  int size = 4096;
  std::vector<float> windows;  // 2 x 16
  std::string dir;

  Scene() {
    for (int i = 0; i < 3; ++i) {
      strata::PolyMesh poly;
      if (!strata::sample_plate_layer(i, 2, poly).ok()) std::abort();
      Layer l;
      l.positions = poly.positions;
      std::size_t loop = 0;
      for (int32_t n : poly.face_sizes) {
        for (int k = 1; k + 1 < n; ++k) {
          const std::size_t c[3] = {loop, loop + std::size_t(k), loop + std::size_t(k) + 1};
          for (std::size_t corner : c) {
            l.tris.push_back(poly.loop_vertices[corner]);
            l.uvs.push_back(poly.loop_uvs[corner * 2]);
            l.uvs.push_back(poly.loop_uvs[corner * 2 + 1]);
          }
        }
        loop += std::size_t(n);
      }
      layers.push_back(std::move(l));
    }
    if (!strata::sample_vessel_texture(strata::SampleTexture::base_color, size, size, texture).ok()) std::abort();
    // two rotated, non-uniformly scaled windows through the top of the plates
    auto box = [](float cx, float cy, float cz, float hx, float hy, float hz, float angle) {
      const float c = std::cos(angle), s = std::sin(angle);
      return std::vector<float>{c * hx, -s * hy, 0, cx, s * hx, c * hy, 0, cy, 0, 0, hz, cz, 0, 0, 0, 1};
    };
    windows = box(0.08f, 0.03f, 0.04f, 0.06f, 0.05f, 0.03f, 0.35f);
    const auto second = box(-0.12f, -0.05f, 0.03f, 0.05f, 0.04f, 0.04f, -0.5f);
    windows.insert(windows.end(), second.begin(), second.end());
    char pattern[] = "/tmp/strata-bench-export-XXXXXX";
    dir = ::mkdtemp(pattern);
  }

  std::size_t triangles() const {
    std::size_t n = 0;
    for (const auto& l : layers) n += l.tris.size() / 3;
    return n;
  }

  std::vector<strata::PrintLayerInput> inputs() const {
    std::vector<strata::PrintLayerInput> in;
    const char* names[3] = {"Plate Cladding", "Plate Coating", "Plate Core"};
    for (int i = 0; i < 3; ++i) {
      strata::PrintLayerInput l;
      l.name = names[i];
      l.mesh.positions = layers[std::size_t(i)].positions.data();
      l.mesh.vertex_count = layers[std::size_t(i)].positions.size() / 3;
      l.mesh.tri_vertices = layers[std::size_t(i)].tris.data();
      l.mesh.triangle_count = layers[std::size_t(i)].tris.size() / 3;
      l.mesh.loop_uvs = layers[std::size_t(i)].uvs.data();
      l.mesh.loop_count = layers[std::size_t(i)].tris.size();
      l.base_color.rgba = texture.data();
      l.base_color.width = l.base_color.height = size;
      in.push_back(l);
    }
    return in;
  }
};

Scene& scene() {
  static Scene s;
  return s;
}

std::map<std::string, double> best_seconds;
std::vector<std::pair<std::string, double>> last_timings;  // stages of the last whole export
std::vector<std::pair<std::string, double>> file_sizes;    // bytes of each file of the whole export

// user + system CPU seconds of the whole process (all threads): what the work costs, whatever
// else the machine is running
double cpu_seconds() {
  struct rusage u {};
  ::getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
std::map<std::string, double> best_cpu;

void record(const std::string& name, double seconds) {
  auto it = best_seconds.find(name);
  if (it == best_seconds.end() || seconds < it->second) best_seconds[name] = seconds;
}

// every iteration of an export with `o` (and `window_count` of the scene's windows): best wall
// and CPU seconds under `name`; false when the export failed
bool time_exports(benchmark::State& state, const strata::PrintExportOptions& o, std::size_t window_count,
                  const std::string& name, strata::PrintReport& report) {
  Scene& s = scene();
  const auto inputs = s.inputs();
  const std::vector<std::string> names = {"A", "B"};
  for (auto _ : state) {
    const double cpu0 = cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    const strata::Status st = strata::export_print(inputs, window_count ? s.windows.data() : nullptr, window_count,
                                                   window_count ? names : std::vector<std::string>{}, o, report);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!st.ok()) {
      state.SkipWithError(st.message().c_str());
      return false;
    }
    state.SetIterationTime(dt);
    record(name, dt);
    const double cpu = cpu_seconds() - cpu0;
    auto it = best_cpu.find(name);
    if (it == best_cpu.end() || cpu < it->second) best_cpu[name] = cpu;
  }
  return true;
}

void BM_WholeExport(benchmark::State& state) {
  Scene& s = scene();
  strata::PrintExportOptions o;
  o.directory = s.dir + "/whole";
  o.inset = 0.004;
  strata::PrintReport report;
  if (!time_exports(state, o, 2, "whole export", report)) return;
  std::size_t out = 0, texels = 0;
  bool closed = true;
  for (const auto& l : report.layers) {
    out += l.triangles_out;
    texels += l.texture.texels_rewritten;
    closed &= l.after.watertight();
  }
  state.counters["triangles_in"] = double(s.triangles());
  state.counters["triangles_out"] = double(out);
  state.counters["texels_rewritten"] = double(texels);
  state.counters["watertight"] = closed ? 1 : 0;
  last_timings = report.timings;
  for (const std::string& f : report.files) {
    struct stat st {};
    if (::stat((o.directory + "/" + f).c_str(), &st) == 0) file_sizes.emplace_back(f, double(st.st_size));
  }
}

// the same export without the 3MF (what the 3MF adds)
void BM_WholeExportWithout3MF(benchmark::State& state) {
  strata::PrintExportOptions o;
  o.directory = scene().dir + "/no3mf";
  o.inset = 0.004;
  o.write_3mf = false;
  strata::PrintReport report;
  time_exports(state, o, 2, "whole export without 3MF (STL, PNG, OBJ+MTL, report)", report);
}

void BM_ClipThreeLayers(benchmark::State& state) {
  Scene& s = scene();
  const auto inputs = s.inputs();
  std::vector<strata::ClipWindow> windows;
  strata::make_windows(s.windows.data(), 2, {}, windows);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 3; ++i) {
      std::vector<strata::ClipWindow> w;
      for (const auto& win : windows) {
        strata::ClipWindow shrunk;
        if (strata::inset_window(win, i, 0.004, shrunk)) w.push_back(shrunk);
      }
      strata::ClippedMesh out;
      strata::ClipStats stats;
      strata::clip_mesh(inputs[std::size_t(i)].mesh, w, out, stats);
      benchmark::DoNotOptimize(out.tri_vertices.data());
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    record("clip, 3 layers, one thread", dt);
  }
}

void BM_TextureRewriteThreeLayers(benchmark::State& state) {
  Scene& s = scene();
  const auto inputs = s.inputs();
  std::vector<strata::ClipWindow> windows;
  strata::make_windows(s.windows.data(), 2, {}, windows);
  std::vector<strata::ClippedMesh> clipped(3);
  for (int i = 0; i < 3; ++i) {
    strata::ClipStats stats;
    strata::clip_mesh(inputs[std::size_t(i)].mesh, windows, clipped[std::size_t(i)], stats);
  }
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 3; ++i) {
      strata::ImageRGBA8 img;
      strata::convert_to_rgba8(inputs[0].base_color, strata::SourceEncoding::srgb, true, img);
      std::vector<float> uvs;
      strata::TextureRewriteStats stats;
      const auto& c = clipped[std::size_t(i)];
      strata::rewrite_texture(img, c.corner_uvs.data(), c.tri_windows.data(), c.triangle_count(), uvs, stats);
      benchmark::DoNotOptimize(img.pixels.data());
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    record("texture convert + rewrite, 3 layers, one thread", dt);
  }
}

// the baseline: what writing the unclipped artifact costs (STL per layer + PNG per layer), on
// the same threads as the export
void BM_BaselineWriteUnclippedStlAndPng(benchmark::State& state) {
  strata::PrintExportOptions o;
  o.directory = scene().dir + "/baseline";
  o.write_obj = o.write_3mf = false;
  strata::PrintReport report;
  // no window: no clip, no rewrite; the writers and the edge checks still run
  time_exports(state, o, 0, "baseline: unclipped STL + PNG", report);
}

// the 3MF's own cost: an export writing the PNGs and the 3MF, against one writing the PNGs only
void BM_PngAnd3MF(benchmark::State& state) {
  strata::PrintExportOptions o;
  o.directory = scene().dir + "/png3mf";
  o.inset = 0.004;
  o.write_stl = o.write_obj = false;
  o.write_png = state.range(0) == 0;
  o.write_3mf = state.range(0) == 1;
  strata::PrintReport report;
  time_exports(state, o, 2, o.write_3mf ? "export: PNG + 3MF" : "export: PNG only", report);
}

BENCHMARK(BM_PngAnd3MF)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);
BENCHMARK(BM_WholeExport)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);
BENCHMARK(BM_WholeExportWithout3MF)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);
BENCHMARK(BM_ClipThreeLayers)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);
BENCHMARK(BM_TextureRewriteThreeLayers)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);
BENCHMARK(BM_BaselineWriteUnclippedStlAndPng)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::printf("three plates: %zu triangles, 3 layers, 2 windows, %d x %d textures\n", scene().triangles(),
              scene().size, scene().size);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nbest of 3 (seconds):\n");
  for (const auto& [name, seconds] : best_seconds) std::printf("  %-48s %.3f\n", name.c_str(), seconds);
  std::printf("\nCPU seconds (user + system, all threads; best of 3; wall time on 2 idle cores >= CPU / 2):\n");
  for (const auto& [name, seconds] : best_cpu) std::printf("  %-48s %.3f\n", name.c_str(), seconds);
  std::printf("\nstages of the last whole export (wall seconds of each task; tasks overlap on the threads):\n");
  for (const auto& [name, seconds] : last_timings) std::printf("  %-48s %.3f\n", name.c_str(), seconds);
  if (best_seconds.count("whole export") && best_seconds.count("baseline: unclipped STL + PNG"))
    std::printf("  whole export / baseline: %.2fx (target: whole export <= 1.5 s)\n",
                best_seconds["whole export"] / best_seconds["baseline: unclipped STL + PNG"]);
  std::printf("\nfiles of the whole export (MB):\n");
  for (const auto& [name, bytes] : file_sizes) std::printf("  %-48s %.1f\n", name.c_str(), bytes / 1e6);
  std::system(("rm -rf '" + scene().dir + "'").c_str());
  return 0;
}
