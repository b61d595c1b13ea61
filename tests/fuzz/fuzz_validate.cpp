// libFuzzer target: validate_layers + nesting_order (CGAL) on one to three arbitrary meshes.
#include "fuzz_common.hpp"
#include "strata/validate.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  const std::size_t count = fdp.ConsumeIntegralInRange<std::size_t>(0, 3);
  std::vector<strata_fuzz::FuzzMesh> meshes(count);
  std::vector<strata::MeshView> views;
  for (auto& m : meshes) {
    m.build(fdp, 24, 32);
    views.push_back(m.view);
  }
  strata::ValidateOptions options;
  options.threads = 1;
  options.max_pairs = 200;
  options.time_budget_seconds = 0.5;
  strata::ValidationReport report;
  const strata::Status status = strata::validate_layers(views.data(), views.size(), options, report);
  if (status.ok() && report.layers.size() != count) __builtin_trap();
  std::vector<std::size_t> order, open;
  if (strata::nesting_order(views.data(), views.size(), order, open).ok()) {
    for (std::size_t i : order)
      if (i >= count) __builtin_trap();
    for (std::size_t i : open)
      if (i >= count) __builtin_trap();
  }
  return 0;
}
