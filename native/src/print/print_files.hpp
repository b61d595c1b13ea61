// Internal, shared by the print writers: writing whole files with every error checked (a full
// disk shows up in fwrite or fclose, not in fopen), numbers as text, texture coordinates indexed.
#pragma once

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "strata/output_files.hpp"
#include "strata/print_export.hpp"
#include "strata/status.hpp"
#include "zip_writer.hpp"

namespace strata::detail {

using strata::write_error;  // strata/output_files.hpp

// the pieces one after the other into one file
inline Status write_whole_file(const std::string& path, const std::vector<ByteSpan>& pieces) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return write_error(path, errno);
  int error = 0;
  for (const ByteSpan& p : pieces) {
    if (!p.size) continue;
    if (std::fwrite(p.data, 1, p.size, f) != p.size) {
      error = errno ? errno : EIO;
      break;
    }
  }
  if (std::fflush(f) != 0 && !error) error = errno;
  if (std::fclose(f) != 0 && !error) error = errno;
  return error ? write_error(path, error) : Status{};
}

inline Status write_whole_file(const std::string& path, const void* data, std::size_t size) {
  return write_whole_file(path, std::vector<ByteSpan>{{data, size}});
}

// the shortest text that reads back to the same float (locale-independent)
inline char* put_float(char* out, float v) { return std::to_chars(out, out + 32, v).ptr; }
inline char* put_uint(char* out, uint64_t v) { return std::to_chars(out, out + 24, v).ptr; }
constexpr std::size_t max_float_chars = 16, max_uint_chars = 20;  // "-1.1754944e-38", 2^64 - 1

// one texture coordinate per distinct (vertex, uv) pair, coordinate v being vertex v's first uv
// (unused vertices get (0, 0)): `uvs` gets 2 floats per coordinate,
// `corner_uv` the coordinate of each triangle corner (obj_writer.cpp)
void index_corner_uvs(const PrintMesh& mesh, std::vector<float>& uvs, std::vector<uint32_t>& corner_uv);

}  // namespace strata::detail

namespace strata {

struct ThreeMFLayer;

// the 3MF in two steps, so that the model XML is built while the PNGs are still being encoded:
// build_model() formats and deflates the model (on up to `threads` threads, 0: all), write()
// then embeds the PNG files and writes the package to `path` in one go (write_3mf, print_export.hpp,
// is the two in a row)
class ThreeMFPackage {
public:
  ThreeMFPackage();
  ~ThreeMFPackage();
  Status build_model(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                     const std::vector<std::string>& png_paths, const std::vector<std::string>& png_names,
                     int threads, const std::vector<std::array<uint8_t, 3>>* colours = nullptr);
  Status write(int threads);

private:
  std::string path_;
  std::vector<std::string> png_paths_, png_names_;
  std::vector<ThreeMFLayer> layers_;
  std::vector<detail::DeflateChunk> model_;
  std::string model_rels_;
};

}  // namespace strata
