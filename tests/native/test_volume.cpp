// CT volumes -> layer meshes: synthetic phantoms (a shell around a core, a hollow with an inclusion)
// written as MetaImage and as TIFF stacks, read back, meshed: layer count, nesting, radii within a
// voxel, closed and outward meshes; corrupt and inconsistent files refused with a message.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>

#include "strata/volume.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double pi = 3.14159265358979323846;

std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "strata_volume_tests" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// a phantom of spheres about the volume's centre: density(r) given in mm, anisotropic voxels
template <class F>
strata::Volume phantom(int n, std::array<double, 3> spacing, F&& density) {
  strata::Volume v;
  v.nx = n;
  v.ny = n + 4;
  v.nz = n - 6;
  v.spacing = spacing;
  v.origin = {10.0, -5.0, 2.0};
  v.values.resize(v.voxel_count());
  for (int z = 0; z < v.nz; ++z)
    for (int y = 0; y < v.ny; ++y)
      for (int x = 0; x < v.nx; ++x) {
        const double dx = (x - (v.nx - 1) / 2.0) * spacing[0], dy = (y - (v.ny - 1) / 2.0) * spacing[1],
                     dz = (z - (v.nz - 1) / 2.0) * spacing[2];
        v.values[x + std::size_t(v.nx) * (y + std::size_t(v.ny) * z)] = float(density(std::sqrt(dx * dx + dy * dy + dz * dz)));
      }
  return v;
}

std::array<double, 3> centre(const strata::Volume& v) {
  return {v.origin[0] + (v.nx - 1) / 2.0 * v.spacing[0], v.origin[1] + (v.ny - 1) / 2.0 * v.spacing[1],
          v.origin[2] + (v.nz - 1) / 2.0 * v.spacing[2]};
}

struct Topology {
  bool closed_and_oriented = true;  // every directed edge once, its reverse once
  std::size_t components = 0;
  double volume = 0;  // signed (positive: outward)
};

Topology topology(const strata::TriMesh& m) {
  Topology t;
  std::map<std::pair<int32_t, int32_t>, int> directed;
  for (std::size_t i = 0; i < m.triangle_count(); ++i)
    for (int c = 0; c < 3; ++c) ++directed[{m.triangles[3 * i + c], m.triangles[3 * i + (c + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) t.closed_and_oriented = false;
  }
  std::vector<int32_t> parent(m.vertex_count());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t i = 0; i < m.triangle_count(); ++i) {
    parent[find(m.triangles[3 * i])] = find(m.triangles[3 * i + 1]);
    parent[find(m.triangles[3 * i + 1])] = find(m.triangles[3 * i + 2]);
  }
  std::vector<bool> used(m.vertex_count(), false);
  for (int32_t v : m.triangles) used[v] = true;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) t.components += used[v] && find(int32_t(v)) == int32_t(v);
  for (std::size_t i = 0; i < m.triangle_count(); ++i) {
    const float* a = &m.positions[3 * std::size_t(m.triangles[3 * i])];
    const float* b = &m.positions[3 * std::size_t(m.triangles[3 * i + 1])];
    const float* c = &m.positions[3 * std::size_t(m.triangles[3 * i + 2])];
    t.volume += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
                 double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
                 double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) / 6.0;
  }
  return t;
}

// distances of the vertices from the phantom's centre
std::pair<double, double> radius_range(const strata::TriMesh& m, std::array<double, 3> c) {
  double lo = 1e30, hi = 0;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const double dx = m.positions[3 * v] - c[0], dy = m.positions[3 * v + 1] - c[1], dz = m.positions[3 * v + 2] - c[2];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  return {lo, hi};
}

void write_tiff_stack(const strata::Volume& v, const std::string& folder) {
  for (int z = 0; z < v.nz; ++z) {
    const std::string path = folder + "/slice_" + std::to_string(z) + ".tif";  // natural order matters past 9
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(v.nx, v.ny, 1, OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(out->open(path, spec));
    std::vector<uint16_t> rows(std::size_t(v.nx) * v.ny);
    for (int row = 0; row < v.ny; ++row)
      for (int x = 0; x < v.nx; ++x) rows[std::size_t(row) * v.nx + x] = uint16_t(v.at(x, v.ny - 1 - row, z));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, rows.data()));
    out->close();
  }
}

