// Regression tests for the inputs that crashed, hung or silently corrupted output (found by the
// fuzz targets in tests/fuzz/ and the bad-input matrix; docs/hardening.md lists each finding).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "strata/volume.hpp"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "strata_regression_test";
  fs::create_directories(dir);
  return dir / name;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// finding: libjpeg fills a truncated JPEG with grey and OpenImageIO reports success, so a cut-off
// texture was read as a silently wrong image. It must be refused naming the file.
TEST(Regressions, TruncatedJpegIsRefusedNotReadAsGrey) {
  strata::ImageRGBA8 image;
  image.width = image.height = 64;
  image.pixels.resize(image.pixel_count_bytes());
  uint32_t state = 12345;
  for (auto& b : image.pixels) b = static_cast<uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
  const fs::path whole = scratch("noise.jpg"), cut = scratch("noise cut.jpg");
  ASSERT_TRUE(strata::write_image_rgba8(whole.string(), image, "jpg").ok());
  strata::ImageFile file;
  ASSERT_TRUE(strata::read_image(whole.string(), file).ok()) << "the whole file stays readable";
  const std::string bytes = read_bytes(whole);
  write_bytes(cut, bytes.substr(0, bytes.size() / 2));
  const strata::Status status = strata::read_image(cut.string(), file);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.code(), strata::StatusCode::io_error);
  EXPECT_NE(status.message().find("noise cut.jpg"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("truncated or corrupt"), std::string::npos) << status.message();
}

// finding: a MetaImage header with a HeaderSize that is not a number threw std::invalid_argument
// out of read_metaimage (std::stoul); one beyond 2^64 threw std::out_of_range
TEST(Regressions, MetaImageWithNonNumericHeaderSizeIsAnErrorNotAnException) {
  const fs::path raw = scratch("ct.raw");
  write_bytes(raw, std::string(8, '\0'));
  for (const char* header_size : {"lots", "99999999999999999999999", "-5", "12 bytes"}) {
    const fs::path mhd = scratch("ct.mhd");
    write_bytes(mhd, std::string("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nHeaderSize = ") + header_size +
                         "\nElementDataFile = ct.raw\n");
    strata::Volume volume;
    strata::Status status;
    EXPECT_NO_THROW(status = strata::read_metaimage(mhd.string(), volume)) << header_size;
    EXPECT_FALSE(status.ok()) << header_size;
    EXPECT_NE(status.message().find("HeaderSize"), std::string::npos) << status.message();
  }
}

}  // namespace

#include "strata/render.hpp"

namespace {

// finding (fuzz_render, UBSan): the A-buffer path sorted the fragment list of every pixel, and a
// tile without any fragment has a null list, so `begin + 1` was pointer arithmetic on null
// (undefined behaviour; the sanitizer build aborts). Every empty tile of an A-buffer render hit it.
TEST(Regressions, AbufferRenderOfTilesWithoutFragmentsIsTransparent) {
  const float positions[] = {100, 100, 0, 101, 100, 0, 100, 101, 0};  // far outside the view
  const int32_t triangles[] = {0, 1, 2};
  for (int with_triangle = 0; with_triangle < 2; ++with_triangle) {
    strata::LayerView layer;
    layer.mesh.positions = positions;
    layer.mesh.vertex_count = 3;
    layer.mesh.tri_vertices = triangles;
    layer.mesh.triangle_count = with_triangle ? 1 : 0;
    strata::RenderSettings settings;
    settings.width = 37;
    settings.height = 19;
    settings.path = strata::RenderPath::abuffer;
    settings.threads = 1;
    strata::RenderResult out;
    ASSERT_TRUE(strata::render({layer}, settings, out).ok());
    ASSERT_EQ(out.rgba.size(), std::size_t(37) * 19 * 4);
    for (std::size_t i = 3; i < out.rgba.size(); i += 4) ASSERT_EQ(out.rgba[i], 0.0f) << "pixel " << i / 4;
  }
}

}  // namespace

#include "strata/viewport_mesh.hpp"

namespace {

// finding (fuzz_mesh_check, UBSan): the layer view's buffers (then expand_corners) with material_count 0 took the largest
// tri_materials value + 1 as the slot count: 2^31 - 1 overflowed int, and a value just below it
// allocated a counter per slot (8 GiB) for a one-triangle mesh. Slot counts above Blender's
// 32767 are now refused by name.
// a mesh view over the caller's arrays
strata::MeshView mesh_of(const float* positions, std::size_t vertices, const int32_t* triangles, std::size_t count,
                         const int32_t* materials) {
  strata::MeshView mesh;
  mesh.positions = positions;
  mesh.vertex_count = vertices;
  mesh.tri_vertices = triangles;
  mesh.triangle_count = count;
  mesh.tri_materials = materials;
  return mesh;
}

TEST(Regressions, ViewportCornersRefuseMaterialIndicesNear2To31) {
  const float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t triangles[] = {0, 1, 2};
  for (const int32_t index : {INT32_MAX, INT32_MAX - 1, 40000}) {
    const int32_t materials[] = {index};
    const strata::MeshView mesh = mesh_of(positions, 3, triangles, 1, materials);
    strata::ViewportMesh out;
    const strata::Status status = strata::build_viewport_mesh(mesh, false, out);
    ASSERT_FALSE(status.ok()) << index;
    EXPECT_NE(status.message().find("material slots"), std::string::npos) << status.message();
  }
  strata::MeshView mesh = mesh_of(positions, 3, triangles, 1, nullptr);
  mesh.material_count = INT32_MAX;  // declared slots, no indices: same limit
  strata::ViewportMesh out;
  EXPECT_FALSE(strata::build_viewport_mesh(mesh, false, out).ok());
  const int32_t last_slot[] = {32766};  // the largest index Blender can have is accepted
  mesh.material_count = 0;
  mesh.tri_materials = last_slot;
  ASSERT_TRUE(strata::build_viewport_mesh(mesh, false, out).ok());
  EXPECT_EQ(out.material_count.size(), 32767u);
}

}  // namespace

