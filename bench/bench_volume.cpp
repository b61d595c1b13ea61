// Benchmark of CT volume -> layer meshes (strata::volume_layers) on a synthetic 256^3 phantom with
// three nested materials (an ellipsoidal body, a coating-like shell inside it, a dense core with a
// small inclusion), thresholds 0.5 / 1.5 / 2.5 -> 3 layers.
//
// Baseline, measured in the same run: one pass over the volume that classifies every voxel
// against the three thresholds (what any isosurface method must at least read). Reported: median
// milliseconds of the extraction per layer, Taubin smoothing (5 iterations), CGAL decimation to a
// 100,000-triangle budget, and triangle counts, as a Markdown table (as in BENCHMARKS.md).
//
//   bench_volume [--quick]      --quick: 128^3, one repetition
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "strata/volume.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

strata::Volume phantom(int n) {
  strata::Volume v;
  v.nx = v.ny = v.nz = n;
  v.spacing = {0.1, 0.1, 0.1};
  v.values.resize(v.voxel_count());
  const double c = (n - 1) / 2.0, s = n / 256.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = (x - c) / s, dy = (y - c) / s, dz = (z - c) / s;
        // an ellipsoid with surface relief, a shell, a core and an off-centre inclusion
        const double body = std::sqrt(dx * dx / 1.2 + dy * dy + dz * dz / 0.8) - 6.0 * std::sin(dx * 0.08) * std::cos(dy * 0.07);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double inc = std::sqrt((dx - 30) * (dx - 30) + (dy + 20) * (dy + 20) + dz * dz);
        float value = 0.0f;
        if (body < 110) value = 1.0f;
        if (r < 80) value = 2.0f;
        if (r < 45 || inc < 12) value = 3.0f;
        v.values[x + std::size_t(n) * (y + std::size_t(n) * z)] = value;
      }
  return v;
}

template <class F>
double median_ms(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(ms_since(start));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 128 : 256;
  const int reps = quick ? 1 : 3;
  const strata::Volume volume = phantom(n);
  const float thresholds[3] = {0.5f, 1.5f, 2.5f};

  std::size_t counted = 0;
  const double scan = median_ms(reps, [&] {
    std::size_t c = 0;
    for (float v : volume.values) c += (v >= thresholds[0]) + (v >= thresholds[1]) + (v >= thresholds[2]);
    counted = c;
  });

  std::printf("%d^3 voxels (%.1f M), 3 thresholds; baseline scan (classify every voxel 3x): %.1f ms (%zu hits)\n\n", n,
              volume.voxel_count() / 1e6, scan, counted);
  std::printf("| layer | threshold | extract (ms) | vs scan | triangles | Taubin x5 (ms) | decimate to 100k (ms) | triangles after |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  double total = 0;
  for (int i = 0; i < 3; ++i) {
    strata::TriMesh mesh;
    const double extract = median_ms(reps, [&] {
      const strata::Status st = strata::extract_isosurface(volume, thresholds[i], mesh);
      if (!st.ok()) std::fprintf(stderr, "%s\n", st.message().c_str()), std::exit(1);
    });
    const std::size_t raw = mesh.triangle_count();
    strata::TriMesh smoothed = mesh;
    const double smooth = median_ms(1, [&] { (void)strata::smooth_taubin(smoothed, 5); });
    const double decimate = median_ms(1, [&] {
      const strata::Status st = strata::decimate(smoothed, 100000);
      if (!st.ok()) std::fprintf(stderr, "%s\n", st.message().c_str()), std::exit(1);
    });
    total += extract + smooth + decimate;
    std::printf("| %d | %.1f | %.0f | %.1fx | %zu | %.0f | %.0f | %zu |\n", i, thresholds[i], extract, extract / scan, raw,
                smooth, decimate, smoothed.triangle_count());
  }
  std::printf("\nall three layers, extract + smooth + decimate: %.1f s\n", total / 1000.0);
  return 0;
}
