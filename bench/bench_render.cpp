// Benchmark of the native multi-layer renderer on the paper's three-plates artifact (Figure 5),
// with Embree's all-hits ray casting as the peer that collects the same per-pixel fragment lists.
//
// The artifact: k stacked plates, each a closed lens-shaped slab whose front and back sheets
// share the rim. A plate is a polar grid (S segments, R rings: 2 S (2 R - 1) triangles) mapped
// onto a square, so it fills the screen. Levels of detail of the paper, over 3 plates:
//   46,530 = 3 x 15,510 (S 165, R 24), 186,120 = 3 x 62,040 (S 220, R 71),
//   744,480 = 3 x 248,160 (S 528, R 118).
// Each plate has a PBR material with 1024 x 1024 base colour and normal maps and 512 x 512
// roughness / metallic / occlusion maps. Times are medians of repeated runs, in milliseconds,
// and include everything a call to strata::render does (checks, texture decode, setup, tiles).
//
//   bench_render [--quick]   prints Markdown tables (as in BENCHMARKS.md)
//   bench_render --target    the target configuration only, both paths (for a profiler)
//   bench_render --once [N]  N (default 1) single-threaded per-layer renders of it (for callgrind
//                            or perf)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <time.h>
#include <vector>

#include "strata/render.hpp"
#include "strata/shading.hpp"

#ifdef STRATA_HAVE_EMBREE
#include <embree3/rtcore.h>
#endif

namespace {

struct Plate {
  std::vector<float> positions, uvs;
  std::vector<int32_t> triangles;
};

struct Lod {
  const char* name;
  int segments, rings;
};
const Lod lods[3] = {{"46,530", 165, 24}, {"186,120", 220, 71}, {"744,480", 528, 118}};

// plate `index` of the stack: centred at z = -0.3 index, half-size 1, thickness 0.1 at the centre
Plate make_plate(int index, int segments, int rings) {
  Plate p;
  const double pi = 3.14159265358979;
  const float z0 = -0.3f * float(index);
  auto surface = [&](double rho, double theta, int side, float* xyz, float* uv) {
    const double c = std::cos(theta), s = std::sin(theta);
    const double m = std::max(std::fabs(c), std::fabs(s));
    const double x = rho * c / m, y = rho * s / m;  // concentric squares
    const double wave = 0.02 * std::sin(3 * x + index) * std::cos(2 * y);
    const double half = 0.05 * (1 - std::pow(rho, 8));
    xyz[0] = float(x), xyz[1] = float(y), xyz[2] = float(z0 + wave + side * half);
    uv[0] = float(0.5 + 0.5 * x), uv[1] = float(0.5 + 0.5 * y);
  };
  // vertices: per side a centre and rings 1..R-1; the rim ring R is shared by both sides
  auto add = [&](double rho, double theta, int side) {
    float xyz[3], uv[2];
    surface(rho, theta, side, xyz, uv);
    p.positions.insert(p.positions.end(), xyz, xyz + 3);
    p.uvs.insert(p.uvs.end(), uv, uv + 2);
    return int32_t(p.positions.size() / 3 - 1);
  };
  std::vector<int32_t> rim(std::size_t(segments) + 0);
  for (int j = 0; j < segments; ++j) rim[std::size_t(j)] = add(1.0, 2 * pi * j / segments, 0);
  for (int side : {+1, -1}) {
    const int32_t centre = add(0.0, 0.0, side);
    std::vector<int32_t> ring_start(std::size_t(rings) + 1);
    for (int i = 1; i < rings; ++i) {
      ring_start[std::size_t(i)] = int32_t(p.positions.size() / 3);
      for (int j = 0; j < segments; ++j) add(double(i) / rings, 2 * pi * j / segments, side);
    }
    auto v = [&](int i, int j) {
      j %= segments;
      return i == rings ? rim[std::size_t(j)] : ring_start[std::size_t(i)] + j;
    };
    // counter-clockwise seen from outside: +z for the front sheet, -z for the back one
    auto tri = [&](int32_t a, int32_t b, int32_t c) {
      if (side > 0) p.triangles.insert(p.triangles.end(), {a, b, c});
      else p.triangles.insert(p.triangles.end(), {a, c, b});
    };
    for (int j = 0; j < segments; ++j) tri(centre, v(1, j), v(1, j + 1));
    for (int i = 1; i < rings; ++i)
      for (int j = 0; j < segments; ++j) {
        tri(v(i, j), v(i + 1, j), v(i + 1, j + 1));
        tri(v(i, j), v(i + 1, j + 1), v(i, j + 1));
      }
  }
  // uvs per corner, as the add-on passes them
  std::vector<float> corner_uvs;
  corner_uvs.reserve(p.triangles.size() * 2);
  for (int32_t t : p.triangles) corner_uvs.insert(corner_uvs.end(), {p.uvs[std::size_t(t) * 2], p.uvs[std::size_t(t) * 2 + 1]});
  p.uvs.swap(corner_uvs);
  return p;
}

std::vector<float> make_map(int size, int kind) {
  std::vector<float> px(std::size_t(size) * size * 4);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      float* p = px.data() + (std::size_t(y) * size + x) * 4;
      const float u = float(x) / size, v = float(y) / size;
      const float n = 0.5f + 0.5f * std::sin(40 * u) * std::cos(33 * v);
      if (kind == 0) p[0] = 0.6f * n + 0.2f, p[1] = 0.4f, p[2] = 0.3f * (1 - n) + 0.1f;             // base colour
      else if (kind == 1) p[0] = 0.5f + 0.2f * std::cos(40 * u), p[1] = 0.5f + 0.2f * std::sin(33 * v), p[2] = 0.9f;  // normal
      else p[0] = p[1] = p[2] = 0.3f + 0.5f * n;                                                      // data
      p[3] = 1;
    }
  return px;
}