namespace {

// finding (fuzz_render, UBSan): a camera with finite but huge entries (3e38) makes the combined
// matrix overflow to inf, and inf * 0 gives NaN clip coordinates; the rasterizer converted NaN
// to int (undefined) and would have sorted NaN depths (an invalid ordering for std::sort).
// Such vertices are now dropped: the render succeeds with displayable pixels only.
TEST(Regressions, RenderWithAnOverflowingCameraGivesFinitePixels) {
  const float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5f, 0.5f, 0.5f};
  const int32_t triangles[] = {0, 1, 2, 0, 1, 3, 1, 2, 3, 0, 2, 3};
  for (int path = 0; path < 2; ++path) {
    strata::LayerView layer;
    layer.mesh.positions = positions;
    layer.mesh.vertex_count = 4;
    layer.mesh.tri_vertices = triangles;
    layer.mesh.triangle_count = 4;
    strata::RenderSettings settings;
    settings.width = settings.height = 16;
    settings.threads = 1;
    settings.path = path ? strata::RenderPath::abuffer : strata::RenderPath::per_layer;
    settings.view[0] = 3e38f;
    settings.view[11] = -3.0f;
    const float projection[16] = {3e38f, 0, 0, 0, 0, 1.5f, 0, 0, 0, 0, -1.02f, -0.2f, 0, 0, -1, 0};
    std::copy(projection, projection + 16, settings.projection);
    strata::RenderResult out;
    ASSERT_TRUE(strata::render({layer}, settings, out).ok());
    for (float v : out.rgba) ASSERT_TRUE(v >= 0.0f && v <= 1.0f) << v;
  }
}

}  // namespace

#include "strata/rti.hpp"

namespace {

// finding (fuzz_rti_bake, UBSan): rti_bake converted texel and RTI-pixel coordinates to int
// before clamping them, so finite UVs far outside [0, 1] (1e9) or a camera projecting a vertex
// to 8e18 were undefined conversions; NaN vertices reached the same code. Coordinates are now
// clamped first and non-finite vertices are refused by name.
TEST(Regressions, RtiBakeWithHugeUvsAndNanVerticesIsSafe) {
  strata::Rti rti;
  rti.width = rti.height = 2;
  rti.coefficients.assign(4 * 6, 0.5f);
  rti.rgb.assign(4 * 3, 0.5f);
  const float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t triangles[] = {0, 1, 2};
  const float uvs[] = {-1e9f, -1e9f, 1e9f, 0.0f, 0.0f, 1e9f};
  strata::MeshView mesh;
  mesh.positions = positions;
  mesh.vertex_count = 3;
  mesh.tri_vertices = triangles;
  mesh.triangle_count = 1;
  mesh.loop_uvs = uvs;
  mesh.loop_count = 3;
  strata::RtiBakeOptions options;
  options.width = options.height = 8;
  strata::RtiBakeResult out;
  ASSERT_TRUE(strata::rti_bake(rti, mesh, options, out).ok());
  EXPECT_EQ(out.normal_rgba.size(), std::size_t(8 * 8 * 4));

  const float nan_positions[] = {std::nanf(""), 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.positions = nan_positions;
  const strata::Status status = strata::rti_bake(rti, mesh, options, out);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("non-finite"), std::string::npos) << status.message();
}

// finding (fuzz_print_export, a timeout and out of memory): a material index near 2^31 made the
// OBJ writer build one material name per index up to it, billions of strings. MeshView::validate
// (every entry point's mesh check) now refuses indices beyond Blender's 32767 slots, by name.
TEST(Regressions, AMaterialIndexBeyondBlendersSlotsIsRefusedBeforeTheExportWrites) {
  const float positions[] = {0, 0, 0, 0.01f, 0, 0, 0, 0.01f, 0, 0, 0, 0.01f};
  const int32_t triangles[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  const fs::path folder = scratch("material index export");
  fs::remove_all(folder);
  for (const int32_t index : {INT32_MAX, 32767}) {
    const int32_t materials[] = {0, 0, index, 0};
    strata::PrintLayerInput in;
    in.name = "Shell";
    in.mesh = mesh_of(positions, 4, triangles, 4, materials);
    const strata::Status checked = in.mesh.validate("layer 'Shell'");
    ASSERT_FALSE(checked.ok()) << index;
    EXPECT_NE(checked.message().find("beyond Blender's 32767 material slots"), std::string::npos) << checked.message();
    strata::PrintExportOptions options;
    options.directory = folder.string();
    strata::PrintReport report;
    const strata::Status exported = strata::export_print({in}, nullptr, 0, {}, options, report);
    ASSERT_FALSE(exported.ok());
    EXPECT_NE(exported.message().find("material index"), std::string::npos) << exported.message();
    EXPECT_FALSE(fs::exists(folder)) << "a refused export leaves no folder";
  }
  const int32_t last_slot[] = {0, 0, 32766, 0};  // the largest index Blender can have is accepted
  EXPECT_TRUE(mesh_of(positions, 4, triangles, 4, last_slot).validate("layer").ok());
}

}  // namespace
