// libFuzzer target: the CT volume readers (MetaImage .mhd with LOCAL data, TIFF stack through
// OpenImageIO, raw with a fuzzed layout), then the isosurface of small volumes.
#include <OpenImageIO/imageio.h>

#include "fuzz_common.hpp"
#include "strata/volume.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  OIIO::attribute("threads", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 8) return 0;
  static strata_fuzz::TempFile mhd(".mhd"), tif(".tif"), raw(".raw");
  const int which = data[0] % 3;
  strata::Volume volume;
  strata::Status status;
  if (which == 0) {
    status = strata::read_volume(mhd.write(data + 1, size - 1), volume);
  } else if (which == 1) {
    status = strata::read_volume(tif.write(data + 1, size - 1), volume);
  } else {
    FuzzedDataProvider fdp(data + 1, size - 1);
    strata::RawLayout layout;
    layout.nx = fdp.ConsumeIntegralInRange<int>(-2, 12);
    layout.ny = fdp.ConsumeIntegralInRange<int>(-2, 12);
    layout.nz = fdp.ConsumeIntegralInRange<int>(-2, 12);
    layout.type = static_cast<strata::VoxelType>(fdp.ConsumeIntegralInRange<int>(0, 7));
    layout.big_endian = fdp.ConsumeBool();
    layout.header_bytes = fdp.ConsumeIntegralInRange<std::size_t>(0, 64);
    for (double& s : layout.spacing) s = strata_fuzz::any_float(fdp);
    const std::vector<uint8_t> bytes = fdp.ConsumeRemainingBytes<uint8_t>();
    status = strata::read_raw_volume(raw.write(bytes.data(), bytes.size()), layout, volume);
  }
  if (!status.ok()) return 0;
  if (volume.values.size() != volume.voxel_count()) __builtin_trap();
  if (volume.voxel_count() > 4096) return 0;
  strata::TriMesh mesh;
  if (strata::extract_isosurface(volume, volume.values.empty() ? 0.0f : volume.values[0] + 0.5f, mesh).ok()) {
    for (int32_t v : mesh.triangles)
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertex_count()) __builtin_trap();
    strata::smooth_taubin(mesh, 2);
  }
  return 0;
}
