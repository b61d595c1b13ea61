// OBJ + MTL of the whole artifact: one object per layer, its PNG as map_Kd. Numbers are
// written with the shortest text that reads back to the same float (std::to_chars), so a
// reader welds shared vertices exactly as the STL has them.
#include <algorithm>
#include <cstring>
#include <vector>

#include "print_files.hpp"
#include "strata/print_export.hpp"

namespace strata {
namespace {

using detail::append_float;
using detail::append_uint;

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
  std::string obj, mtl;
  std::size_t reserve = 256;
  for (const PrintMesh* m : meshes) reserve += m->vertex_count() * 40 + m->triangle_count() * 60;
  obj.reserve(reserve);
  obj += "# Strata print export: lengths in millimetres, textures in the MTL (map_Kd, RGBA PNG)\n";
  obj += "mtllib " + mtl_name + "\n";
  mtl += "# Strata print export: one material per layer material; transparent texels are (255,255,255,0)\n";
  std::size_t vertex_base = 1, uv_base = 1;
  for (std::size_t li = 0; li < meshes.size(); ++li) {
    const PrintMesh& m = *meshes[li];
    const std::size_t nv = m.vertex_count(), nt = m.triangle_count();
    obj += "o " + token(m.name) + "\n";
    for (std::size_t v = 0; v < nv; ++v) {
      obj += "v ";
      append_float(obj, m.positions_mm[v * 3]);
      obj += ' ';
      append_float(obj, m.positions_mm[v * 3 + 1]);
      obj += ' ';
      append_float(obj, m.positions_mm[v * 3 + 2]);
      obj += '\n';
    }
    // one vt per distinct (vertex, uv): extra ones only at seams and cuts
    std::vector<float> uvs;
    std::vector<uint32_t> corner_uv;
    detail::index_corner_uvs(m, uvs, corner_uv);
    for (std::size_t i = 0; i < uvs.size() / 2; ++i) {
      obj += "vt ";
      append_float(obj, uvs[i * 2]);
      obj += ' ';
      append_float(obj, uvs[i * 2 + 1]);
      obj += '\n';
    }
    int32_t max_material = 0;
    for (int32_t mat : m.tri_materials) max_material = std::max(max_material, mat);
    for (int32_t mat = 0; mat <= max_material; ++mat) {
      const std::string name = token(m.name) + "." +
                               token(std::size_t(mat) < m.material_names.size() ? m.material_names[std::size_t(mat)]
                                                                                : "material" + std::to_string(mat));
      bool used = false;
      for (std::size_t t = 0; t < nt; ++t) {
        if (m.tri_materials[t] != mat) continue;
        if (!used) {
          obj += "usemtl " + name + "\n";
          used = true;
        }
        obj += 'f';
        for (int k = 0; k < 3; ++k) {
          obj += ' ';
          append_uint(obj, vertex_base + std::size_t(m.tri_vertices[t * 3 + k]));
          obj += '/';
          append_uint(obj, uv_base + corner_uv[t * 3 + k]);
        }
        obj += '\n';
      }
      if (!used) continue;
      mtl += "\nnewmtl " + name + "\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd " +
             (li < png_names.size() ? png_names[li] : std::string()) + "\n";
    }
    vertex_base += nv;
    uv_base += uvs.size() / 2;
  }
  STRATA_TRY(detail::write_whole_file(obj_path, obj.data(), obj.size()));
  return detail::write_whole_file(mtl_path, mtl.data(), mtl.size());
}

}  // namespace strata
