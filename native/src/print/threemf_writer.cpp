// 3MF (core + materials extension) written by our own package writer: lib3mf 1.8's writer
// formats with printf, keeps texture coordinates in a std::map and re-deflates the PNGs, 5-6 s
// on one thread for the three-plates benchmark, 4x the whole export's budget. lib3mf stays the
// independent reader that checks these files in the tests.
//
// One <object type="model"> per layer with its <m:texture2d> (the PNG, stored uncompressed in
// the package: it is compressed already) and an <m:texture2dgroup> of one tex2coord per
// distinct (vertex, uv) pair. 3MF texture space has v = 0 at the bottom of the image, as
// Blender's UVs do, so UVs are written unchanged. The model XML is formatted and deflated in
// independent chunks on every thread (zip_writer.hpp), the package built in memory and
// written in one go under the caller's (temporary) name.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <new>
#include <system_error>

#include "print_files.hpp"
#include "strata/print_export.hpp"
#include "strata/workers.hpp"
#include "zip_writer.hpp"

namespace strata {

struct ThreeMFLayer {
  const PrintMesh* mesh = nullptr;
  bool textured = false;
  bool coloured = false;  // a base material of one colour instead of a texture
  std::array<uint8_t, 3> colour{};
  std::size_t texture_id = 0, group_id = 0, object_id = 0;
  std::vector<float> uvs;          // 2 per tex2coord
  std::vector<uint32_t> corner_uv; // tex2coord of each corner
};

namespace {

// zlib level 1 (retuned in zip_writer.cpp): level 6 makes the XML 25 % smaller at 3-4x the CPU
// (three-plates benchmark, BENCHMARKS.md)
constexpr int xml_level = 1;
constexpr std::size_t elements_per_chunk = 1 << 15;  // ~1-3 MB of XML each

const char* const texture_relationship = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dtexture";

std::string xml_attribute(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c < 0x20 ? ' ' : char(c);  // XML 1.0 has no control characters
    }
  }
  return out;
}

enum class Kind { text, tex2coords, vertices, triangles };

// a run of XML: literal text, then elements [begin, end) of one kind of one layer
struct Piece {
  std::string before;
  Kind kind = Kind::text;
  std::size_t layer = 0, begin = 0, end = 0;
};

constexpr std::size_t max_chars(Kind k) {
  switch (k) {
    case Kind::tex2coords: return 32 + 2 * detail::max_float_chars;
    case Kind::vertices: return 32 + 3 * detail::max_float_chars;
    case Kind::triangles: return 64 + 7 * detail::max_uint_chars;
    default: return 0;
  }
}

template <std::size_t N>
char* put(char* p, const char (&text)[N]) {
  std::memcpy(p, text, N - 1);
  return p + N - 1;
}

// each thread formats its pieces into its own buffer, reused from piece to piece
thread_local std::string xml_buffer;

// the piece's XML into `buffer` (resized to fit), returns its length
std::size_t format_piece(const Piece& piece, const std::vector<ThreeMFLayer>& layers, std::string& buffer) {
  buffer.resize(piece.before.size() + (piece.end - piece.begin) * max_chars(piece.kind));
  char* const start = buffer.data();
  char* p = start;
  std::memcpy(p, piece.before.data(), piece.before.size());
  p += piece.before.size();
  if (piece.kind == Kind::text) return std::size_t(p - start);
  const ThreeMFLayer& l = layers[piece.layer];
  const PrintMesh& m = *l.mesh;
  for (std::size_t i = piece.begin; i < piece.end; ++i) {
    switch (piece.kind) {
      case Kind::tex2coords:
        p = put(p, "<m:tex2coord u=\"");
        p = detail::put_float(p, l.uvs[i * 2]);
        p = put(p, "\" v=\"");
        p = detail::put_float(p, l.uvs[i * 2 + 1]);
        p = put(p, "\"/>\n");
        break;
      case Kind::vertices:
        p = put(p, "<vertex x=\"");
        p = detail::put_float(p, m.positions_mm[i * 3]);
        p = put(p, "\" y=\"");
        p = detail::put_float(p, m.positions_mm[i * 3 + 1]);
        p = put(p, "\" z=\"");
        p = detail::put_float(p, m.positions_mm[i * 3 + 2]);
        p = put(p, "\"/>\n");
        break;
      case Kind::triangles:
        p = put(p, "<triangle v1=\"");
        p = detail::put_uint(p, uint64_t(m.tri_vertices[i * 3]));
        p = put(p, "\" v2=\"");
        p = detail::put_uint(p, uint64_t(m.tri_vertices[i * 3 + 1]));
        p = put(p, "\" v3=\"");
        p = detail::put_uint(p, uint64_t(m.tri_vertices[i * 3 + 2]));
        if (l.textured) {
          // pid repeated on every triangle: lib3mf 1.8 ignores p1..p3 without it
          p = put(p, "\" pid=\"");
          p = detail::put_uint(p, l.group_id);
          p = put(p, "\" p1=\"");
          p = detail::put_uint(p, l.corner_uv[i * 3]);
          p = put(p, "\" p2=\"");
          p = detail::put_uint(p, l.corner_uv[i * 3 + 1]);
          p = put(p, "\" p3=\"");
          p = detail::put_uint(p, l.corner_uv[i * 3 + 2]);
        }
        p = put(p, "\"/>\n");
        break;
      case Kind::text: break;
    }
  }
  return std::size_t(p - start);
}

