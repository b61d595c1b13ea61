// libFuzzer target: the RTI readers (PTM 1.2, HSH .rti, relight info.json) on arbitrary bytes,
// then validate / relight / normals of whatever was read.
#include "fuzz_common.hpp"
#include "strata/rti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static strata_fuzz::TempFile ptm(".ptm"), rti(".rti"), json("_info.json");
  const int which = data[0] % 3;
  strata_fuzz::TempFile& file = which == 0 ? ptm : which == 1 ? rti : json;
  const std::string& path = file.write(data + 1, size - 1);
  strata::Rti out;
  strata::Status status = which == 0 ? strata::read_ptm(path, out)
                          : which == 1 ? strata::read_hsh(path, out)
                                       : strata::read_relight(path, out);
  if (!status.ok()) return 0;
  if (!out.validate().ok()) __builtin_trap();  // a reader returns only valid RTIs
  if (out.pixel_count() > 4096) return 0;      // keep each run fast
  strata::RelightParams params;
  params.mode = static_cast<strata::RelightMode>(data[0] % 4);
  std::vector<float> rgba, normals, albedo;
  strata::rti_relight(out, params, rgba);
  strata::rti_normals_albedo(out, normals, albedo);
  return 0;
}
