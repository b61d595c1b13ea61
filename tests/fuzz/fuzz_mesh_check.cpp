// libFuzzer target: MeshView::validate + check_mesh + build_viewport_mesh (the layer view's indexed
// buffers) on arbitrary mesh buffers, as strata.mesh_check and the viewport binding get them.
#include <cstring>

#include "fuzz_common.hpp"
#include "strata/mesh.hpp"
#include "strata/viewport_mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  strata_fuzz::FuzzMesh mesh;
  mesh.build(fdp);
  strata::MeshCheck check;
  const strata::Status status = strata::check_mesh(mesh.view, check);
  if (status.ok()) {
    if (check.vertex_count != mesh.view.vertex_count || check.triangle_count != mesh.view.triangle_count) __builtin_trap();
    strata::ViewportMesh buffers;
    const bool tangents = size % 2 == 1;
    const strata::Status built = strata::build_viewport_mesh(mesh.view, tangents, buffers);
    if (built.ok()) {
      if (buffers.indices.size() != mesh.view.triangle_count * 3 || buffers.vertex_count() > buffers.indices.size())
        __builtin_trap();
      for (std::size_t k = 0; k < buffers.indices.size(); ++k) {
        const uint32_t i = buffers.indices[k];
        if (i >= buffers.vertex_count()) __builtin_trap();
        // one material keeps the mesh's order: every corner draws its own vertex's position
        if (!mesh.view.tri_materials &&
            std::memcmp(buffers.positions.data() + std::size_t(i) * 3, mesh.view.position(mesh.view.vertex(k / 3, int(k % 3))),
                        3 * sizeof(float)) != 0)
          __builtin_trap();
      }
    }
  } else if (status.message().empty()) {
    __builtin_trap();  // every refusal says why
  }
  return 0;
}
