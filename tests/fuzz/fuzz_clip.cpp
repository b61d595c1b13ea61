// libFuzzer target: make_windows + inset_window + clip_mesh + check_edges on arbitrary meshes
// and window matrices (zero scale, NaN, shear, projective rows), as the print export uses them.
#include "fuzz_common.hpp"
#include "strata/clip.hpp"
#include "strata/edge_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  const std::size_t window_count = fdp.ConsumeIntegralInRange<std::size_t>(0, 4);
  std::vector<float> matrices(window_count * 16);
  for (std::size_t w = 0; w < window_count; ++w) {
    float* m = matrices.data() + w * 16;
    for (int k = 0; k < 12; ++k) m[k] = strata_fuzz::any_float(fdp);
    const bool affine = fdp.ConsumeIntegralInRange<int>(0, 7) != 0;
    for (int k = 12; k < 16; ++k) m[k] = affine ? (k == 15 ? 1.0f : 0.0f) : strata_fuzz::any_float(fdp);
  }
  const int layer_index = fdp.ConsumeIntegralInRange<int>(0, 8);
  const double inset = fdp.ConsumeFloatingPointInRange<double>(0.0, 1.0);
  strata_fuzz::FuzzMesh mesh;
  mesh.build(fdp);
  if (!mesh.view.validate("fuzz").ok()) return 0;  // the binding validates first

  std::vector<strata::ClipWindow> windows;
  if (!strata::make_windows(matrices.data(), window_count, {}, windows).ok()) return 0;
  for (auto& w : windows) {
    strata::ClipWindow shrunk;
    if (strata::inset_window(w, layer_index, inset, shrunk)) w = shrunk;
  }
  strata::ClippedMesh clipped;
  strata::ClipStats stats;
  const strata::Status status = strata::clip_mesh(mesh.view, windows, clipped, stats);
  if (!status.ok()) return 0;
  for (int32_t v : clipped.tri_vertices)
    if (v < 0 || static_cast<std::size_t>(v) >= clipped.vertex_count()) __builtin_trap();
  if (clipped.tri_windows.size() != clipped.triangle_count()) __builtin_trap();
  strata::check_edges(clipped.positions.data(), clipped.vertex_count(), clipped.tri_vertices.data(),
                      clipped.triangle_count());
  return 0;
}
