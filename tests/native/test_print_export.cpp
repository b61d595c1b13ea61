#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "test_clip_fixtures.hpp"
#include "test_print_export_lib3mf.hpp"
#include "test_print_export_util.hpp"

namespace {

// three nested spheres (0.05 / 0.04 / 0.03 m): a textured paint layer and two untextured ones
struct Artifact {
  std::vector<fixtures::Mesh> meshes;
  std::vector<float> texture;  // 64 x 32 sRGB float RGBA, bottom row first
  std::vector<strata::PrintLayerInput> layers;
  std::array<float, 16> window = fixtures::box_matrix({0.05f, 0.0f, 0.01f}, {0.03f, 0.02f, 0.025f}, 0.3f, 0.2f);

  Artifact() {
    const float radii[3] = {0.05f, 0.04f, 0.03f};
    for (float r : radii) meshes.push_back(fixtures::uv_sphere(48, 24, r));
    texture.resize(64 * 32 * 4);
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 64; ++x) {
        float* p = &texture[(std::size_t(y) * 64 + x) * 4];
        p[0] = float(x) / 63.0f;
        p[1] = float(y) / 31.0f;
        p[2] = 0.2f;
        p[3] = 1.0f;
      }
    const char* names[3] = {"Paint", "Coating", "Core"};
    for (int i = 0; i < 3; ++i) {
      strata::PrintLayerInput in;
      in.name = names[i];
      in.mesh = meshes[std::size_t(i)].view();
      in.material_names = {std::string(names[i]) + " Material"};
      in.base_color_factor = {0.5f, 0.2f + 0.2f * float(i), 0.1f, 1.0f};
      layers.push_back(in);
    }
    layers[0].base_color.rgba = texture.data();
    layers[0].base_color.width = 64;
    layers[0].base_color.height = 32;
  }
};

strata::PrintExportOptions options_for(const std::string& dir) {
  strata::PrintExportOptions o;
  o.directory = dir;
  o.inset = 0.004;
  return o;
}

strata::Status run_export(const Artifact& a, const strata::PrintExportOptions& o, strata::PrintReport& report,
                          strata::Progress* progress = nullptr) {
  return strata::export_print(a.layers, a.window.data(), 1, {"Front Window"}, o, report, progress);
}

TEST(PrintExport, WritesEveryFileAndAWatertightReportForThreeNestedLayers) {
  const auto dir = export_test::make_temp_dir("export");
  Artifact a;
  strata::PrintReport report;
  const auto s = run_export(a, options_for(dir), report);
  ASSERT_TRUE(s.ok()) << s.message();
  const std::vector<std::string> expected = {"artifact.3mf", "artifact.mtl", "artifact.obj",
                                             "layer0_Paint.png", "layer0_Paint.stl", "layer1_Coating.png",
                                             "layer1_Coating.stl", "layer2_Core.png", "layer2_Core.stl",
                                             "report.json"};
  EXPECT_EQ(export_test::list_dir(dir), expected);  // and no temporary left behind
  ASSERT_EQ(report.layers.size(), 3u);
  EXPECT_TRUE(report.watertight());
  for (const auto& l : report.layers) {
    EXPECT_TRUE(l.before.watertight());
    EXPECT_EQ(l.after.open_edges, 0u) << l.name;
    EXPECT_EQ(l.after.non_manifold_edges, 0u) << l.name;
    EXPECT_EQ(l.after.misoriented_edges, 0u) << l.name;
    EXPECT_GT(l.inside_triangles, 0u) << l.name;
    EXPECT_GT(l.triangles_out, l.triangles_in) << l.name;
  }
  EXPECT_GT(report.layers[0].texture.texels_rewritten, 0u);
  EXPECT_TRUE(report.layers[1].texture.generated);
  EXPECT_NEAR(report.layers[0].bbox_max_mm[2], 50.0, 0.01);  // metres -> millimetres
  const auto json = nlohmann::json::parse(export_test::read_text(dir + "/report.json"), nullptr, false);
  ASSERT_FALSE(json.is_discarded()) << "report.json is not valid JSON";
  EXPECT_EQ(json["watertight"], true);
  EXPECT_EQ(json["layers"][1]["name"], "Coating");
  EXPECT_EQ(json["windows"], nlohmann::json::array({"Front Window"}));
  EXPECT_EQ(json["files"].back(), "report.json");
  // the paint texture: transparent texels exist, the rest is opaque
  strata::ImageFile png;
  ASSERT_TRUE(strata::read_image(dir + "/layer0_Paint.png", png).ok());
  EXPECT_EQ(png.channels, 4);
  EXPECT_EQ(png.bits_per_channel, 8);
  std::size_t clear = 0, opaque = 0;
  for (std::size_t i = 0; i < png.rgba.size() / 4; ++i) {
    clear += png.rgba[i * 4 + 3] == 0.0f && png.rgba[i * 4] == 1.0f;
    opaque += png.rgba[i * 4 + 3] == 1.0f;
  }
  EXPECT_EQ(clear, report.layers[0].texture.texels_rewritten);
  EXPECT_EQ(clear + opaque, png.rgba.size() / 4);
  export_test::remove_tree(dir);
}

