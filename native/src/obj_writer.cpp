// OBJ + MTL of the whole artifact: one object per layer, its PNG as map_Kd. Numbers are
// written with the shortest text that reads back to the same float (std::to_chars), so a
// reader welds shared vertices exactly as the STL has them.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <vector>

#include "print_files.hpp"
#include "strata/print_export.hpp"

namespace strata {
namespace {

void append_float(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_int(std::string& out, std::size_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// OBJ and MTL names are single tokens
std::string token(const std::string& s) {
  std::string t;
  for (unsigned char c : s) t += (c <= ' ' || c == '#' || c == 0x7F) ? '_' : char(c);
  return t.empty() ? "unnamed" : t;
}

}  // namespace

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
    // one vt per vertex where all its corners agree, extra ones at seams and cuts
    std::vector<uint32_t> first_uv(nv, UINT32_MAX);
    std::vector<float> uvs;
    uvs.reserve(nv * 2);
    std::vector<uint32_t> corner_uv(nt * 3);
    for (std::size_t c = 0; c < nt * 3; ++c) {
      const std::size_t v = std::size_t(m.tri_vertices[c]);
      const float u = m.corner_uvs[c * 2], w = m.corner_uvs[c * 2 + 1];
      uint32_t& f = first_uv[v];
      if (f != UINT32_MAX && uvs[f * 2] == u && uvs[f * 2 + 1] == w) {
        corner_uv[c] = f;
        continue;
      }
      const uint32_t id = uint32_t(uvs.size() / 2);
      uvs.push_back(u);
      uvs.push_back(w);
      if (f == UINT32_MAX) f = id;
      corner_uv[c] = id;
    }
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
          append_int(obj, vertex_base + std::size_t(m.tri_vertices[t * 3 + k]));
          obj += '/';
          append_int(obj, uv_base + corner_uv[t * 3 + k]);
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
