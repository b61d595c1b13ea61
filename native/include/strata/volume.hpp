// Strata core: CT / X-ray volumes -> inner material layers.
//
// A volume is a grid of densities; each density threshold of a material becomes one closed layer
// mesh: the boundary of {value >= threshold}. Thresholds are sorted ascending, so the layers come
// out outermost first (the lowest threshold encloses the most), which is the layer order Strata
// uses everywhere (index 0 outermost).
//
// Readers:
//   read_tiff_stack  a folder of TIFF slices (sorted by name, numbers compared as numbers) or one
//                    multi-page TIFF, through OpenImageIO; the first channel, values as stored
//                    (a 16-bit slice gives 0..65535, not 0..1)
//   read_metaimage   MetaImage .mhd (header + raw data file) or .mha (header + data in one file),
//                    the usual "raw + dimensions" form of CT exports
//   read_raw_volume  a headerless raw file with the layout given by the caller
//   read_volume      by extension / folder
// Sizes are checked against the files and max_volume_voxels before anything is allocated.
//
// Conventions: values[x + nx * (y + ny * z)], x fastest. For TIFF slices x is the column and y
// counts rows from the bottom of the image (like Blender's images); z is the slice number.
// A voxel (i, j, k) sits at origin + (i * sx, j * sy, k * sz) in `unit`s.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/limits.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

struct Volume {
  int nx = 0, ny = 0, nz = 0;
  std::array<double, 3> spacing{1.0, 1.0, 1.0};  // voxel size along x, y, z
  std::array<double, 3> origin{0.0, 0.0, 0.0};   // position of voxel (0, 0, 0)
  std::string unit = "mm";                        // what spacing and origin are measured in
  std::vector<float> values;                      // nx * ny * nz

  std::size_t voxel_count() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  float at(int x, int y, int z) const {
    return values[static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * (y + static_cast<std::size_t>(ny) * z)];
  }
};


enum class VoxelType { u8, i8, u16, i16, u32, i32, f32, f64 };

struct RawLayout {
  int nx = 0, ny = 0, nz = 0;
  VoxelType type = VoxelType::u16;
  bool big_endian = false;
  std::size_t header_bytes = 0;  // bytes to skip at the start of the file
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
};

Status read_tiff_stack(const std::string& folder_or_file, Volume& out, Progress* progress = nullptr);
Status read_metaimage(const std::string& path, Volume& out, Progress* progress = nullptr);
Status read_raw_volume(const std::string& path, const RawLayout& layout, Volume& out, Progress* progress = nullptr);
// .mhd/.mha -> read_metaimage, .tif/.tiff or a folder -> read_tiff_stack
Status read_volume(const std::string& path, Volume& out, Progress* progress = nullptr);

// the MetaImage writer the tests use (and a way to hand a volume to other tools)
Status write_metaimage(const std::string& mhd_path, const Volume& volume, VoxelType type = VoxelType::f32);

// an indexed triangle mesh, counter-clockwise seen from outside
struct TriMesh {
  std::vector<float> positions;    // 3 per vertex
  std::vector<int32_t> triangles;  // 3 per triangle
  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return triangles.size() / 3; }
};

// The boundary of {value >= threshold}, by marching tetrahedra on the Freudenthal (Kuhn)
// decomposition of every cell into 6 tetrahedra that share the cell's main diagonal. Neighbouring
// cells split their common faces the same way and every crossing vertex is shared through its grid
// edge, so the surface is closed and manifold; each triangle faces away from the denser side
// (outward). The grid is padded by one empty voxel, so regions touching the volume's border are
// closed too (half a voxel outside it).
Status extract_isosurface(const Volume& volume, float threshold, TriMesh& out, Progress* progress = nullptr);

// Taubin's lambda|mu smoothing (no shrinkage): `iterations` pairs of passes
Status smooth_taubin(TriMesh& mesh, int iterations, float lambda = 0.5f, float mu = -0.53f);

// edge-collapse decimation to at most `max_triangles` (CGAL Surface_mesh_simplification, shortest
// edge first, midpoint placement); closed manifold meshes stay closed and manifold
Status decimate(TriMesh& mesh, std::size_t max_triangles, Progress* progress = nullptr);

struct LayerOptions {
  int smooth_iterations = 0;     // Taubin iterations per layer (0 = none)
  std::size_t max_triangles = 0;  // per layer; 0 = no decimation
};

struct VolumeLayer {
  float threshold = 0;
  TriMesh mesh;
};

// one layer per threshold, outermost (lowest threshold) first; thresholds must be finite and distinct
Status volume_layers(const Volume& volume, const std::vector<float>& thresholds, const LayerOptions& options,
                     std::vector<VolumeLayer>& out, Progress* progress = nullptr);

}  // namespace strata