TEST(PrintExport, AdmeshFindsEveryExportedLayerClosed) {
  if (!export_test::have_program("admesh")) GTEST_SKIP() << "admesh is not installed";
  const auto dir = export_test::make_temp_dir("export-admesh");
  Artifact a;
  strata::PrintReport report;
  ASSERT_TRUE(run_export(a, options_for(dir), report).ok());
  for (const auto& l : report.layers) {
    const std::string out = export_test::run("admesh -e -d '" + dir + "/" + l.stl_file + "'");
    EXPECT_EQ(export_test::admesh_value(out, "Total disconnected facets"), 0) << out;
    EXPECT_EQ(export_test::admesh_value(out, "Number of parts"), 1) << out;
    EXPECT_EQ(export_test::admesh_value(out, "Backwards edges"), 0) << out;
  }
  export_test::remove_tree(dir);
}

// the one-click 3MF, read by lib3mf: the STLs' triangles and positions, the PNG files' bytes
TEST(PrintExport, Lib3mfReadsTheExportedThreeMFWithTheSTLsGeometryAndThePNGsAsTextures) {
  const auto dir = export_test::make_temp_dir("export-3mf");
  Artifact a;
  strata::PrintReport report;
  ASSERT_TRUE(run_export(a, options_for(dir), report).ok());
  const export_test::Lib3mfRead r = export_test::read_with_lib3mf(dir + "/artifact.3mf");
  ASSERT_TRUE(r.ok);
  ASSERT_EQ(r.meshes.size(), 3u);
  EXPECT_EQ(r.textures.size(), 3u);  // the two untextured layers carry their generated texture
  for (std::size_t i = 0; i < 3; ++i) {
    const export_test::Lib3mfMesh& m = r.meshes[i];
    EXPECT_EQ(m.name, report.layers[i].name);
    EXPECT_TRUE(m.manifold) << m.name;
    // the STL holds the same welded triangles: corner by corner, the same floats
    const std::string stl = export_test::read_text(dir + "/" + report.layers[i].stl_file);
    ASSERT_GE(stl.size(), 84u);
    uint32_t count = 0;
    std::memcpy(&count, stl.data() + 80, 4);
    ASSERT_EQ(std::size_t(count), m.tris.size() / 3) << m.name;
    std::size_t different = 0;
    for (std::size_t t = 0; t < count; ++t)
      for (int k = 0; k < 3; ++k) {
        float p[3];
        std::memcpy(p, stl.data() + 84 + t * 50 + 12 + std::size_t(k) * 12, 12);
        const float* q = &m.positions[std::size_t(m.tris[t * 3 + std::size_t(k)]) * 3];
        different += p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
      }
    EXPECT_EQ(different, 0u) << m.name;
    ASSERT_FALSE(m.texture_ids.empty());
    const auto tex = r.textures.find(m.texture_ids[0]);
    ASSERT_NE(tex, r.textures.end());
    EXPECT_TRUE(tex->second == export_test::read_text(dir + "/" + report.layers[i].png_file)) << m.name;
  }
  export_test::remove_tree(dir);
}

TEST(PrintExport, AWindowThatShrinksToNothingIsSkippedForTheInnerLayerAndReported) {
  const auto dir = export_test::make_temp_dir("export-skip");
  Artifact a;
  auto o = options_for(dir);
  o.inset = 0.012;  // the window's smallest half-extent is ~0.02: layer 2 shrinks by 0.024
  strata::PrintReport report;
  ASSERT_TRUE(run_export(a, o, report).ok());
  EXPECT_TRUE(report.layers[0].skipped_windows.empty());
  EXPECT_TRUE(report.layers[1].skipped_windows.empty());
  EXPECT_EQ(report.layers[2].skipped_windows, (std::vector<std::string>{"Front Window"}));
  EXPECT_EQ(report.layers[2].inside_triangles, 0u);
  EXPECT_EQ(report.layers[2].triangles_out, report.layers[2].triangles_in);
  export_test::remove_tree(dir);
}

