// The sectioned print: every band a closed, outward solid (admesh, lib3mf, its volume), the 3MF's
// base materials are the tints, neighbouring bands share their boundary bit for bit, all or nothing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <tuple>

#include "strata/section.hpp"
#include "test_clip_fixtures.hpp"
#include "test_print_export_lib3mf.hpp"
#include "test_print_export_util.hpp"

namespace {

constexpr double pi = 3.14159265358979323846;
const std::array<float, 16> level = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct Spheres {
  std::vector<fixtures::Mesh> meshes;
  std::vector<strata::SectionInput> inputs;
  explicit Spheres(int rings = 47) {
    const float radii[3] = {1.0f, 0.8f, 0.6f};
    const char* names[3] = {"Glaze", "Coating", "Core"};
    for (int i = 0; i < 3; ++i) meshes.push_back(fixtures::uv_sphere(96, rings, radii[i]));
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

double volume(const export_test::Lib3mfMesh& m) {
  double v = 0.0;
  for (std::size_t t = 0; t < m.tris.size() / 3; ++t) {
    const float* a = &m.positions[std::size_t(m.tris[t * 3]) * 3];
    const float* b = &m.positions[std::size_t(m.tris[t * 3 + 1]) * 3];
    const float* c = &m.positions[std::size_t(m.tris[t * 3 + 2]) * 3];
    v += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
          double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
          double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) / 6.0;
  }
  return v;
}

using Key = std::tuple<float, float, float>;
std::set<Key> vertices_near_radius(const export_test::Lib3mfMesh& m, double r) {
  std::set<Key> out;
  for (std::size_t i = 0; i < m.positions.size() / 3; ++i) {
    const float* p = &m.positions[i * 3];
    if (std::fabs(std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]) - r) < 1e-3 * r)
      out.insert({p[0], p[1], p[2]});
  }
  return out;
}

}  // namespace

TEST(SectionPrint, EveryBandIsAClosedOutwardSolidOfTheRightVolume) {
  Spheres s;
  const std::string dir = export_test::make_temp_dir("section-print");
  strata::SectionPrintOptions options;
  options.directory = dir + "/print";
  options.unit_scale_mm = 1.0;
  strata::SectionPrintReport report;
  const strata::Status st = strata::export_section_print(s.inputs, level.data(), "Section", options, report);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(report.bands.size(), 3u);
  EXPECT_TRUE(report.watertight());
  EXPECT_EQ(export_test::list_dir(options.directory),
            (std::vector<std::string>{"band0_Glaze.stl", "band1_Coating.stl", "band2_Core.stl", "section.3mf",
                                      "section_print.json"}));
  const double radii[4] = {1.0, 0.8, 0.6, 0.0};
  for (std::size_t i = 0; i < 3; ++i) {
    const double r = radii[i], inner = radii[i + 1];
    EXPECT_NEAR(report.bands[i].cap_area_mm2, pi * (r * r - inner * inner), 0.01 * pi * r * r);
    if (export_test::have_program("admesh")) {
      const std::string out = export_test::run("admesh -e -d '" + options.directory + "/" + report.bands[i].stl_file + "'");
      EXPECT_EQ(export_test::admesh_value(out, "Total disconnected facets"), 0) << out;
      EXPECT_EQ(export_test::admesh_value(out, "Number of parts"), 1) << out;
      EXPECT_EQ(export_test::admesh_value(out, "Backwards edges"), 0) << out;
    }
  }
  const export_test::Lib3mfRead read = export_test::read_with_lib3mf(options.directory + "/section.3mf");
  ASSERT_TRUE(read.ok);
  ASSERT_EQ(read.meshes.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(read.meshes[i].name, report.bands[i].name);
    EXPECT_TRUE(read.meshes[i].manifold) << read.meshes[i].name;
    const double r = radii[i], inner = radii[i + 1];
    // the kept lower halves: a hemispherical shell (the core: a solid hemisphere), positive = outward
    EXPECT_NEAR(volume(read.meshes[i]), 2.0 / 3.0 * pi * (r * r * r - inner * inner * inner), 0.01 * pi * r * r * r);
  }
  // neighbouring bands share their boundary bit for bit: every vertex of band i + 1's outer
  // surface is a vertex of band i's inner surface
  for (std::size_t i = 0; i + 1 < 3; ++i) {
    const auto outer_of_next = vertices_near_radius(read.meshes[i + 1], radii[i + 1]);
    const auto inner_of_this = vertices_near_radius(read.meshes[i], radii[i + 1]);
    EXPECT_GT(outer_of_next.size(), 1000u);
    EXPECT_EQ(outer_of_next, inner_of_this);
  }
  export_test::remove_tree(dir);
}

