// Shared helpers of the libFuzzer targets: turning fuzz bytes into the inputs Blender gives.
//
// Floats are taken from raw bytes, so NaN, infinities, denormals and huge values all appear;
// indices are raw int32 (negative and out of range included) with a bias towards valid ones so
// the fuzzer also reaches the code behind validation. Inputs are kept small (a few hundred
// elements) so each run is fast; the size checks for huge counts are covered by regression tests.
#pragma once

#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "strata/mesh.hpp"

namespace strata_fuzz {

inline float any_float(FuzzedDataProvider& fdp) {
  // mostly "ordinary" values in [-4, 4], sometimes raw bit patterns (NaN, Inf, 1e38, denormals)
  if (fdp.ConsumeIntegralInRange<int>(0, 15) == 0) {
    uint32_t bits = fdp.ConsumeIntegral<uint32_t>();
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }
  return fdp.ConsumeFloatingPointInRange<float>(-4.0f, 4.0f);
}

inline std::vector<float> floats(FuzzedDataProvider& fdp, std::size_t count) {
  std::vector<float> v(count);
  for (auto& f : v) f = any_float(fdp);
  return v;
}

inline int32_t index_below(FuzzedDataProvider& fdp, std::size_t bound) {
  if (fdp.ConsumeIntegralInRange<int>(0, 31) == 0) return fdp.ConsumeIntegral<int32_t>();
  if (bound == 0) return 0;
  return static_cast<int32_t>(fdp.ConsumeIntegralInRange<std::size_t>(0, bound - 1));
}

inline std::vector<int32_t> indices(FuzzedDataProvider& fdp, std::size_t count, std::size_t bound) {
  std::vector<int32_t> v(count);
  for (auto& i : v) i = index_below(fdp, bound);
  return v;
}

// a MeshView and the buffers it borrows, built like the bridge builds them (optional arrays
// may be absent)
struct FuzzMesh {
  std::vector<float> positions, uvs, normals, tangents;
  std::vector<int32_t> tri_vertices, tri_loops, tri_materials;
  strata::MeshView view;

  void build(FuzzedDataProvider& fdp, std::size_t max_vertices = 48, std::size_t max_triangles = 64) {
    const std::size_t nv = fdp.ConsumeIntegralInRange<std::size_t>(0, max_vertices);
    const std::size_t nt = fdp.ConsumeIntegralInRange<std::size_t>(0, max_triangles);
    const bool own_loops = fdp.ConsumeBool();
    const std::size_t nl = own_loops ? fdp.ConsumeIntegralInRange<std::size_t>(0, 3 * max_triangles) : 3 * nt;
    positions = floats(fdp, nv * 3);
    tri_vertices = indices(fdp, nt * 3, nv);
    if (own_loops) tri_loops = indices(fdp, nt * 3, nl);
    const uint8_t flags = fdp.ConsumeIntegral<uint8_t>();
    if (flags & 1) uvs = floats(fdp, nl * 2);
    if (flags & 2) normals = floats(fdp, nl * 3);
    if (flags & 4) tangents = floats(fdp, nl * 4);
    int32_t materials = 0;
    if (flags & 8) {
      materials = fdp.ConsumeIntegralInRange<int32_t>(0, 4);
      tri_materials = indices(fdp, nt, materials ? materials : 2);
    }
    view = strata::MeshView{};
    view.positions = positions.data();
    view.vertex_count = nv;
    view.tri_vertices = tri_vertices.data();
    view.triangle_count = nt;
    view.tri_loops = own_loops ? tri_loops.data() : nullptr;
    view.loop_count = nl;
    view.loop_uvs = (flags & 1) ? uvs.data() : nullptr;
    view.loop_normals = (flags & 2) ? normals.data() : nullptr;
    view.loop_tangents = (flags & 4) ? tangents.data() : nullptr;
    view.tri_materials = (flags & 8) ? tri_materials.data() : nullptr;
    view.material_count = materials;
  }
};

// a file holding the fuzz bytes, for the readers that take a path (one per process, rewritten
// for every input, removed at exit)
class TempFile {
public:
  explicit TempFile(const std::string& extension) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/strata_fuzz_" + std::to_string(getpid()) + extension;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& write(const uint8_t* data, std::size_t size) {
    if (FILE* f = std::fopen(path_.c_str(), "wb")) {
      if (size) std::fwrite(data, 1, size, f);
      std::fclose(f);
    }
    return path_;
  }
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

}  // namespace strata_fuzz