// every failure below must leave the folder exactly as it was
void expect_failure_leaves_no_file(const std::string& dir, const strata::Status& s, const std::string& words) {
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(words), std::string::npos) << s.message();
  EXPECT_TRUE(export_test::list_dir(dir).empty()) << "left behind: " << export_test::list_dir(dir).size();
}

TEST(PrintExport, NaNCoordinatesAreRefusedNamingTheLayerAndNothingIsWritten) {
  const auto dir = export_test::make_temp_dir("export-nan");
  Artifact a;
  a.meshes[1].positions[10] = std::numeric_limits<float>::quiet_NaN();
  a.layers[1].mesh = a.meshes[1].view();
  strata::PrintReport report;
  expect_failure_leaves_no_file(dir, run_export(a, options_for(dir), report), "layer 'Coating': vertex 3");
  export_test::remove_tree(dir);
}

TEST(PrintExport, AMeshWithoutUVsButWithAnImageIsRefused) {
  const auto dir = export_test::make_temp_dir("export-nouv");
  Artifact a;
  a.meshes[0].uvs.clear();
  a.layers[0].mesh = a.meshes[0].view();
  strata::PrintReport report;
  expect_failure_leaves_no_file(dir, run_export(a, options_for(dir), report), "no UV map");
  export_test::remove_tree(dir);
}

TEST(PrintExport, AnOpenOrNonManifoldLayerIsRefusedUnlessAllowed) {
  const auto dir = export_test::make_temp_dir("export-open");
  Artifact a;
  a.meshes[2].tris.resize(a.meshes[2].tris.size() - 3);  // drop one triangle: a hole
  a.meshes[2].uvs.resize(a.meshes[2].tris.size() * 2);
  a.meshes[2].normals.resize(a.meshes[2].tris.size() * 3);
  a.meshes[2].materials.resize(a.meshes[2].tris.size() / 3);
  a.layers[2].mesh = a.meshes[2].view();
  strata::PrintReport report;
  expect_failure_leaves_no_file(dir, run_export(a, options_for(dir), report), "layer 'Core' is not closed: 3 open");
  auto o = options_for(dir);
  o.require_closed = false;
  ASSERT_TRUE(run_export(a, o, report).ok());
  EXPECT_EQ(report.layers[2].before.open_edges, 3u);
  EXPECT_FALSE(report.layers[2].notes.empty());
  export_test::remove_tree(dir);
}

TEST(PrintExport, AFolderThatCannotBeWrittenGivesAClearMessage) {
  Artifact a;
  strata::PrintReport report;
  // a path inside a file can never become a folder (works as root, unlike permissions)
  const auto dir = export_test::make_temp_dir("export-ro");
  { std::FILE* f = std::fopen((dir + "/plain-file").c_str(), "wb"); std::fclose(f); }
  auto s = run_export(a, options_for(dir + "/plain-file/out"), report);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("cannot create the export folder"), std::string::npos) << s.message();
  // /proc refuses new files even for root: a read-only folder
  s = run_export(a, options_for("/proc/self"), report);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("is not writable"), std::string::npos) << s.message();
  EXPECT_EQ(export_test::list_dir(dir), (std::vector<std::string>{"plain-file"}));
  export_test::remove_tree(dir);
}

TEST(PrintExport, RunningOutOfSpacePartWayRemovesEveryTemporary) {
  // a file-size limit makes writes fail with EFBIG past 64 KiB, like a disk that fills up
  // part-way (the small PNGs fit, the STLs do not)
  const auto dir = export_test::make_temp_dir("export-full");
  Artifact a;
  strata::PrintReport report;
  struct rlimit old {};
  ::getrlimit(RLIMIT_FSIZE, &old);
  auto previous = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const auto s = run_export(a, options_for(dir), report);
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, previous);
  expect_failure_leaves_no_file(dir, s, "cannot write");
  export_test::remove_tree(dir);
}

TEST(PrintExport, CancellingLeavesNoFileAndAMissingFolderIsRemovedAgain) {
  const auto parent = export_test::make_temp_dir("export-cancel");
  Artifact a;
  strata::PrintReport report;
  strata::Progress progress;
  progress.cancel = true;
  const auto s = run_export(a, options_for(parent + "/new-folder"), report, &progress);
  EXPECT_EQ(s.code(), strata::StatusCode::cancelled);
  EXPECT_TRUE(export_test::list_dir(parent).empty());
  export_test::remove_tree(parent);
}

