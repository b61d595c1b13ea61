// OBJ + MTL of the whole artifact: one object per layer, its PNG as map_Kd. Numbers are
// written with the shortest text that reads back to the same float (std::to_chars), so a
// reader welds shared vertices exactly as the STL has them.
#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include "print_files.hpp"
#include "strata/print_export.hpp"

namespace strata {
namespace {

// OBJ and MTL names are single tokens
std::string token(const std::string& s) {
  std::string t;
  for (unsigned char c : s) t += (c <= ' ' || c == '#' || c == 0x7F) ? '_' : char(c);
  return t.empty() ? "unnamed" : t;
}

}  // namespace

namespace detail {

void index_corner_uvs(const PrintMesh& mesh, std::vector<float>& uvs, std::vector<uint32_t>& corner_uv) {
  const std::size_t nv = mesh.vertex_count(), corners = mesh.tri_vertices.size();
  // coordinate v is vertex v's first uv (so most corners have p == v, which deflates well);
  // a vertex's other uvs (seams, cuts) follow from nv on, chained per vertex (head -> next)
  std::vector<uint32_t> head(nv, UINT32_MAX), next(nv, UINT32_MAX);
  uvs.assign(nv * 2, 0.0f);
  corner_uv.resize(corners);
  for (std::size_t c = 0; c < corners; ++c) {
    const std::size_t v = std::size_t(mesh.tri_vertices[c]);
    const float u = mesh.corner_uvs[c * 2], w = mesh.corner_uvs[c * 2 + 1];
    uint32_t id = head[v];
    while (id != UINT32_MAX && !(uvs[id * 2] == u && uvs[id * 2 + 1] == w)) id = next[id];
    if (id == UINT32_MAX) {
      id = head[v] == UINT32_MAX ? uint32_t(v) : uint32_t(next.size());
      if (id != v) {
        next.push_back(head[v]);
        uvs.push_back(u);
        uvs.push_back(w);
      } else {
        uvs[v * 2] = u;
        uvs[v * 2 + 1] = w;
      }
      head[v] = id;
    }
    corner_uv[c] = id;
  }
}

}  // namespace detail

Status write_obj(const std::string& obj_path, const std::string& mtl_path, const std::string& mtl_name,
                 const std::vector<const PrintMesh*>& meshes, const std::vector<std::string>& png_names) {
  using detail::put_float;
  using detail::put_uint;
  const std::string header = "# Strata print export: lengths in millimetres, textures in the MTL (map_Kd, RGBA PNG)\n"
                             "mtllib " + mtl_name + "\n";
  std::string mtl = "# Strata print export: one material per layer material; transparent texels are (255,255,255,0)\n";
  // each layer's text goes into one block sized for the longest numbers (written straight
  // through a pointer: appending to a string piece by piece costs twice the time)
  std::vector<std::unique_ptr<char[]>> blocks;
  std::vector<detail::ByteSpan> pieces{{header.data(), header.size()}};
  std::size_t vertex_base = 1, uv_base = 1;
  for (std::size_t li = 0; li < meshes.size(); ++li) {
    const PrintMesh& m = *meshes[li];
    const std::size_t nv = m.vertex_count(), nt = m.triangle_count();
    // one vt per distinct (vertex, uv): extra ones only at seams and cuts
    std::vector<float> uvs;
    std::vector<uint32_t> corner_uv;
    detail::index_corner_uvs(m, uvs, corner_uv);
    int32_t max_material = 0;
    for (int32_t mat : m.tri_materials) max_material = std::max(max_material, mat);
    std::vector<std::string> names;
    std::size_t names_size = 0;
    for (int32_t mat = 0; mat <= max_material; ++mat) {
      names.push_back(token(m.name) + "." +
                      token(std::size_t(mat) < m.material_names.size() ? m.material_names[std::size_t(mat)]
                                                                       : "material" + std::to_string(mat)));
      names_size += names.back().size() + 8;
    }
    const std::size_t bound = m.name.size() + 4 + nv * (4 + 3 * detail::max_float_chars) +
                              uvs.size() / 2 * (4 + 2 * detail::max_float_chars) +
                              nt * (3 + 3 * (3 + 2 * detail::max_uint_chars)) + names_size;
    blocks.emplace_back(new char[bound]);
    char* const start = blocks.back().get();
    char* p = start;
    const std::string object = "o " + token(m.name) + "\n";
    p = std::copy(object.begin(), object.end(), p);
    for (std::size_t v = 0; v < nv; ++v) {
      *p++ = 'v';
      for (int a = 0; a < 3; ++a) {
        *p++ = ' ';
        p = put_float(p, m.positions_mm[v * 3 + std::size_t(a)]);
      }
      *p++ = '\n';
    }
    for (std::size_t i = 0; i < uvs.size() / 2; ++i) {
      *p++ = 'v';
      *p++ = 't';
      for (int a = 0; a < 2; ++a) {
        *p++ = ' ';
        p = put_float(p, uvs[i * 2 + std::size_t(a)]);
      }
      *p++ = '\n';
    }
    for (int32_t mat = 0; mat <= max_material; ++mat) {
      bool used = false;
      for (std::size_t t = 0; t < nt; ++t) {
        if (m.tri_materials[t] != mat) continue;
        if (!used) {
          const std::string use = "usemtl " + names[std::size_t(mat)] + "\n";
          p = std::copy(use.begin(), use.end(), p);
          used = true;
        }
        *p++ = 'f';
        for (int k = 0; k < 3; ++k) {
          *p++ = ' ';
          p = put_uint(p, vertex_base + std::size_t(m.tri_vertices[t * 3 + std::size_t(k)]));
          *p++ = '/';
          p = put_uint(p, uv_base + corner_uv[t * 3 + std::size_t(k)]);
        }
        *p++ = '\n';
      }
      if (!used) continue;
      mtl += "\nnewmtl " + names[std::size_t(mat)] + "\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd " +
             (li < png_names.size() ? png_names[li] : std::string()) + "\n";
    }
    pieces.push_back({start, std::size_t(p - start)});
    vertex_base += nv;
    uv_base += uvs.size() / 2;
  }
  STRATA_TRY(detail::write_whole_file(obj_path, pieces));
  return detail::write_whole_file(mtl_path, mtl.data(), mtl.size());
}

}  // namespace strata
