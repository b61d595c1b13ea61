// Benchmark of the RTI path on synthetic 2048 x 2048 RTIs (4.2 M pixels): reading a PTM LRGB, an
// HSH (3rd order) .rti and a relight folder (JPEG planes), relighting for one light, normals +
// albedo (closed form for PTM, hemisphere search for HSH), and baking both maps into a 2048^2 UV
// layout. Baseline, measured in the same run: one pass summing every coefficient (what any use
// of the RTI must at least read). Median milliseconds; a Markdown table as in BENCHMARKS.md. The
// normals are also given as CPU time of all threads together (std::clock), which a machine
// shared with other work inflates less than wall time.
//
//   bench_rti [--quick]      --quick: 512 x 512, one repetition
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "strata/rti.hpp"

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double median_ms(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void check(const strata::Status& s) {
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    std::exit(1);
  }
}

// a bumpy surface: per pixel a PTM that peaks at its normal, or HSH coefficients of a lobe
strata::Rti synthetic(int n, strata::RtiBasis basis) {
  strata::Rti rti;
  rti.width = rti.height = n;
  rti.basis = basis;
  rti.color = basis == strata::RtiBasis::ptm ? strata::RtiColor::lrgb : strata::RtiColor::rgb;
  rti.terms = basis == strata::RtiBasis::ptm ? 6 : 9;
  rti.coefficients.resize(rti.pixel_count() * rti.stride());
  if (rti.color == strata::RtiColor::lrgb) rti.rgb.assign(rti.pixel_count() * 3, 0.6f);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const std::size_t i = std::size_t(y) * n + x;
      const float nu = 0.3f * std::sin(x * 0.05f), nv = 0.3f * std::cos(y * 0.04f);
      float* a = rti.coefficients.data() + i * rti.stride();
      if (basis == strata::RtiBasis::ptm) {
        const float v[6] = {-0.5f, -0.5f, 0.0f, nu, nv, 1.0f - 0.5f * (nu * nu + nv * nv)};
        std::memcpy(a, v, sizeof v);
      } else {
        for (int c = 0; c < 3; ++c) {
          const float v[9] = {1.0f, nu, 0.4f, nv, 0.0f, 0.05f, -0.1f, 0.05f, 0.0f};
          std::memcpy(a + c * 9, v, sizeof v);
        }
      }
    }
  return rti;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 512 : 2048, reps = quick ? 1 : 3;
  const auto dir = std::filesystem::temp_directory_path() / "strata_bench_rti";
  std::filesystem::create_directories(dir);
  // a quad covering UV 0..1
  const float positions[] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const int32_t tris[] = {0, 1, 2, 0, 2, 3};
  const float uvs[] = {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1};
  strata::MeshView quad;
  quad.positions = positions;
  quad.vertex_count = 4;
  quad.tri_vertices = tris;
  quad.triangle_count = 2;
  quad.loop_uvs = uvs;
  quad.loop_count = 6;

  std::printf("%d x %d pixels (%.1f M)\n\n", n, n, n * double(n) / 1e6);
  std::printf("| RTI | read (ms) | baseline pass (ms) | relight (ms) | vs pass | normals + albedo (ms) | CPU (ms) | "
              "bake %d^2 (ms) |\n", n);
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < 3; ++k) {
    const strata::RtiBasis basis = k == 1 ? strata::RtiBasis::hsh : strata::RtiBasis::ptm;
    const strata::Rti source = synthetic(n, basis);
    std::string path, name;
    if (k == 0) path = (dir / "b.ptm").string(), name = "PTM LRGB", check(strata::write_ptm(path, source));
    if (k == 1) path = (dir / "b.rti").string(), name = "HSH 3rd order", check(strata::write_hsh(path, source));
    if (k == 2) path = (dir / "relight").string(), name = "relight PTM LRGB (JPEG)", check(strata::write_relight(path, source));
    strata::Rti rti;
    const double read = median_ms(reps, [&] { check(strata::read_rti(path, rti)); });
    double sink = 0;
    const double pass = median_ms(reps, [&] {
      double sum = 0;
      for (float v : rti.coefficients) sum += v;
      sink += sum;
    });
    std::vector<float> rgba;
    strata::RelightParams params;
    params.light = {0.4f, 0.3f, 0.87f};
    const double relight = median_ms(reps, [&] { check(strata::rti_relight(rti, params, rgba)); });
    std::vector<float> normals, albedo;
    const std::clock_t cpu_start = std::clock();
    const double maps = median_ms(1, [&] { check(strata::rti_normals_albedo(rti, normals, albedo)); });
    const double maps_cpu = 1000.0 * double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    strata::RtiBakeOptions options;
    options.width = options.height = n;
    strata::RtiBakeResult baked;
    const double bake = median_ms(1, [&] { check(strata::rti_bake(rti, quad, options, baked)); });
    std::printf("| %s | %.0f | %.1f | %.0f | %.1fx | %.0f | %.0f | %.0f |\n", name.c_str(), read, pass, relight,
                relight / pass, maps, maps_cpu, bake);
    if (sink == 42.0) std::printf(" ");
  }
  return 0;
}
