// Strata core: the one-click transparent print export (paper §3.3, ARCHITECTURE.md §5).
//
// For each layer i: clip its world-space mesh against every window shrunk by i * inset
// (clip.hpp), rewrite its base-colour texture (texture_rewrite.hpp), then write into one
// folder: per layer a binary STL and an RGBA PNG, an OBJ+MTL of the whole artifact (one object
// per layer, map_Kd to the PNGs), a 3MF with textures (lib3mf) and report.json. Lengths are
// written in millimetres: scene units * unit_scale_mm (scene.unit_settings.scale_length * 1000).
//
// All or nothing: every file is written under a temporary name in the target folder and all
// are renamed only when every one succeeded; on any failure (a bad input, a full disk, a
// read-only folder, Esc) the temporaries are removed and the folder is left as it was.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "strata/clip.hpp"
#include "strata/edge_check.hpp"
#include "strata/image.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"
#include "strata/texture_rewrite.hpp"

namespace strata {

struct PrintLayerInput {
  std::string name;
  int layer_index = -1;          // 0 = outermost; -1: its position in the list (objects of one layer share it)
  MeshView mesh;                 // world space, scene units; UVs needed when base_color is set
  ImageView base_color;          // empty: the layer gets a generated texture
  SourceEncoding encoding = SourceEncoding::srgb;
  std::string source_description;  // e.g. "JPEG, 8 bits" or "PNG, 16 bits" (for notes), may be empty
  int source_bits = 8;           // bits per channel of the source file (> 8: a note says it was reduced)
  std::array<float, 4> base_color_factor{0.8f, 0.8f, 0.8f, 1.0f};  // linear, used without texture
  std::vector<std::array<float, 4>> material_colors;  // linear, per material (optional, no texture)
  std::vector<std::string> material_names;            // per material index (optional)
};

struct PrintExportOptions {
  std::string directory;          // created if missing (and removed again if the export fails)
  std::string basename = "artifact";  // artifact.obj / .mtl / .3mf
  double inset = 0.0;             // scene units
  double unit_scale_mm = 1000.0;  // millimetres per scene unit
  bool write_stl = true, write_png = true, write_obj = true, write_3mf = true;
  bool require_closed = true;     // refuse layers with open or non-manifold edges
  bool keep_source_alpha = false; // false: every texel outside the windows is written opaque
  int png_compression = 1;        // zlib level 0..9 (1: fast; printers' software reads any)
  int threads = 0;                // 0: hardware concurrency
};

struct LayerReport {
  std::string name;
  std::size_t triangles_in = 0, triangles_out = 0, inside_triangles = 0, split_triangles = 0;
  EdgeCheck before, after;        // welded by position (input in scene units, output in mm)
  std::array<double, 3> bbox_min_mm{0, 0, 0}, bbox_max_mm{0, 0, 0};
  TextureRewriteStats texture;
  int texture_width = 0, texture_height = 0;
  std::vector<std::string> skipped_windows;  // windows that shrank to nothing for this layer
  std::vector<std::string> notes;
  std::string stl_file, png_file;            // final names (no folder), empty when not written
};

struct PrintReport {
  std::string directory;
  std::vector<LayerReport> layers;
  std::vector<std::string> windows;
  std::vector<std::string> files;  // final names written (no folder), report.json last
  double inset = 0.0, unit_scale_mm = 1000.0;
  std::vector<std::string> notes;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> timings;  // seconds per stage and per file task
  bool watertight() const {
    for (const auto& l : layers)
      if (!l.after.watertight()) return false;
    return true;
  }
};

// the whole export. window_matrices: window_count * 16 floats (row-major, cube [-1,1]^3 to
// world), names per window (may be shorter). Progress 0..1; Esc gives Status::cancelled().
Status export_print(const std::vector<PrintLayerInput>& layers, const float* window_matrices,
                    std::size_t window_count, const std::vector<std::string>& window_names,
                    const PrintExportOptions& options, PrintReport& report, Progress* progress = nullptr);

// --- the writers (one file each; used by export_print, exposed for tests)

// a layer ready to write: welded, compact, in millimetres, with its final per-corner UVs
struct PrintMesh {
  std::string name;
  std::vector<float> positions_mm;   // 3 per vertex
  std::vector<int32_t> tri_vertices; // 3 per triangle
  std::vector<float> corner_uvs;     // 6 per triangle
  std::vector<int32_t> tri_materials;
  std::vector<std::string> material_names;  // at least max(tri_materials) + 1
  std::size_t triangle_count() const { return tri_vertices.size() / 3; }
  std::size_t vertex_count() const { return positions_mm.size() / 3; }
};

// binary STL (little endian), facet normals from the positions
Status write_stl(const std::string& path, const PrintMesh& mesh);
// OBJ + MTL: one object per layer, usemtl per material, map_Kd = png_names[layer]
Status write_obj(const std::string& obj_path, const std::string& mtl_path, const std::string& mtl_name,
                 const std::vector<const PrintMesh*>& meshes, const std::vector<std::string>& png_names);
// 3MF (millimetres) with one textured mesh object and build item per layer; png_paths are the
// PNG files to embed, png_names their names inside the package. The PNG files are read after
// the geometry is built and `wait_for_pngs` (may be empty) returned ok, so they may still be
// being written when this starts.
Status write_3mf(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                 const std::vector<std::string>& png_paths, const std::vector<std::string>& png_names,
                 const std::function<Status()>& wait_for_pngs = {});
// 3MF (millimetres) with one untextured mesh object and build item per mesh, each with its sRGB
// colour as a base material (a multi-material printer prints each in its own material)
Status write_3mf_coloured(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                          const std::vector<std::array<uint8_t, 3>>& colours, int threads = 0);
// report.json
std::string report_json(const PrintReport& report);

}  // namespace strata
