// libFuzzer target: MeshView::validate + check_mesh + expand_corners (the layer view's corner
// buffers) on arbitrary mesh buffers, as strata.mesh_check and the viewport binding get them.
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
    strata::CornerMesh corners;
    const strata::Status expanded = strata::expand_corners(mesh.view, corners);
    if (expanded.ok() && corners.positions.size() != mesh.view.triangle_count * 9) __builtin_trap();
  } else if (status.message().empty()) {
    __builtin_trap();  // every refusal says why
  }
  return 0;
}