struct Artifact {
  std::vector<Plate> plates;
  std::vector<float> base, normal, data;
  std::vector<strata::LayerView> layers;
  std::size_t triangles = 0;

  Artifact(int plate_count, const Lod& lod)
      : base(make_map(1024, 0)), normal(make_map(1024, 1)), data(make_map(512, 2)) {
    for (int i = 0; i < plate_count; ++i) plates.push_back(make_plate(i, lod.segments, lod.rings));
    strata::MaterialView m;
    m.base_color = {base.data(), 1024, 1024, true};
    m.base_color_factor[0] = m.base_color_factor[1] = m.base_color_factor[2] = 1.0f;
    m.normal = {normal.data(), 1024, 1024, false};
    m.roughness = {data.data(), 512, 512, false};
    m.roughness_factor = 1.0f;
    m.metallic = {data.data(), 512, 512, false};
    m.metallic_factor = 0.3f;
    m.occlusion = {data.data(), 512, 512, false};
    layers.resize(plates.size());
    for (std::size_t i = 0; i < plates.size(); ++i) {
      strata::MeshView& v = layers[i].mesh;
      v.positions = plates[i].positions.data();
      v.vertex_count = plates[i].positions.size() / 3;
      v.tri_vertices = plates[i].triangles.data();
      v.triangle_count = plates[i].triangles.size() / 3;
      v.loop_uvs = plates[i].uvs.data();
      v.loop_count = plates[i].uvs.size() / 2;
      layers[i].materials = {m};
      layers[i].highlight = i == 1;
      triangles += v.triangle_count;
    }
  }
};

// a perspective camera on +z looking down; `coverage` is the fraction of the screen the
// outermost plate covers (its square is sqrt(coverage) of the screen side)
strata::RenderSettings camera(double coverage, int size = 1024) {
  strata::RenderSettings s;
  const float distance = 20.0f;
  const float half = coverage >= 1.0 ? 0.93f : float(1.0 / std::sqrt(coverage));  // view half-extent at z = 0
  const float t = distance / half;  // 1 / tan(fov / 2)
  const float n = 1.0f, f = 100.0f;
  const float proj[16] = {t, 0, 0, 0, 0, t, 0, 0, 0, 0, (f + n) / (n - f), 2 * f * n / (n - f), 0, 0, -1, 0};
  const float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -distance, 0, 0, 0, 1};
  std::memcpy(s.projection, proj, sizeof proj);
  std::memcpy(s.view, view, sizeof view);
  s.width = s.height = size;
  return s;
}

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

// CPU time (all threads) of the last median_ms call's runs, median; on a machine shared with
// other work wall times stretch, CPU time much less
double last_cpu_ms = 0;

template <class F>
double median_ms(int runs, F&& f) {
  std::vector<double> t, c;
  f();  // warm-up
  for (int i = 0; i < runs; ++i) {
    const double a = now_ms(), ca = cpu_ms();
    f();
    t.push_back(now_ms() - a);
    c.push_back(cpu_ms() - ca);
  }
  std::sort(t.begin(), t.end());
  std::sort(c.begin(), c.end());
  last_cpu_ms = c[c.size() / 2];
  return t[t.size() / 2];
}