const std::array<double, 3> voxel{0.5, 0.5, 0.8};
const double one_voxel = 0.8;  // the largest voxel side, in mm

strata::Volume shell_and_core() {
  // material 1 (1000) out to r = 12 mm, a denser core (3000) out to r = 6 mm
  return phantom(56, voxel, [](double r) { return r <= 6.0 ? 3000.0 : (r <= 12.0 ? 1000.0 : 0.0); });
}

void expect_shell_and_core(const strata::Volume& v, const std::string& form) {
  SCOPED_TRACE(form);
  std::vector<strata::VolumeLayer> layers;
  const strata::Status st = strata::volume_layers(v, {2000.0f, 500.0f}, {}, layers);  // any order in
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(layers.size(), 2u);
  EXPECT_EQ(layers[0].threshold, 500.0f);  // outermost first
  EXPECT_EQ(layers[1].threshold, 2000.0f);
  const double radii[2] = {12.0, 6.0};
  double previous_min = 1e30;
  for (int i = 1; i >= 0; --i) {
    const Topology t = topology(layers[i].mesh);
    EXPECT_TRUE(t.closed_and_oriented) << "layer " << i;
    EXPECT_EQ(t.components, 1u) << "layer " << i;
    const double sphere = 4.0 / 3.0 * pi * radii[i] * radii[i] * radii[i];
    EXPECT_NEAR(t.volume, sphere, 0.12 * sphere) << "layer " << i << " (positive: outward)";
    const auto [lo, hi] = radius_range(layers[i].mesh, centre(v));
    EXPECT_GT(lo, radii[i] - one_voxel) << "layer " << i;
    EXPECT_LT(hi, radii[i] + one_voxel) << "layer " << i;
    if (i == 0) {
      EXPECT_GT(lo, previous_min) << "the core must lie inside the shell";
    }
    previous_min = hi;
  }
}

TEST(VolumeLayers, ShellAndCoreFromMetaImageGiveTwoNestedClosedSpheres) {
  const strata::Volume original = shell_and_core();
  const std::string dir = temp_dir("mhd");
  ASSERT_TRUE(strata::write_metaimage(dir + "/phantom.mhd", original, strata::VoxelType::u16).ok());
  strata::Volume v;
  const strata::Status st = strata::read_volume(dir + "/phantom.mhd", v);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(v.nx, original.nx);
  EXPECT_EQ(v.nz, original.nz);
  EXPECT_DOUBLE_EQ(v.spacing[2], 0.8);
  EXPECT_DOUBLE_EQ(v.origin[0], 10.0);
  EXPECT_EQ(v.values, original.values);
  expect_shell_and_core(v, "MetaImage");
}

TEST(VolumeLayers, ShellAndCoreFromTiffStackGiveTwoNestedClosedSpheres) {
  const strata::Volume original = shell_and_core();
  const std::string dir = temp_dir("tiff");
  write_tiff_stack(original, dir);
  strata::Volume v;
  const strata::Status st = strata::read_volume(dir, v);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(v.nz, original.nz);
  EXPECT_EQ(v.values, original.values);  // 16-bit values as stored, slices in natural order, rows bottom first
  v.spacing = original.spacing;  // TIFF slices carry no voxel size: the caller gives it
  v.origin = original.origin;
  expect_shell_and_core(v, "TIFF stack");
}