TEST(PrintExport, OneThreadWritesEverythingToo) {
  const auto dir = export_test::make_temp_dir("export-1thread");
  Artifact a;
  auto o = options_for(dir);
  o.threads = 1;
  strata::PrintReport report;
  ASSERT_TRUE(run_export(a, o, report).ok());
  EXPECT_EQ(export_test::list_dir(dir).size(), 10u);
  export_test::remove_tree(dir);
}

TEST(PrintExport, EscAtAnyMomentEndsTheExportAndLeavesNoTemporary) {
  // cancel from another thread after a growing delay: every run ends (no wait left hanging
  // on a PNG that will never be written) and leaves either every file or none
  Artifact a;
  for (int delay_ms : {0, 2, 5, 10, 20, 40}) {
    const auto dir = export_test::make_temp_dir("export-esc");
    strata::Progress progress;
    strata::PrintReport report;
    std::thread esc([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      progress.cancel = true;
    });
    const auto s = run_export(a, options_for(dir), report, &progress);
    esc.join();
    const auto files = export_test::list_dir(dir);
    if (s.ok()) {
      EXPECT_EQ(files.size(), 10u) << delay_ms;
    } else {
      EXPECT_EQ(s.code(), strata::StatusCode::cancelled) << s.message();
      EXPECT_TRUE(files.empty()) << delay_ms << " ms: " << files.size() << " files left";
    }
    export_test::remove_tree(dir);
  }
}

TEST(PrintExport, DegenerateWindowsAreRefusedBeforeAnyWork) {
  const auto dir = export_test::make_temp_dir("export-badwin");
  Artifact a;
  a.window[0] = 0;
  a.window[4] = 0;
  a.window[8] = 0;  // zero scale on x
  strata::PrintReport report;
  expect_failure_leaves_no_file(dir, run_export(a, options_for(dir), report), "window 'Front Window'");
  export_test::remove_tree(dir);
}

TEST(PrintExport, AJPEGSourceBecomesAnRGBAPNGAndA16BitSourceGetsANote) {
  const auto dir = export_test::make_temp_dir("export-jpeg");
  // a real JPEG file, read the way the add-on's fallback reads image files
  Artifact a;
  strata::ImageRGBA8 src;
  src.width = 64;
  src.height = 32;
  src.pixels.assign(src.pixel_count_bytes(), 180);
  ASSERT_TRUE(strata::write_image_rgba8(dir + "/paint.jpg", src).ok());
  strata::ImageFile jpeg;
  ASSERT_TRUE(strata::read_image(dir + "/paint.jpg", jpeg).ok());
  EXPECT_EQ(jpeg.format_name, "jpeg");
  std::remove((dir + "/paint.jpg").c_str());
  a.layers[0].base_color.rgba = jpeg.rgba.data();
  a.layers[0].source_description = "JPEG";
  a.layers[1].base_color = a.layers[0].base_color;
  a.layers[1].source_bits = 16;
  strata::PrintReport report;
  const auto s = run_export(a, options_for(dir), report);
  ASSERT_TRUE(s.ok()) << s.message();
  strata::ImageFile png;
  ASSERT_TRUE(strata::read_image(dir + "/layer0_Paint.png", png).ok());
  EXPECT_EQ(png.format_name, "png");
  EXPECT_EQ(png.channels, 4);
  EXPECT_EQ(png.bits_per_channel, 8);
  auto has_note = [](const strata::LayerReport& l, const std::string& words) {
    for (const auto& n : l.notes)
      if (n.find(words) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has_note(report.layers[0], "JPEG"));
  EXPECT_TRUE(has_note(report.layers[1], "16 bits per channel; written at 8 bits"));
  export_test::remove_tree(dir);
}

TEST(PrintExport, ProgressReachesOneAndSceneUnitScaleIsApplied) {
  const auto dir = export_test::make_temp_dir("export-progress");
  Artifact a;
  auto o = options_for(dir);
  o.unit_scale_mm = 10.0;  // scene unit = centimetre
  o.write_3mf = false;
  o.write_obj = false;
  strata::Progress progress;
  strata::PrintReport report;
  ASSERT_TRUE(run_export(a, o, report, &progress).ok());
  EXPECT_EQ(progress.fraction.load(), 1.0);
  EXPECT_NEAR(report.layers[0].bbox_max_mm[2], 0.5, 1e-4);
  EXPECT_EQ(export_test::list_dir(dir).size(), 7u);  // 3 STL, 3 PNG, report.json
  export_test::remove_tree(dir);
}

}  // namespace