// "wall (cpu)" of a render, as a table cell
std::string cell(double wall) {
  char text[64];
  std::snprintf(text, sizeof text, "%.0f (%.0f)", wall, last_cpu_ms);
  return text;
}

double render_ms(const Artifact& a, strata::RenderSettings s, int runs) {
  strata::RenderResult r;
  return median_ms(runs, [&] {
    const strata::Status st = strata::render(a.layers, s, r);
    if (!st.ok()) std::fprintf(stderr, "render failed: %s\n", st.message().c_str());
  });
}

// fraction of pixels with at least one fragment, and fragments per pixel
void measure(const Artifact& a, strata::RenderSettings s, double& coverage, double& fragments_per_pixel) {
  s.diagnostics = true;
  strata::RenderResult r;
  strata::render(a.layers, s, r);
  std::size_t covered = 0;
  for (uint32_t c : r.fragment_count) covered += c > 0;
  coverage = double(covered) / double(r.fragment_count.size());
  fragments_per_pixel = double(r.fragments) / double(r.fragment_count.size());
}

#ifdef STRATA_HAVE_EMBREE
// Embree's way to the same per-pixel fragment lists: one primary ray per pixel centre, every hit
// collected by an intersection filter that rejects it (so traversal continues), then sorted
struct HitRecord {
  float t;
  unsigned layer, prim;
  bool front;
};
struct CollectContext {
  RTCIntersectContext context;
  std::vector<HitRecord>* hits;
};

void collect_hit(const RTCFilterFunctionNArguments* args) {
  CollectContext* c = reinterpret_cast<CollectContext*>(args->context);
  RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
  RTCHit* hit = reinterpret_cast<RTCHit*>(args->hit);
  const float facing = hit->Ng_x * ray->dir_x + hit->Ng_y * ray->dir_y + hit->Ng_z * ray->dir_z;
  c->hits->push_back({ray->tfar, hit->geomID, hit->primID, facing < 0});
  args->valid[0] = 0;  // reject: keep traversing for the next hit
}

struct EmbreeResult {
  double build_ms = 0, collect_ms = 0, collect_cpu_ms = 0;
  std::size_t fragments = 0;
};