// an equator ring 6e-17 above the plane (cos(pi / 2) in float): crossings a rounding error from
// the vertices, which the cap's triangulation merges; the bands stay closed
TEST(SectionPrint, ACutWithinRoundingOfVerticesStaysWatertight) {
  Spheres s(48);
  const std::string dir = export_test::make_temp_dir("section-print-equator");
  strata::SectionPrintOptions options;
  options.directory = dir;
  options.unit_scale_mm = 1.0;
  strata::SectionPrintReport report;
  ASSERT_TRUE(strata::export_section_print(s.inputs, level.data(), "Section", options, report).ok());
  for (const auto& b : report.bands) {
    EXPECT_EQ(b.edges.open_edges, 0u) << b.name;
    EXPECT_EQ(b.edges.non_manifold_edges, 0u) << b.name;
    EXPECT_EQ(b.edges.misoriented_edges, 0u) << b.name;
  }
  export_test::remove_tree(dir);
}

TEST(SectionPrint, TheThreeMFGivesEachBandItsTintAsBaseMaterial) {
  Spheres s;
  const std::string dir = export_test::make_temp_dir("section-print-3mf");
  strata::SectionPrintOptions options;
  options.directory = dir;
  options.unit_scale_mm = 1.0;
  strata::SectionPrintReport report;
  ASSERT_TRUE(strata::export_section_print(s.inputs, level.data(), "Section", options, report).ok());
  NMR::PLib3MFModel* model = nullptr;
  ASSERT_EQ(NMR::lib3mf_createmodel(&model), LIB3MF_OK);
  NMR::PLib3MFModelReader* reader = nullptr;
  ASSERT_EQ(NMR::lib3mf_model_queryreader(model, "3mf", &reader), LIB3MF_OK);
  ASSERT_EQ(NMR::lib3mf_reader_readfromfileutf8(reader, (dir + "/section.3mf").c_str()), LIB3MF_OK);
  NMR::PLib3MFModelResourceIterator* it = nullptr;
  ASSERT_EQ(NMR::lib3mf_model_getbasematerials(model, &it), LIB3MF_OK);
  std::vector<std::array<int, 3>> colours;
  BOOL has_next = false;
  while (it && NMR::lib3mf_resourceiterator_movenext(it, &has_next) == LIB3MF_OK && has_next) {
    NMR::PLib3MFModelResource* res = nullptr;
    NMR::lib3mf_resourceiterator_getcurrent(it, &res);
    BYTE r = 0, g = 0, b = 0, a = 0;
    NMR::lib3mf_basematerial_getdisplaycolor(reinterpret_cast<NMR::PLib3MFModelBaseMaterial*>(res), 0, &r, &g, &b, &a);
    colours.push_back({r, g, b});
    NMR::lib3mf_release(res);
  }
  if (it) NMR::lib3mf_release(it);
  NMR::lib3mf_release(reader);
  NMR::lib3mf_release(model);
  EXPECT_EQ(colours, (std::vector<std::array<int, 3>>{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}}));
  export_test::remove_tree(dir);
}

TEST(SectionPrint, AnOpenLayerIsRefusedAndNothingIsWritten) {
  Spheres s;
  fixtures::Mesh torn = s.meshes[1];
  torn.tris.resize(torn.tris.size() - 3);  // one triangle less: a hole
  s.inputs[1].mesh = torn.view();
  const std::string dir = export_test::make_temp_dir("section-print-open");
  strata::SectionPrintOptions options;
  options.directory = dir + "/print";
  strata::SectionPrintReport report;
  const strata::Status st = strata::export_section_print(s.inputs, level.data(), "Section", options, report);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("'Coating' is not closed"), std::string::npos) << st.message();
  EXPECT_TRUE(export_test::list_dir(dir).empty());
  export_test::remove_tree(dir);
}

TEST(SectionPrint, APlaneBelowTheArtifactWritesOnlyTheReport) {
  Spheres s;
  const std::array<float, 16> below = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -3, 0, 0, 0, 1};
  const std::string dir = export_test::make_temp_dir("section-print-none");
  strata::SectionPrintOptions options;
  options.directory = dir;
  strata::SectionPrintReport report;
  ASSERT_TRUE(strata::export_section_print(s.inputs, below.data(), "Section", options, report).ok());
  EXPECT_EQ(export_test::list_dir(dir), std::vector<std::string>{"section_print.json"});
  ASSERT_FALSE(report.notes.empty());
  EXPECT_NE(report.notes[0].find("nothing to print"), std::string::npos);
  export_test::remove_tree(dir);
}

// Esc (Progress::cancel) during either section export: Status::cancelled and no file at all
TEST(SectionPrint, CancellingEitherExportLeavesNothingBehind) {
  Spheres s;
  const std::string dir = export_test::make_temp_dir("section-cancel");
  strata::Progress progress;
  progress.cancel = true;
  strata::SectionPrintOptions options;
  options.directory = dir + "/print";
  strata::SectionPrintReport report;
  EXPECT_EQ(strata::export_section_print(s.inputs, level.data(), "Section", options, report, &progress).code(),
            strata::StatusCode::cancelled);
  strata::SectionExportOptions drawing;
  drawing.svg_path = dir + "/drawing/cut.svg";
  strata::SectionResult result;
  EXPECT_EQ(strata::export_section(s.inputs, level.data(), "Section", drawing, result, &progress).code(),
            strata::StatusCode::cancelled);
  EXPECT_TRUE(export_test::list_dir(dir).empty());
  export_test::remove_tree(dir);
}

