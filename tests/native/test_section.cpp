// The section plane's cut: exact loops, their lengths and areas, the bands, the bad-input cases
// and the all-or-nothing SVG + JSON export.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "strata/section.hpp"
#include "test_clip_fixtures.hpp"

namespace {

constexpr double pi = 3.14159265358979323846;

std::array<float, 16> identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

// rotation by `angle` about X, then a move to `t`
std::array<float, 16> tilted(double angle, std::array<float, 3> t = {0, 0, 0}) {
  const float c = float(std::cos(angle)), s = float(std::sin(angle));
  return {1, 0, 0, t[0], 0, c, -s, t[1], 0, s, c, t[2], 0, 0, 0, 1};
}

strata::SectionPlane plane_of(const std::array<float, 16>& m) {
  strata::SectionPlane p;
  EXPECT_TRUE(strata::make_section_plane(m.data(), "section", p).ok());
  return p;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string temp_folder(const char* name) {
  const std::string dir = ::testing::TempDir() + "strata_section_" + name + "_" + std::to_string(::getpid());
  std::system(("rm -rf '" + dir + "'").c_str());
  return dir;
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

struct Spheres {
  std::vector<fixtures::Mesh> meshes;
  std::vector<strata::SectionInput> inputs;
  explicit Spheres(int rings) {
    const float radii[3] = {1.0f, 0.8f, 0.6f};
    for (float r : radii) {
      meshes.push_back(fixtures::uv_sphere(256, rings, r));
      // cos(pi / 2) is 6e-17, not 0: put an equator ring (even ring counts) exactly on z = 0
      std::vector<float>& p = meshes.back().positions;
      for (std::size_t i = 2; i < p.size(); i += 3)
        if (std::fabs(p[i]) < 1e-9f) p[i] = 0.0f;
    }
    const char* names[3] = {"Glaze", "Coating", "Core"};
    for (int i = 0; i < 3; ++i) {
      strata::SectionInput in;
      in.name = names[i];
      in.layer_index = i;
      in.mesh = meshes[std::size_t(i)].view();
      in.tint = {float(i == 0), float(i == 1), float(i == 2)};
      inputs.push_back(in);
    }
  }
};

}  // namespace

// the test: radii 1.0, 0.8, 0.6 mm at 256 segments cut at z = 0: exactly 3 loops,
// perimeters 2 pi r and areas pi r^2 within 0.2 %, the bands the rings between them
TEST(Section, NestedSpheresThroughTheCentreGiveThreeCircles) {
  for (int rings : {128, 127}) {  // an equator ring on the plane, and none
    Spheres s(rings);
    strata::SectionResult result;
    ASSERT_TRUE(strata::compute_section(s.inputs, plane_of(identity()), 1.0, result).ok());
    ASSERT_EQ(result.layers.size(), 3u);
    std::size_t loops = 0;
    const double radii[3] = {1.0, 0.8, 0.6};
    for (int i = 0; i < 3; ++i) {
      const strata::SectionLayer& l = result.layers[std::size_t(i)];
      loops += l.cut.loops.size();
      ASSERT_EQ(l.cut.loops.size(), 1u) << "rings " << rings << ", layer " << i;
      const strata::SectionLoop& loop = l.cut.loops[0];
      EXPECT_TRUE(loop.closed);
      // through the equator's vertices: one point each; else two per quad (its edge and diagonal)
      EXPECT_EQ(loop.point_count(), rings == 128 ? 256u : 512u);
      const double r = radii[i];
      EXPECT_NEAR(loop.length_mm, 2 * pi * r, 0.002 * 2 * pi * r) << "rings " << rings;
      EXPECT_NEAR(loop.area_mm2, pi * r * r, 0.002 * pi * r * r) << "counter-clockwise seen from +Z";
      const double inner = i < 2 ? radii[i + 1] : 0.0;
      EXPECT_NEAR(l.band_area_mm2, pi * (r * r - inner * inner), 0.002 * pi * r * r);
      for (std::size_t p = 0; p < loop.point_count(); ++p) {
        const double x = loop.points_mm[p * 2], y = loop.points_mm[p * 2 + 1];
        EXPECT_NEAR(std::hypot(x, y), r, rings == 128 ? 1e-6 * r : 1e-3 * r);
      }
    }
    EXPECT_EQ(loops, 3u);
    EXPECT_FALSE(result.empty());
  }
}

TEST(Section, PlaneCoordinatesAreMillimetresInTheEmptysAxes) {
  Spheres s(127);
  strata::SectionResult result;
  // metres as scene units: 1 unit = 1000 mm; the plane moved up by 0.5 and turned upside down
  // (its +Z now points down, so the upper half is kept): still a counter-clockwise outline
  const auto m = tilted(pi, {0, 0, 0.5f});
  ASSERT_TRUE(strata::compute_section(s.inputs, plane_of(m), 1000.0, result).ok());
  const strata::SectionLoop& loop = result.layers[0].cut.loops.at(0);
  const double r = std::sqrt(1.0 - 0.25) * 1000.0;
  EXPECT_NEAR(loop.length_mm, 2 * pi * r, 0.002 * 2 * pi * r);
  EXPECT_NEAR(loop.area_mm2, pi * r * r, 0.002 * pi * r * r);
  EXPECT_NEAR(result.layers[2].band_area_mm2, pi * (0.36 - 0.25) * 1e6, 0.01 * pi * 0.11 * 1e6);
}

// a cut through vertices and along edges: the same loop whichever triangles meet there, and the
// crossings bit-identical when the mesh is an unwelded triangle soup
TEST(Section, CutsThroughVerticesAndEdgesAreConsistent) {
  const fixtures::Mesh cube = fixtures::grid_cube(4, -1.0f, 1.0f);  // grid vertices at z = 0
  strata::SectionCut cut;
  ASSERT_TRUE(strata::section_mesh(cube.view(), plane_of(identity()), 1.0, cut).ok());
  ASSERT_EQ(cut.loops.size(), 1u);
  EXPECT_TRUE(cut.loops[0].closed);
  EXPECT_EQ(cut.loops[0].point_count(), 16u);  // the 16 grid vertices of the square's outline
  EXPECT_NEAR(cut.loops[0].area_mm2, 4.0, 1e-12);
  EXPECT_NEAR(cut.loops[0].length_mm, 8.0, 1e-12);

  // the same cube as a soup (3 vertices per triangle), cut by a tilted plane
  fixtures::Mesh soup;
  for (std::size_t t = 0; t < cube.tris.size(); ++t) {
    const float* p = &cube.positions[std::size_t(cube.tris[t]) * 3];
    soup.positions.insert(soup.positions.end(), p, p + 3);
    soup.tris.push_back(int32_t(t));
  }
  const auto m = tilted(0.3, {0.1f, 0.2f, 0.05f});
  strata::SectionCut a, b;
  ASSERT_TRUE(strata::section_mesh(cube.view(), plane_of(m), 1.0, a).ok());
  ASSERT_TRUE(strata::section_mesh(soup.view(), plane_of(m), 1.0, b).ok());
  ASSERT_EQ(a.loops.size(), 1u);
  ASSERT_EQ(b.loops.size(), 1u);
  EXPECT_TRUE(b.loops[0].closed) << "a soup is joined by position";
  EXPECT_EQ(a.loops[0].points, b.loops[0].points);
}

TEST(Section, APlaneThroughAFaceTracesItsOutline) {
  const fixtures::Mesh cube = fixtures::grid_cube(2, -1.0f, 1.0f);
  strata::SectionCut top, bottom;
  // the top face lies in the plane: it counts as removed, the side walls' crossings outline it
  ASSERT_TRUE(strata::section_mesh(cube.view(), plane_of(tilted(0, {0, 0, 1})), 1.0, top).ok());
  EXPECT_EQ(top.in_plane_triangles, 8u);
  ASSERT_EQ(top.loops.size(), 1u);
  EXPECT_NEAR(top.loops[0].area_mm2, 4.0, 1e-12);
  // the bottom face in the plane, the cube above it: all removed, nothing is cut
  ASSERT_TRUE(strata::section_mesh(cube.view(), plane_of(tilted(0, {0, 0, -1})), 1.0, bottom).ok());
  EXPECT_EQ(bottom.in_plane_triangles, 8u);
  EXPECT_TRUE(bottom.loops.empty());
}

TEST(Section, APlaneThatMissesGivesAnEmptyResultAndANote) {
  Spheres s(64);
  strata::SectionResult result;
  ASSERT_TRUE(strata::compute_section(s.inputs, plane_of(tilted(0, {0, 0, 2})), 1.0, result).ok());
  EXPECT_TRUE(result.empty());
  ASSERT_FALSE(result.notes.empty());
  EXPECT_NE(result.notes[0].find("does not cut"), std::string::npos);
  for (const auto& l : result.layers) EXPECT_EQ(l.band_area_mm2, 0.0);
}

TEST(Section, AnOpenLayerGivesAnOpenPolylineWithoutArea) {
  fixtures::Mesh sphere = fixtures::uv_sphere(32, 15, 1.0f);
  // remove the triangles of one segment's column: a slit from pole to pole
  fixtures::Mesh open = sphere;
  open.tris.clear();
  const std::size_t per_segment = sphere.tris.size() / 3 / 32;
  for (std::size_t t = 0; t < sphere.tris.size() / 3; ++t)
    if (t / per_segment != 0)
      open.tris.insert(open.tris.end(), &sphere.tris[t * 3], &sphere.tris[t * 3] + 3);
  std::vector<strata::SectionInput> inputs(1);
  inputs[0].name = "Torn";
  inputs[0].mesh = open.view();
  inputs[0].mesh.tri_materials = nullptr;
  inputs[0].mesh.loop_uvs = nullptr;
  inputs[0].mesh.loop_normals = nullptr;
  inputs[0].mesh.loop_count = open.tris.size();
  strata::SectionResult result;
  ASSERT_TRUE(strata::compute_section(inputs, plane_of(identity()), 1.0, result).ok());
  const strata::SectionLayer& l = result.layers[0];
  ASSERT_EQ(l.cut.loops.size(), 1u);
  EXPECT_FALSE(l.cut.loops[0].closed);
  EXPECT_EQ(l.enclosed_area_mm2, 0.0);
  EXPECT_GT(l.cut.loops[0].length_mm, 5.0);  // most of the circle, 2 pi
  ASSERT_FALSE(l.notes.empty());
  EXPECT_NE(l.notes[0].find("open"), std::string::npos);
}

TEST(Section, AZeroScaleOrBrokenEmptyIsRefusedByName) {
  strata::SectionPlane p;
  for (int axis = 0; axis < 3; ++axis) {
    auto m = identity();
    m[std::size_t(axis * 5)] = 0.0f;  // scale 0 on one axis
    const strata::Status s = strata::make_section_plane(m.data(), "section 'Cut'", p);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("section 'Cut'"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("scale"), std::string::npos) << s.message();
  }
  auto nan = identity();
  nan[3] = std::nanf("");
  EXPECT_FALSE(strata::make_section_plane(nan.data(), "section", p).ok());
  auto projective = identity();
  projective[12] = 1.0f;
  EXPECT_FALSE(strata::make_section_plane(projective.data(), "section", p).ok());
}

TEST(Section, ExportWritesTheSvgAndTheJsonTogether) {
  Spheres s(127);
  const std::string dir = temp_folder("export");
  const std::string svg = dir + "/cut.svg";
  strata::SectionExportOptions options;
  options.svg_path = svg;
  options.unit_scale_mm = 1.0;
  strata::SectionResult result;
  const auto m = identity();
  ASSERT_TRUE(strata::export_section(s.inputs, m.data(), "Section", options, result).ok());
  const std::string text = read_text(svg);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("width=\""), std::string::npos);
  EXPECT_NE(text.find("mm\""), std::string::npos);
  for (const char* name : {"Glaze", "Coating", "Core"}) EXPECT_NE(text.find(name), std::string::npos) << name;
  EXPECT_NE(text.find("fill=\"#ff0000\""), std::string::npos) << "the outer layer's tint";
  EXPECT_NE(text.find("id=\"scale-bar\""), std::string::npos);
  EXPECT_NE(text.find(">0.5 mm<"), std::string::npos) << "a round scale-bar length";
  const auto json = nlohmann::json::parse(read_text(dir + "/cut.json"));
  ASSERT_EQ(json["layers"].size(), 3u);
  EXPECT_EQ(json["unit"], "millimetre");
  EXPECT_EQ(json["layers"][0]["loop_count"], 1);
  EXPECT_NEAR(json["layers"][0]["loops"][0]["length_mm"].get<double>(), 2 * pi, 0.002 * 2 * pi);
  EXPECT_NEAR(json["layers"][1]["band_area_mm2"].get<double>(), pi * (0.64 - 0.36), 0.002 * pi);
  EXPECT_EQ(json["layers"][2]["loops"][0]["points_mm"].size(), 512u);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(Section, AFailedExportLeavesNothingBehind) {
  Spheres s(32);
  strata::SectionResult result;
  const auto m = identity();
  strata::SectionExportOptions options;
  options.svg_path = temp_folder("bad") + "/cut.png";
  strata::Status st = strata::export_section(s.inputs, m.data(), "Section", options, result);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find(".svg"), std::string::npos);

  // a zero-scale empty: refused before any folder is made
  const std::string dir = temp_folder("zero");
  options.svg_path = dir + "/cut.svg";
  auto flat = identity();
  flat[10] = 0.0f;
  st = strata::export_section(s.inputs, flat.data(), "Section", options, result);
  EXPECT_FALSE(st.ok());
  EXPECT_FALSE(exists(dir));

  // a folder that cannot be written: an error naming it, and no file
  if (::geteuid() != 0) {
    ::mkdir(dir.c_str(), 0555);
    st = strata::export_section(s.inputs, m.data(), "Section", options, result);
    EXPECT_FALSE(st.ok());
    EXPECT_NE(st.message().find(dir), std::string::npos) << st.message();
    EXPECT_FALSE(exists(dir + "/cut.svg"));
    EXPECT_FALSE(exists(dir + "/cut.json"));
    ::chmod(dir.c_str(), 0755);
  }
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(Section, AMissedPlaneStillWritesBothFilesSayingSo) {
  Spheres s(32);
  const std::string dir = temp_folder("miss");
  strata::SectionExportOptions options;
  options.svg_path = dir + "/cut.svg";
  options.unit_scale_mm = 1.0;
  strata::SectionResult result;
  const auto m = tilted(0, {0, 0, 5});
  ASSERT_TRUE(strata::export_section(s.inputs, m.data(), "Section", options, result).ok());
  EXPECT_TRUE(result.empty());
  EXPECT_NE(read_text(dir + "/cut.svg").find("does not cut"), std::string::npos);
  const auto json = nlohmann::json::parse(read_text(dir + "/cut.json"));
  EXPECT_TRUE(json["empty"].get<bool>());
  std::system(("rm -rf '" + dir + "'").c_str());
}