// the model XML cut into pieces, in document order
std::vector<Piece> model_pieces(const std::vector<ThreeMFLayer>& layers, const std::vector<std::string>& png_names) {
  std::vector<Piece> pieces;
  std::string pending =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<model unit=\"millimeter\" xml:lang=\"en-US\" "
      "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\" "
      "xmlns:m=\"http://schemas.microsoft.com/3dmanufacturing/material/2015/02\">\n"
      "<metadata name=\"Application\">Strata print export</metadata>\n<resources>\n";
  auto elements = [&](Kind kind, std::size_t layer, std::size_t count) {
    for (std::size_t b = 0; b < count; b += elements_per_chunk) {
      Piece piece;
      piece.before.swap(pending);
      piece.kind = kind;
      piece.layer = layer;
      piece.begin = b;
      piece.end = std::min(count, b + elements_per_chunk);
      pieces.push_back(std::move(piece));
    }
  };
  for (std::size_t li = 0; li < layers.size(); ++li) {
    const ThreeMFLayer& l = layers[li];
    const auto id = [](std::size_t v) { return std::to_string(v); };
    if (l.textured) {
      pending += "<m:texture2d id=\"" + id(l.texture_id) + "\" path=\"/3D/Textures/" + xml_attribute(png_names[li]) +
                 "\" contenttype=\"image/png\" tilestyleu=\"wrap\" tilestylev=\"wrap\"/>\n"
                 "<m:texture2dgroup id=\"" + id(l.group_id) + "\" texid=\"" + id(l.texture_id) + "\">\n";
      elements(Kind::tex2coords, li, l.uvs.size() / 2);
      pending += "</m:texture2dgroup>\n";
    }
    if (l.coloured) {
      static const char* digits = "0123456789ABCDEF";
      std::string hex = "#";
      for (uint8_t c : l.colour) hex += {digits[c >> 4], digits[c & 15]};
      pending += "<basematerials id=\"" + id(l.group_id) + "\">\n<base name=\"" + xml_attribute(l.mesh->name) +
                 "\" displaycolor=\"" + hex + "FF\"/>\n</basematerials>\n";
    }
    pending += "<object id=\"" + id(l.object_id) + "\" type=\"model\" name=\"" + xml_attribute(l.mesh->name) + "\"";
    if (l.textured || l.coloured) pending += " pid=\"" + id(l.group_id) + "\" pindex=\"0\"";
    pending += ">\n<mesh>\n<vertices>\n";
    elements(Kind::vertices, li, l.mesh->vertex_count());
    pending += "</vertices>\n<triangles>\n";
    elements(Kind::triangles, li, l.mesh->triangle_count());
    pending += "</triangles>\n</mesh>\n</object>\n";
  }
  pending += "</resources>\n<build>\n";
  for (const ThreeMFLayer& l : layers) pending += "<item objectid=\"" + std::to_string(l.object_id) + "\"/>\n";
  pending += "</build>\n</model>\n";
  Piece last;
  last.before.swap(pending);
  pieces.push_back(std::move(last));
  return pieces;
}

Status read_file(const std::string& path, std::string& out) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) return Status::io("cannot read '" + path + "'");
  const std::streamoff size = f.tellg();
  if (size < 0 || uint64_t(size) > detail::ZipWriter::max_size)
    return Status::io("cannot read '" + path + "': unreadable or larger than 4 GiB");
  out.resize(std::size_t(size));
  f.seekg(0);
  if (size > 0 && !f.read(out.data(), size)) return Status::io("cannot read '" + path + "'");
  return {};
}

}  // namespace

ThreeMFPackage::ThreeMFPackage() = default;
ThreeMFPackage::~ThreeMFPackage() = default;

