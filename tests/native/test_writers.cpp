#include <gtest/gtest.h>

#include <Model/COM/NMR_DLLInterfaces.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <cmath>
#include <cstring>
#include <sstream>

#include "strata/clip.hpp"
#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "test_clip_fixtures.hpp"
#include "test_print_export_util.hpp"

namespace {

// a clipped sphere as the writers get it (mm, welded, final UVs)
strata::PrintMesh clipped_sphere_mesh(const std::string& name, float radius = 0.05f) {
  const auto sphere = fixtures::uv_sphere(48, 24, radius);
  const auto m = fixtures::box_matrix({radius, 0, 0}, {radius * 0.5f, radius * 0.4f, radius * 0.3f}, 0.4f, 0.2f);
  std::vector<strata::ClipWindow> windows;
  EXPECT_TRUE(strata::make_windows(m.data(), 1, {}, windows).ok());
  strata::ClippedMesh c;
  strata::ClipStats stats;
  EXPECT_TRUE(strata::clip_mesh(sphere.view(), windows, c, stats).ok());
  strata::PrintMesh pm;
  pm.name = name;
  for (float p : c.positions) pm.positions_mm.push_back(p * 1000.0f);
  pm.tri_vertices = c.tri_vertices;
  pm.corner_uvs = c.corner_uvs;
  pm.tri_materials = c.tri_materials;
  pm.material_names = {"Paint"};
  return pm;
}

struct StlFile {
  uint32_t count = 0;
  std::vector<float> facets;  // 12 per triangle
};

StlFile read_stl(const std::string& path) {
  const std::string bytes = export_test::read_text(path);
  StlFile f;
  if (bytes.size() < 84) return f;
  std::memcpy(&f.count, bytes.data() + 80, 4);
  EXPECT_EQ(bytes.size(), 84u + std::size_t(f.count) * 50u);
  f.facets.resize(std::size_t(f.count) * 12);
  for (uint32_t t = 0; t < f.count && 84 + t * 50 + 48 <= bytes.size(); ++t)
    std::memcpy(&f.facets[t * 12], bytes.data() + 84 + t * 50, 48);
  return f;
}

TEST(Writers, BinarySTLIsInMillimetresWithUnitNormalsAndClosedAfterWelding) {
  const auto dir = export_test::make_temp_dir("stl");
  const auto mesh = clipped_sphere_mesh("Outer");
  const std::string path = dir + "/outer.stl";
  ASSERT_TRUE(strata::write_stl(path, mesh).ok());
  const StlFile f = read_stl(path);
  ASSERT_EQ(f.count, mesh.triangle_count());
  // soup -> weld by exact coordinates (as a slicer does) -> 0 open, 0 non-manifold edges
  std::vector<float> positions;
  std::vector<int32_t> tris;
  float max_abs = 0;
  for (uint32_t t = 0; t < f.count; ++t) {
    const float* n = &f.facets[t * 12];
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-4);
    for (int k = 0; k < 3; ++k) {
      positions.insert(positions.end(), n + 3 + k * 3, n + 6 + k * 3);
      tris.push_back(int32_t(tris.size()));
      for (int i = 0; i < 3; ++i) max_abs = std::max(max_abs, std::fabs(n[3 + k * 3 + i]));
    }
  }
  EXPECT_NEAR(max_abs, 50.0f, 0.01f);  // a 5 cm sphere is 50 mm
  const auto e = strata::check_edges(positions.data(), positions.size() / 3, tris.data(), f.count);
  EXPECT_EQ(e.open_edges, 0u);
  EXPECT_EQ(e.non_manifold_edges, 0u);
  EXPECT_EQ(e.misoriented_edges, 0u);
  export_test::remove_tree(dir);
}

TEST(Writers, AdmeshFindsTheExportedSTLClosedAndConsistentlyOriented) {
  if (!export_test::have_program("admesh")) GTEST_SKIP() << "admesh is not installed (scripts/setup.sh installs it)";
  const auto dir = export_test::make_temp_dir("admesh");
  const std::string path = dir + "/outer.stl";
  ASSERT_TRUE(strata::write_stl(path, clipped_sphere_mesh("Outer")).ok());
  const std::string report = export_test::run("admesh -e -d '" + path + "'");
  EXPECT_EQ(export_test::admesh_value(report, "Total disconnected facets"), 0) << report;
  EXPECT_EQ(export_test::admesh_value(report, "Facets with 1 disconnected edge"), 0) << report;
  EXPECT_EQ(export_test::admesh_value(report, "Number of parts"), 1) << report;
  EXPECT_EQ(export_test::admesh_value(report, "Facets reversed"), 0) << report;
  EXPECT_EQ(export_test::admesh_value(report, "Backwards edges"), 0) << report;
  export_test::remove_tree(dir);
}