EmbreeResult embree_all_hits(const Artifact& a, const strata::RenderSettings& s, int runs, int threads) {
  EmbreeResult out;
  RTCDevice device = rtcNewDevice(("threads=" + std::to_string(threads)).c_str());
  RTCScene scene = nullptr;
  out.build_ms = median_ms(runs, [&] {
    if (scene) rtcReleaseScene(scene);
    scene = rtcNewScene(device);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    for (const strata::LayerView& l : a.layers) {
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, l.mesh.positions, 0,
                                 sizeof(float) * 3, l.mesh.vertex_count);
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, l.mesh.tri_vertices, 0,
                                 sizeof(int32_t) * 3, l.mesh.triangle_count);
      rtcSetGeometryIntersectFilterFunction(g, collect_hit);
      rtcCommitGeometry(g);
      rtcAttachGeometry(scene, g);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
  });
  // camera rays from the same matrices: eye at (0, 0, distance), through pixel centres
  const float eye_z = -s.view[11];
  const float t = s.projection[0];
  std::vector<std::size_t> counts(static_cast<std::size_t>(threads));
  out.collect_ms = median_ms(runs, [&] {
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w)
      pool.emplace_back([&, w] {
        std::vector<HitRecord> hits;
        hits.reserve(64);
        std::size_t total = 0;
        for (int y = w; y < s.height; y += threads)
          for (int x = 0; x < s.width; ++x) {
            CollectContext c;
            rtcInitIntersectContext(&c.context);
            hits.clear();
            c.hits = &hits;
            RTCRayHit rh;
            rh.ray.org_x = 0, rh.ray.org_y = 0, rh.ray.org_z = eye_z;
            rh.ray.dir_x = ((x + 0.5f) / s.width * 2 - 1) / t;
            rh.ray.dir_y = ((y + 0.5f) / s.height * 2 - 1) / t;
            rh.ray.dir_z = -1;
            rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.time = 0, rh.ray.mask = ~0u, rh.ray.flags = 0;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &c.context, &rh);
            std::sort(hits.begin(), hits.end(), [](const HitRecord& p, const HitRecord& q) { return p.t < q.t; });
            total += hits.size();
          }
        counts[std::size_t(w)] = total;
      });
    for (std::thread& th : pool) th.join();
  });
  out.collect_cpu_ms = last_cpu_ms;
  for (std::size_t c : counts) out.fragments += c;
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return out;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const bool target_only = argc > 1 && std::strcmp(argv[1], "--target") == 0;
  if (argc > 1 && std::strcmp(argv[1], "--once") == 0) {  // per-layer renders of the target (for a profiler)
    const Artifact a(3, lods[2]);
    strata::RenderSettings s = camera(1.0);
    s.threads = 1;
    strata::RenderResult r;
    const int count = argc > 2 ? std::max(1, std::atoi(argv[2])) : 1;
    std::vector<double> cpu;
    for (int i = 0; i < count; ++i) {
      const double c0 = cpu_ms();
      if (!strata::render(a.layers, s, r).ok()) return 1;
      cpu.push_back(cpu_ms() - c0);
    }
    std::sort(cpu.begin(), cpu.end());
    std::printf("per-layer, 1 thread: %.1f ms CPU (least), %.1f ms (median) of %d renders\n", cpu.front(),
                cpu[cpu.size() / 2], count);
    return 0;
  }
  const int runs = quick ? 3 : 7;
  if (target_only) {  // the target configuration alone (for profiling)
    const Artifact a(3, lods[2]);
    for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
      strata::RenderSettings s = camera(1.0);
      s.path = path;
      timespec c0, c1;
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
      const double wall = render_ms(a, s, 5);
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
      const double cpu = (double(c1.tv_sec - c0.tv_sec) * 1e3 + double(c1.tv_nsec - c0.tv_nsec) * 1e-6) / 6;
      std::printf("%s: %.1f ms wall (median), %.1f ms cpu per render\n",
                  path == strata::RenderPath::per_layer ? "per-layer" : "A-buffer", wall, cpu);
    }
    return 0;
  }
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::printf("# bench_render: %u hardware threads, median of %d runs, 1024 x 1024, times in ms as\n"
              "# wall (CPU time of all threads)\n\n", threads, runs);

  using strata::RenderPath;
  using strata::ShadingMode;
  auto settings = [](double coverage, RenderPath path, ShadingMode shading) {
    strata::RenderSettings s = camera(coverage);
    s.path = path;
    s.shading = shading;
    return s;
  };

  std::printf("## Figure 5a: triangles x screen coverage (3 layers, full PBR)\n\n");
  std::printf("| triangles | coverage (measured) | fragments / pixel | per-layer | A-buffer | A-buffer / per-layer |\n");
  std::printf("| ---: | ---: | ---: | ---: | ---: | ---: |\n");
  double target_per_layer = 0, target_abuffer = 0, target_per_layer_cpu = 0, target_abuffer_cpu = 0;
  for (const Lod& lod : lods) {
    const Artifact a(3, lod);
    for (double coverage : {0.5, 0.75, 1.0}) {
      double measured = 0, fpp = 0;
      measure(a, settings(coverage, RenderPath::per_layer, ShadingMode::pbr), measured, fpp);
      const double pl = render_ms(a, settings(coverage, RenderPath::per_layer, ShadingMode::pbr), runs);
      const std::string plc = cell(pl);
      const double pl_cpu = last_cpu_ms;
      const double ab = render_ms(a, settings(coverage, RenderPath::abuffer, ShadingMode::pbr), runs);
      std::printf("| %s | %.0f %% | %.2f | %s | %s | %.2f |\n", lod.name, measured * 100, fpp, plc.c_str(),
                  cell(ab).c_str(), ab / pl);
      std::fflush(stdout);
      if (&lod == &lods[2] && coverage == 1.0) {
        target_per_layer = pl, target_abuffer = ab;
        target_per_layer_cpu = pl_cpu, target_abuffer_cpu = last_cpu_ms;
      }
    }
  }

  std::printf("\n## Figure 5b: layers (62,040 triangles per plate, 100 %% coverage, full PBR)\n\n");
  std::printf("| layers | triangles | per-layer | A-buffer | per-layer / 3-layer time |\n| ---: | ---: | ---: | ---: | ---: |\n");
  double base3 = 0;
  for (int k : {3, 6, 9}) {
    const Artifact a(k, lods[1]);
    const double pl = render_ms(a, settings(1.0, RenderPath::per_layer, ShadingMode::pbr), runs);
    const std::string plc = cell(pl);
    const double ab = render_ms(a, settings(1.0, RenderPath::abuffer, ShadingMode::pbr), runs);
    if (k == 3) base3 = pl;
    std::printf("| %d | %zu | %s | %s | %.2f |\n", k, a.triangles, plc.c_str(), cell(ab).c_str(), pl / base3);
    std::fflush(stdout);
  }

  std::printf("\n## Figures 5c/5d/5e: shading and alpha blending (3 layers, 100 %% coverage)\n\n");
  std::printf("| triangles | per-layer geometry | per-layer PBR | PBR / geometry | A-buffer geometry | A-buffer PBR "
              "| alpha blend PBR | alpha blend / per-layer PBR |\n| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Lod& lod : lods) {
    const Artifact a(3, lod);
    const double pg = render_ms(a, settings(1.0, RenderPath::per_layer, ShadingMode::geometry), runs);
    const std::string pgc = cell(pg);
    const double pp = render_ms(a, settings(1.0, RenderPath::per_layer, ShadingMode::pbr), runs);
    const std::string ppc = cell(pp);
    const double ag = render_ms(a, settings(1.0, RenderPath::abuffer, ShadingMode::geometry), runs);
    const std::string agc = cell(ag);
    const double ap = render_ms(a, settings(1.0, RenderPath::abuffer, ShadingMode::pbr), runs);
    const std::string apc = cell(ap);
    strata::RenderSettings blend = settings(1.0, RenderPath::per_layer, ShadingMode::pbr);
    blend.mode = strata::ViewMode::alpha_blend;
    const double bl = render_ms(a, blend, runs);
    std::printf("| %s | %s | %s | %.2f | %s | %s | %s | %.2f |\n", lod.name, pgc.c_str(), ppc.c_str(), pp / pg,
                agc.c_str(), apc.c_str(), cell(bl).c_str(), bl / pp);
    std::fflush(stdout);
  }