TEST(VolumeLayers, MultiPageTiffReadsLikeTheSliceFolder) {
  const strata::Volume original = shell_and_core();
  const std::string path = temp_dir("multipage") + "/stack.tif";
  {
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out && out->supports("multiimage"));
    std::vector<OIIO::ImageSpec> specs(original.nz, OIIO::ImageSpec(original.nx, original.ny, 1, OIIO::TypeDesc::UINT16));
    ASSERT_TRUE(out->open(path, int(specs.size()), specs.data()));
    std::vector<uint16_t> rows(std::size_t(original.nx) * original.ny);
    for (int z = 0; z < original.nz; ++z) {
      if (z > 0) {
        ASSERT_TRUE(out->open(path, specs[z], OIIO::ImageOutput::AppendSubimage));
      }
      for (int row = 0; row < original.ny; ++row)
        for (int x = 0; x < original.nx; ++x)
          rows[std::size_t(row) * original.nx + x] = uint16_t(original.at(x, original.ny - 1 - row, z));
      ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, rows.data()));
    }
    out->close();
  }
  strata::Volume v;
  const strata::Status st = strata::read_volume(path, v);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(v.nz, original.nz);
  EXPECT_EQ(v.values, original.values);
}

TEST(VolumeLayers, HollowWithInclusionGivesThreeShellsInTheOuterLayer) {
  // a hollow ball (material between 8 and 12 mm) with a dense inclusion (r = 3 mm) in the cavity
  const strata::Volume v =
      phantom(56, voxel, [](double r) { return r <= 3.0 ? 3.0 : (r >= 8.0 && r <= 12.0 ? 1.0 : 0.0); });
  std::vector<strata::VolumeLayer> layers;
  ASSERT_TRUE(strata::volume_layers(v, {0.5f, 2.0f}, {}, layers).ok());
  ASSERT_EQ(layers.size(), 2u);
  const Topology outer = topology(layers[0].mesh);
  EXPECT_TRUE(outer.closed_and_oriented);
  EXPECT_EQ(outer.components, 3u);  // outer wall, cavity wall, inclusion
  const double expected = 4.0 / 3.0 * pi * (12.0 * 12 * 12 - 8.0 * 8 * 8 + 3.0 * 3 * 3);
  EXPECT_NEAR(outer.volume, expected, 0.12 * expected);  // the cavity wall faces into the cavity
  const Topology inner = topology(layers[1].mesh);
  EXPECT_TRUE(inner.closed_and_oriented);
  EXPECT_EQ(inner.components, 1u);
  const auto [lo, hi] = radius_range(layers[1].mesh, centre(v));
  EXPECT_GT(lo, 3.0 - one_voxel);
  EXPECT_LT(hi, 3.0 + one_voxel);
}

TEST(VolumeLayers, MaterialTouchingTheBorderIsClosedHalfAVoxelOutside) {
  strata::Volume v;
  v.nx = v.ny = v.nz = 6;
  v.values.assign(v.voxel_count(), 5.0f);
  strata::TriMesh m;
  ASSERT_TRUE(strata::extract_isosurface(v, 1.0f, m).ok());
  const Topology t = topology(m);
  EXPECT_TRUE(t.closed_and_oriented);
  EXPECT_EQ(t.components, 1u);
  // between the samples' hull (5^3) and the padded cells' midpoints (6^3); the edges are chamfered
  // where the cells' diagonals cut them
  EXPECT_GT(t.volume, 5.0 * 5 * 5);
  EXPECT_LE(t.volume, 6.0 * 6 * 6 + 1e-6);
}

TEST(VolumeLayers, SmoothingAndDecimationKeepLayersClosedWithinTheTriangleBudget) {
  const strata::Volume v = shell_and_core();
  strata::LayerOptions options;
  options.smooth_iterations = 5;
  options.max_triangles = 1500;
  std::vector<strata::VolumeLayer> layers;
  ASSERT_TRUE(strata::volume_layers(v, {500.0f, 2000.0f}, options, layers).ok());
  const double radii[2] = {12.0, 6.0};
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(layers[i].mesh.triangle_count(), 1500u);
    EXPECT_GT(layers[i].mesh.triangle_count(), 500u);
    const Topology t = topology(layers[i].mesh);
    EXPECT_TRUE(t.closed_and_oriented) << i;
    EXPECT_EQ(t.components, 1u);
    const auto [lo, hi] = radius_range(layers[i].mesh, centre(v));
    EXPECT_GT(lo, radii[i] - one_voxel) << i;
    EXPECT_LT(hi, radii[i] + one_voxel) << i;
  }
}