Status ThreeMFPackage::build_model(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                                   const std::vector<std::string>& png_paths, const std::vector<std::string>& png_names,
                                   int threads, const std::vector<std::array<uint8_t, 3>>* colours) {
  threads = worker_threads(threads);
  path_ = path;
  png_paths_ = png_paths;
  png_names_ = png_names;
  const std::string what = "cannot write 3MF '" + path + "': ";
  std::vector<ThreeMFLayer>& layers = layers_;
  layers.assign(meshes.size(), ThreeMFLayer{});
  for (std::size_t li = 0; li < meshes.size(); ++li) {
    ThreeMFLayer& l = layers[li];
    l.mesh = meshes[li];
    const PrintMesh& m = *l.mesh;
    if (m.tri_vertices.size() % 3 != 0 || m.vertex_count() > 0xFFFFFFFFu)
      return Status::invalid(what + "layer '" + m.name + "' has a malformed mesh");
    for (int32_t v : m.tri_vertices)
      if (v < 0 || std::size_t(v) >= m.vertex_count())
        return Status::invalid(what + "layer '" + m.name + "' has a triangle with a vertex index out of range");
    l.textured = li < png_paths.size() && !png_paths[li].empty();
    if (l.textured && (li >= png_names.size() || png_names[li].empty()))
      return Status::invalid(what + "layer '" + m.name + "' has a texture file but no name for it");
    if (l.textured && m.corner_uvs.size() != m.tri_vertices.size() * 2)
      return Status::invalid(what + "layer '" + m.name + "' has a texture but not one UV per triangle corner");
    if (!l.textured && colours && li < colours->size()) {
      l.coloured = true;
      l.colour = (*colours)[li];
    }
    l.texture_id = li * 3 + 1;
    l.group_id = li * 3 + 2;
    l.object_id = li * 3 + 3;
  }
  // texture coordinates per layer, then the model XML in chunks, each formatted and deflated
  STRATA_TRY(parallel_for("writing the 3MF", layers.size(), threads, [&](std::size_t li, int) {
    if (layers[li].textured) detail::index_corner_uvs(*layers[li].mesh, layers[li].uvs, layers[li].corner_uv);
    if (layers[li].textured && layers[li].uvs.empty()) layers[li].uvs = {0.5f, 0.5f};  // pindex 0 must exist
    return Status{};
  }));
  const std::vector<Piece> pieces = model_pieces(layers, png_names);
  model_.assign(pieces.size(), detail::DeflateChunk{});
  const Status formatted = parallel_for("writing the 3MF", pieces.size(), threads, [&](std::size_t i, int) {
    const std::size_t n = format_piece(pieces[i], layers, xml_buffer);
    return detail::deflate_chunk(xml_buffer.data(), n, i + 1 == pieces.size(), xml_level, model_[i]);
  });
  std::string().swap(xml_buffer);  // this thread's buffer (the helpers' went with them)
  STRATA_TRY(formatted);
  model_rels_ =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n";
  for (std::size_t li = 0; li < layers.size(); ++li)
    if (layers[li].textured)
      model_rels_ += "<Relationship Id=\"tex" + std::to_string(li) + "\" Target=\"/3D/Textures/" +
                     xml_attribute(png_names[li]) + "\" Type=\"" + texture_relationship + "\"/>\n";
  model_rels_ += "</Relationships>\n";
  return {};
}

Status ThreeMFPackage::write(int threads) {
  threads = worker_threads(threads);
  const std::string what = "cannot write 3MF '" + path_ + "': ";
  const std::string content_types =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
      "<Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
      "<Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
      "<Default Extension=\"png\" ContentType=\"image/png\"/>\n"
      "</Types>\n";
  const std::string root_rels =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
      "<Relationship Id=\"rel0\" Target=\"/3D/3dmodel.model\" "
      "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
      "</Relationships>\n";
  std::vector<std::string> pngs(layers_.size());
  STRATA_TRY(parallel_for("writing the 3MF", layers_.size(), threads, [&](std::size_t li, int) {
    return layers_[li].textured ? read_file(png_paths_[li], pngs[li]) : Status{};
  }));
  detail::ZipWriter zip;
  // the zip writer only refuses sizes
  const auto named = [&](const Status& s) { return s.ok() ? s : Status::invalid(what + s.message()); };
  STRATA_TRY(named(zip.add_stored("[Content_Types].xml", content_types.data(), content_types.size())));
  STRATA_TRY(named(zip.add_stored("_rels/.rels", root_rels.data(), root_rels.size())));
  STRATA_TRY(named(zip.add_deflated("3D/3dmodel.model", std::move(model_))));
  STRATA_TRY(named(zip.add_stored("3D/_rels/3dmodel.model.rels", model_rels_.data(), model_rels_.size())));
  for (std::size_t li = 0; li < layers_.size(); ++li)
    if (layers_[li].textured)
      STRATA_TRY(named(zip.add_stored("3D/Textures/" + png_names_[li], pngs[li].data(), pngs[li].size())));
  std::vector<detail::ByteSpan> package;
  STRATA_TRY(named(zip.finish(package)));
  return detail::write_whole_file(path_, package);
}

Status write_3mf_coloured(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                          const std::vector<std::array<uint8_t, 3>>& colours, int threads) {
  if (colours.size() != meshes.size())
    return Status::invalid("cannot write 3MF '" + path + "': one colour per mesh is needed");
  ThreeMFPackage package;
  STRATA_TRY(package.build_model(path, meshes, {}, {}, threads, &colours));
  return package.write(threads);
}

Status write_3mf(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                 const std::vector<std::string>& png_paths, const std::vector<std::string>& png_names,
                 const std::function<Status()>& wait_for_pngs) {
  ThreeMFPackage package;
  STRATA_TRY(package.build_model(path, meshes, png_paths, png_names, 0));
  if (wait_for_pngs) STRATA_TRY(wait_for_pngs());
  return package.write(0);
}

}  // namespace strata
