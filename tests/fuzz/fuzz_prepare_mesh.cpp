// libFuzzer target: prepare_mesh (Blender polygons -> world-space triangles, ear clipping of
// n-gons, corner normals) on arbitrary polygon buffers and world matrices.
#include "fuzz_common.hpp"
#include "strata/mesh_prepare.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  const std::size_t nv = fdp.ConsumeIntegralInRange<std::size_t>(0, 48);
  const std::size_t nf = fdp.ConsumeIntegralInRange<std::size_t>(0, 24);
  std::vector<int32_t> starts(nf), totals(nf);
  std::size_t loops = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    // mostly consistent faces (3..12 corners, packed), sometimes raw values
    if (fdp.ConsumeIntegralInRange<int>(0, 15) == 0) {
      starts[f] = fdp.ConsumeIntegral<int32_t>();
      totals[f] = fdp.ConsumeIntegral<int32_t>();
    } else {
      starts[f] = static_cast<int32_t>(loops);
      totals[f] = fdp.ConsumeIntegralInRange<int32_t>(3, 12);
      loops += static_cast<std::size_t>(totals[f]);
    }
  }
  if (fdp.ConsumeBool()) loops = fdp.ConsumeIntegralInRange<std::size_t>(0, loops + 8);
  std::vector<float> positions = strata_fuzz::floats(fdp, nv * 3);
  std::vector<int32_t> loop_vertices = strata_fuzz::indices(fdp, loops, nv);
  const uint8_t flags = fdp.ConsumeIntegral<uint8_t>();
  std::vector<int32_t> materials = strata_fuzz::indices(fdp, nf, 4);
  std::vector<uint8_t> smooth(nf);
  for (auto& s : smooth) s = fdp.ConsumeIntegral<uint8_t>();
  std::vector<float> vertex_normals = strata_fuzz::floats(fdp, (flags & 4) ? nv * 3 : 0);
  std::vector<float> face_normals = strata_fuzz::floats(fdp, (flags & 8) ? nf * 3 : 0);
  std::vector<float> corner_normals = strata_fuzz::floats(fdp, (flags & 16) ? loops * 3 : 0);
  std::vector<float> matrix = strata_fuzz::floats(fdp, 16);

  strata::PolygonMeshView m;
  m.positions = positions.data();
  m.vertex_count = nv;
  m.loop_vertices = loop_vertices.data();
  m.loop_count = loops;
  m.face_loop_starts = starts.data();
  m.face_loop_totals = totals.data();
  m.face_count = nf;
  m.face_materials = (flags & 1) ? materials.data() : nullptr;
  m.material_count = fdp.ConsumeIntegralInRange<int32_t>(0, 4);
  m.face_smooth = (flags & 2) ? smooth.data() : nullptr;
  m.vertex_normals = (flags & 4) ? vertex_normals.data() : nullptr;
  m.face_normals = (flags & 8) ? face_normals.data() : nullptr;
  m.corner_normals = (flags & 16) ? corner_normals.data() : nullptr;
  m.matrix = (flags & 32) ? matrix.data() : nullptr;

  strata::PreparedMesh out;
  const strata::Status status = strata::prepare_mesh(m, (flags & 64) != 0, out);
  if (status.ok()) {
    // the result must itself be a valid MeshView: every index in range
    for (int32_t v : out.tri_vertices)
      if (v < 0 || static_cast<std::size_t>(v) * 3 >= out.positions.size()) __builtin_trap();
    if (out.tri_loops.size() != out.tri_vertices.size()) __builtin_trap();
  }
  return 0;
}