// --- bad input

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

TEST(VolumeErrors, TruncatedRawDataIsRefused) {
  const std::string dir = temp_dir("truncated");
  const strata::Volume v = shell_and_core();
  ASSERT_TRUE(strata::write_metaimage(dir + "/p.mhd", v, strata::VoxelType::u16).ok());
  fs::resize_file(dir + "/p.raw", fs::file_size(dir + "/p.raw") / 2);
  strata::Volume back;
  const strata::Status st = strata::read_volume(dir + "/p.mhd", back);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("truncated"), std::string::npos) << st.message();
}

TEST(VolumeErrors, BadHeadersAndAbsurdSizesAreRefused) {
  const std::string dir = temp_dir("headers");
  strata::Volume v;
  write_text(dir + "/huge.mhd", "NDims = 3\nDimSize = 5000 5000 5000\nElementType = MET_UCHAR\nElementDataFile = x.raw\n");
  const strata::Status huge = strata::read_volume(dir + "/huge.mhd", v);
  EXPECT_NE(huge.message().find("M voxels"), std::string::npos) << huge.message();
  write_text(dir + "/type.mhd", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_LONG_LONG\nElementDataFile = x.raw\n");
  EXPECT_NE(strata::read_volume(dir + "/type.mhd", v).message().find("MET_LONG_LONG"), std::string::npos);
  write_text(dir + "/dims.mhd", "NDims = 3\nDimSize = 4 4\nElementType = MET_UCHAR\nElementDataFile = x.raw\n");
  EXPECT_NE(strata::read_volume(dir + "/dims.mhd", v).message().find("DimSize"), std::string::npos);
  write_text(dir + "/nd.mhd", "NDims = 2\nDimSize = 4 4\nElementType = MET_UCHAR\nElementDataFile = x.raw\n");
  EXPECT_NE(strata::read_volume(dir + "/nd.mhd", v).message().find("NDims"), std::string::npos);
  write_text(dir + "/zip.mhd",
             "NDims = 3\nCompressedData = True\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = x.raw\n");
  EXPECT_NE(strata::read_volume(dir + "/zip.mhd", v).message().find("compressed"), std::string::npos);
  EXPECT_NE(strata::read_volume(dir + "/scan.vdb", v).message().find("Blender"), std::string::npos);
  strata::RawLayout layout;
  layout.nx = layout.ny = layout.nz = 16;
  write_text(dir + "/small.raw", std::string(100, '\0'));
  const strata::Status raw = strata::read_raw_volume(dir + "/small.raw", layout, v);
  EXPECT_NE(raw.message().find("truncated"), std::string::npos) << raw.message();
}

TEST(VolumeErrors, InconsistentTiffStackIsRefused) {
  const std::string dir = temp_dir("inconsistent");
  strata::Volume v = shell_and_core();
  write_tiff_stack(v, dir);
  {
    const std::string path = dir + "/slice_7.tif";
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(10, 10, 1, OIIO::TypeDesc::UINT16);
    std::vector<uint16_t> px(100, 0);
    ASSERT_TRUE(out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT16, px.data()));
    out->close();
  }
  strata::Volume back;
  const strata::Status st = strata::read_volume(dir, back);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("inconsistent"), std::string::npos) << st.message();
}

TEST(VolumeErrors, BadThresholdsAreRefused) {
  const strata::Volume v = shell_and_core();
  std::vector<strata::VolumeLayer> layers;
  EXPECT_NE(strata::volume_layers(v, {}, {}, layers).message().find("at least one"), std::string::npos);
  EXPECT_NE(strata::volume_layers(v, {500, 500}, {}, layers).message().find("twice"), std::string::npos);
  EXPECT_NE(strata::volume_layers(v, {500, 9000}, {}, layers).message().find("no voxel reaches"), std::string::npos);
  EXPECT_FALSE(strata::volume_layers(v, {NAN}, {}, layers).ok());
}

}  // namespace