#ifdef STRATA_HAVE_EMBREE
  std::printf("\n## Peer: Embree 3 all-hits ray casting (744,480 triangles, 3 layers, 100 %% coverage)\n\n");
  {
    const Artifact a(3, lods[2]);
    const EmbreeResult e = embree_all_hits(a, camera(1.0), runs, int(threads));
    double coverage = 0, fpp = 0;
    measure(a, settings(1.0, RenderPath::abuffer, ShadingMode::geometry), coverage, fpp);
    std::printf("| what | wall ms | CPU ms | wall / Embree | CPU / Embree | fragments |\n"
                "| --- | ---: | ---: | ---: | ---: | ---: |\n");
    const double peer = e.collect_ms, peer_cpu = e.collect_cpu_ms;
    std::printf("| Embree BVH build (not in the ratios) | %.0f | | | | |\n", e.build_ms);
    std::printf("| Embree all hits + per-pixel sort | %.0f | %.0f | 1.00 | 1.00 | %zu |\n", peer, peer_cpu, e.fragments);
    auto row = [&](const char* what, strata::RenderPath path, strata::ShadingMode shading, const char* fragments) {
      const double wall = render_ms(a, settings(1.0, path, shading), runs);
      std::printf("| %s | %.0f | %.0f | %.2f | %.2f | %s |\n", what, wall, last_cpu_ms, wall / peer,
                  last_cpu_ms / peer_cpu, fragments);
    };
    const std::string ours = std::to_string(std::size_t(fpp * 1024 * 1024 + 0.5));
    row("ours, A-buffer, geometry shading (complete image)", RenderPath::abuffer, ShadingMode::geometry, ours.c_str());
    row("ours, A-buffer, full PBR (complete image)", RenderPath::abuffer, ShadingMode::pbr, "");
    row("ours, per-layer, full PBR (complete image)", RenderPath::per_layer, ShadingMode::pbr, "");
  }
#endif

  std::printf("\n## Targets (744,480 triangles, 3 layers, 1024 x 1024, 100 %% coverage, full PBR)\n\n");
  std::printf("| path | wall ms (median) | CPU ms / %u threads | target ms | met (wall) |\n"
              "| --- | ---: | ---: | ---: | --- |\n", threads);
  std::printf("| per-layer | %.0f | %.0f | 150 | %s |\n", target_per_layer, target_per_layer_cpu / threads,
              target_per_layer <= 150 ? "yes" : "no");
  std::printf("| A-buffer | %.0f | %.0f | 400 | %s |\n", target_abuffer, target_abuffer_cpu / threads,
              target_abuffer <= 400 ? "yes" : "no");
  return 0;
}
