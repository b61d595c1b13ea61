// Binary STL: the format every slicer and printer driver reads. Coordinates are the welded
// float positions in millimetres, so triangles sharing a vertex share its exact bits.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "print_files.hpp"
#include "strata/print_export.hpp"

namespace strata {

Status write_stl(const std::string& path, const PrintMesh& mesh) {
  const std::size_t n = mesh.triangle_count();
  if (n > 0xFFFFFFFFu) return Status::invalid("layer '" + mesh.name + "' has too many triangles for STL");
  std::vector<unsigned char> bytes(84 + n * 50, 0);
  std::string header = "Strata print export, millimetres: " + mesh.name;
  std::memcpy(bytes.data(), header.data(), std::min<std::size_t>(header.size(), 80));
  const uint32_t count = static_cast<uint32_t>(n);
  std::memcpy(bytes.data() + 80, &count, 4);  // little endian on every platform Blender runs on
  unsigned char* out = bytes.data() + 84;
  for (std::size_t t = 0; t < n; ++t, out += 50) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &mesh.positions_mm[std::size_t(mesh.tri_vertices[t * 3 + k]) * 3];
    const double u[3] = {double(p[1][0]) - p[0][0], double(p[1][1]) - p[0][1], double(p[1][2]) - p[0][2]};
    const double v[3] = {double(p[2][0]) - p[0][0], double(p[2][1]) - p[0][1], double(p[2][2]) - p[0][2]};
    double nrm[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    float facet[12];
    for (int i = 0; i < 3; ++i) facet[i] = len > 0 ? float(nrm[i] / len) : 0.0f;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) facet[3 + k * 3 + i] = p[k][i];
    std::memcpy(out, facet, sizeof facet);
  }
  return detail::write_whole_file(path, bytes.data(), bytes.size());
}

}  // namespace strata