TEST(Writers, OBJHasOneObjectPerLayerWithValidIndicesAndTheMaterialLibrary) {
  const auto dir = export_test::make_temp_dir("obj");
  const auto a = clipped_sphere_mesh("Outer Paint"), b = clipped_sphere_mesh("Core", 0.03f);
  ASSERT_TRUE(strata::write_obj(dir + "/a.obj", dir + "/a.mtl", "a.mtl", {&a, &b}, {"l0.png", "l1.png"}).ok());
  std::istringstream obj(export_test::read_text(dir + "/a.obj"));
  std::size_t v = 0, vt = 0, f = 0, objects = 0, bad = 0;
  std::string line, mtllib;
  std::vector<std::string> objs;
  while (std::getline(obj, line)) {
    if (line.rfind("v ", 0) == 0) ++v;
    else if (line.rfind("vt ", 0) == 0) ++vt;
    else if (line.rfind("o ", 0) == 0) { ++objects; objs.push_back(line.substr(2)); }
    else if (line.rfind("mtllib ", 0) == 0) mtllib = line.substr(7);
    else if (line.rfind("f ", 0) == 0) {
      ++f;
      std::istringstream s(line.substr(2));
      std::string corner;
      while (s >> corner) {
        const std::size_t slash = corner.find('/');
        const long vi = std::stol(corner.substr(0, slash)), ti = std::stol(corner.substr(slash + 1));
        if (vi < 1 || std::size_t(vi) > v || ti < 1 || std::size_t(ti) > vt) ++bad;
      }
    }
  }
  EXPECT_EQ(objects, 2u);
  EXPECT_EQ(objs, (std::vector<std::string>{"Outer_Paint", "Core"}));
  EXPECT_EQ(f, a.triangle_count() + b.triangle_count());
  EXPECT_EQ(v, a.vertex_count() + b.vertex_count());
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(mtllib, "a.mtl");
  const std::string mtl = export_test::read_text(dir + "/a.mtl");
  EXPECT_NE(mtl.find("newmtl Outer_Paint.Paint"), std::string::npos) << mtl;
  EXPECT_NE(mtl.find("map_Kd l0.png"), std::string::npos);
  EXPECT_NE(mtl.find("map_Kd l1.png"), std::string::npos);
  export_test::remove_tree(dir);
}