// Python's zipfile checks every entry's CRC; Savitar is Cura's 3MF reader (Debian python3-savitar)
TEST(SectionPrint, PythonZipfileAndCurasSavitarReadTheThreeMF) {
  if (!export_test::have_program("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  Spheres s;
  const std::string dir = export_test::make_temp_dir("section-print-savitar");
  strata::SectionPrintOptions options;
  options.directory = dir;
  options.unit_scale_mm = 1.0;
  strata::SectionPrintReport report;
  ASSERT_TRUE(strata::export_section_print(s.inputs, level.data(), "Section", options, report).ok());
  const std::string script =
      "import sys, zipfile\n"
      "z = zipfile.ZipFile(sys.argv[1])\n"
      "print('testzip', z.testzip())\n"
      "try:\n"
      "    import Savitar\n"
      "except ImportError:\n"
      "    print('savitar missing'); sys.exit(0)\n"
      "scene = Savitar.ThreeMFParser().parse(z.read('3D/3dmodel.model'))\n"
      "print('unit', scene.getUnit())\n"
      "print('nodes', len(scene.getSceneNodes()))\n";
  {
    std::ofstream f(dir + "/check.py");
    f << script;
  }
  const std::string out = export_test::run("/usr/bin/python3 '" + dir + "/check.py' '" + dir + "/section.3mf'");
  EXPECT_NE(out.find("testzip None"), std::string::npos) << out;
  if (out.find("savitar missing") != std::string::npos) GTEST_SKIP() << "python3-savitar is not installed";
  EXPECT_NE(out.find("unit millimeter"), std::string::npos) << out;
  EXPECT_NE(out.find("nodes 3"), std::string::npos) << out;
  export_test::remove_tree(dir);
}

// a plane through a face (the cube's top in the plane) or through a row of vertices (z = 0 of a
// grid cube), and a mirrored empty: the band is still one closed solid of the right volume
TEST(SectionPrint, PlanesThroughFacesAndVerticesAndMirroredEmptiesGiveClosedSolids) {
  const fixtures::Mesh cube = fixtures::grid_cube(4, -1.0f, 1.0f);
  std::vector<strata::SectionInput> inputs(1);
  inputs[0].name = "Block";
  inputs[0].mesh = cube.view();
  struct Case {
    const char* what;
    std::array<float, 16> plane;
    double volume;
  } cases[] = {
      {"through the top face", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1}, 8.0},
      {"through a row of vertices", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, 4.0},
      {"mirrored (scale -1 on X), keeps the same half", {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.5f, 0, 0, 0, 1}, 6.0},
      {"turned over (+Z down), keeps the top", {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0.5f, 0, 0, 0, 1}, 2.0},
  };
  for (const Case& c : cases) {
    const std::string dir = export_test::make_temp_dir("section-print-cases");
    strata::SectionPrintOptions options;
    options.directory = dir;
    options.unit_scale_mm = 1.0;
    strata::SectionPrintReport report;
    ASSERT_TRUE(strata::export_section_print(inputs, c.plane.data(), "Section", options, report).ok()) << c.what;
    ASSERT_EQ(report.bands.size(), 1u);
    EXPECT_TRUE(report.bands[0].edges.watertight()) << c.what;
    EXPECT_EQ(report.bands[0].edges.misoriented_edges, 0u) << c.what;
    const export_test::Lib3mfRead read = export_test::read_with_lib3mf(dir + "/section.3mf");
    ASSERT_EQ(read.meshes.size(), 1u) << c.what;
    EXPECT_NEAR(volume(read.meshes[0]), c.volume, 1e-5) << c.what;
    export_test::remove_tree(dir);
  }
}

// layers whose sections cross in the plane: no band between them is a solid, refused, nothing written
TEST(SectionPrint, LayersWhoseSectionsCrossAreRefused) {
  const fixtures::Mesh a = fixtures::uv_sphere(48, 23, 1.0f), b = fixtures::uv_sphere(48, 23, 0.9f, {0.5f, 0, 0});
  std::vector<strata::SectionInput> inputs(2);
  inputs[0].name = "Outer";
  inputs[0].mesh = a.view();
  inputs[1].name = "Inner";
  inputs[1].mesh = b.view();
  const std::string dir = export_test::make_temp_dir("section-print-cross");
  strata::SectionPrintOptions options;
  options.directory = dir + "/print";
  strata::SectionPrintReport report;
  const strata::Status st = strata::export_section_print(inputs, level.data(), "Section", options, report);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("layer 'Outer': its section crosses"), std::string::npos) << st.message();
  EXPECT_TRUE(export_test::list_dir(dir).empty());
  export_test::remove_tree(dir);
}