// lib3mf, reading what lib3mf wrote: counts, manifoldness, textures
TEST(Writers, Lib3mfReadsTheTexturedThreeMFBackManifoldAndOriented) {
  const auto dir = export_test::make_temp_dir("3mf");
  const auto a = clipped_sphere_mesh("Outer"), b = clipped_sphere_mesh("Core", 0.03f);
  strata::ImageRGBA8 img;
  img.width = 8;
  img.height = 4;
  img.pixels.assign(img.pixel_count_bytes(), 200);
  img.texel(1, 1)[3] = 0;
  ASSERT_TRUE(strata::write_png_rgba8(dir + "/t0.png", img, 1).ok());
  ASSERT_TRUE(strata::write_png_rgba8(dir + "/t1.png", img, 1).ok());
  const strata::Status s =
      strata::write_3mf(dir + "/a.3mf", {&a, &b}, {dir + "/t0.png", dir + "/t1.png"}, {"t0.png", "t1.png"});
  ASSERT_TRUE(s.ok()) << s.message();

#if defined(__SANITIZE_ADDRESS__)
  // lib3mf 1.8's reader leaves 960 bytes of libzip state behind (its bug, not the writer's)
  __lsan::ScopedDisabler lib3mf_reader_leaks;
#endif
  NMR::PLib3MFModel* model = nullptr;
  ASSERT_EQ(NMR::lib3mf_createmodel(&model), LIB3MF_OK);
  NMR::PLib3MFModelReader* reader = nullptr;
  ASSERT_EQ(NMR::lib3mf_model_queryreader(model, "3mf", &reader), LIB3MF_OK);
  ASSERT_EQ(NMR::lib3mf_reader_readfromfileutf8(reader, (dir + "/a.3mf").c_str()), LIB3MF_OK);
  NMR::PLib3MFModelResourceIterator* it = nullptr;
  ASSERT_EQ(NMR::lib3mf_model_getmeshobjects(model, &it), LIB3MF_OK);
  std::vector<std::size_t> counts;
  BOOL has_next = false;
  while (NMR::lib3mf_resourceiterator_movenext(it, &has_next) == LIB3MF_OK && has_next) {
    NMR::PLib3MFModelResource* res = nullptr;
    ASSERT_EQ(NMR::lib3mf_resourceiterator_getcurrent(it, &res), LIB3MF_OK);
    DWORD tris = 0;
    NMR::lib3mf_meshobject_gettrianglecount(res, &tris);
    counts.push_back(tris);
    BOOL manifold = false;
    ASSERT_EQ(NMR::lib3mf_meshobject_ismanifoldandoriented(res, &manifold), LIB3MF_OK);
    EXPECT_TRUE(manifold) << "mesh " << counts.size();
    {  // and our own edge check on what lib3mf read
      DWORD nv = 0;
      NMR::lib3mf_meshobject_getvertexcount(res, &nv);
      std::vector<NMR::MODELMESHVERTEX> vs(nv);
      std::vector<NMR::MODELMESHTRIANGLE> ts(tris);
      NMR::lib3mf_meshobject_getvertices(res, vs.data(), nv, nullptr);
      NMR::lib3mf_meshobject_gettriangleindices(res, ts.data(), tris, nullptr);
      std::vector<float> P;
      std::vector<int32_t> T;
      for (auto& v : vs) P.insert(P.end(), v.m_fPosition, v.m_fPosition + 3);
      for (auto& t : ts)
        for (int k = 0; k < 3; ++k) T.push_back(int32_t(t.m_nIndices[k]));
      const auto e = strata::check_edges(P.data(), nv, T.data(), tris);
      EXPECT_TRUE(e.watertight());
      EXPECT_EQ(e.misoriented_edges, 0u);
    }
    NMR::PLib3MFPropertyHandler* handler = nullptr;
    ASSERT_EQ(NMR::lib3mf_meshobject_createpropertyhandler(res, &handler), LIB3MF_OK);
    NMR::MODELMESHTEXTURE2D tex{};
    ASSERT_EQ(NMR::lib3mf_propertyhandler_gettexture(handler, 0, &tex), LIB3MF_OK);
    EXPECT_NE(tex.m_nTextureID, 0u);
    NMR::lib3mf_release(handler);
    NMR::lib3mf_release(res);
  }
  NMR::lib3mf_release(it);
  EXPECT_EQ(counts, (std::vector<std::size_t>{a.triangle_count(), b.triangle_count()}));
  NMR::PLib3MFModelResourceIterator* textures = nullptr;
  ASSERT_EQ(NMR::lib3mf_model_get2dtextures(model, &textures), LIB3MF_OK);
  int texture_count = 0;
  while (NMR::lib3mf_resourceiterator_movenext(textures, &has_next) == LIB3MF_OK && has_next) ++texture_count;
  EXPECT_EQ(texture_count, 2);
  NMR::lib3mf_release(textures);
  NMR::lib3mf_release(reader);
  NMR::lib3mf_release(model);
  export_test::remove_tree(dir);
}

TEST(Writers, PNGKeepsStraightAlphaAtEightBitsPerChannel) {
  const auto dir = export_test::make_temp_dir("png");
  strata::ImageRGBA8 img;
  img.width = 4;
  img.height = 2;
  img.pixels.assign(img.pixel_count_bytes(), 90);
  for (int x = 0; x < 4; ++x) img.texel(x, 0)[3] = 255;
  uint8_t* clear = img.texel(2, 1);
  clear[0] = clear[1] = clear[2] = 255;
  clear[3] = 0;
  ASSERT_TRUE(strata::write_png_rgba8(dir + "/a.png", img, 1).ok());
  strata::ImageFile file;
  ASSERT_TRUE(strata::read_image(dir + "/a.png", file).ok());
  EXPECT_EQ(file.channels, 4);
  EXPECT_EQ(file.bits_per_channel, 8);
  const float* p = &file.rgba[(std::size_t(1) * 4 + 2) * 4];  // bottom-first row 1 = the top row
  EXPECT_EQ(p[0], 1.0f);
  EXPECT_EQ(p[3], 0.0f);
  export_test::remove_tree(dir);
}

}  // namespace
