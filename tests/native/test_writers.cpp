#include <gtest/gtest.h>


#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "strata/clip.hpp"
#include "strata/edge_check.hpp"
#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "print/print_files.hpp"
#include "print/zip_writer.hpp"
#include "test_clip_fixtures.hpp"
#include "test_print_export_lib3mf.hpp"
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

// two small textured layers written to a 3MF, and their PNGs
struct ThreeMFCase {
  std::string dir = export_test::make_temp_dir("3mf");
  strata::PrintMesh a = clipped_sphere_mesh("Outer & \"Paint\""), b = clipped_sphere_mesh("Core", 0.03f);
  std::vector<std::string> png_paths{dir + "/t0.png", dir + "/t1.png"}, png_names{"t0.png", "t1.png"};
  std::string path = dir + "/a.3mf";

  ThreeMFCase() {
    for (int i = 0; i < 2; ++i) {
      strata::ImageRGBA8 img;
      img.width = 8 + 4 * i;
      img.height = 4;
      img.pixels.assign(img.pixel_count_bytes(), uint8_t(150 + 50 * i));
      img.texel(1, 1)[3] = 0;
      EXPECT_TRUE(strata::write_png_rgba8(png_paths[std::size_t(i)], img, 1).ok());
    }
  }
  ~ThreeMFCase() { export_test::remove_tree(dir); }
  strata::Status write(int threads = 0) const {
    strata::ThreeMFPackage package;
    STRATA_TRY(package.build_model(path, {&a, &b}, png_paths, png_names, threads));
    return package.write(threads);
  }
};

void expect_lib3mf_reads_back(const export_test::Lib3mfRead& r, const std::vector<const strata::PrintMesh*>& meshes,
                              const std::vector<std::string>& png_paths) {
  ASSERT_TRUE(r.ok);
  ASSERT_EQ(r.meshes.size(), meshes.size());
  std::vector<DWORD> layer_texture;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const export_test::Lib3mfMesh& got = r.meshes[i];
    const strata::PrintMesh& want = *meshes[i];
    EXPECT_EQ(got.name, want.name);
    EXPECT_EQ(got.positions, want.positions_mm);  // shortest round-trip text: the same floats
    EXPECT_EQ(got.tris, want.tri_vertices);
    EXPECT_TRUE(got.manifold) << "mesh " << i;
    const auto e = strata::check_edges(got.positions.data(), got.positions.size() / 3, got.tris.data(),
                                       got.tris.size() / 3);
    EXPECT_TRUE(e.watertight());
    EXPECT_EQ(e.misoriented_edges, 0u);
    ASSERT_EQ(got.corner_uvs.size(), want.corner_uvs.size());
    std::size_t different = 0;
    for (std::size_t c = 0; c < got.corner_uvs.size(); ++c) different += got.corner_uvs[c] != want.corner_uvs[c];
    EXPECT_EQ(different, 0u) << "mesh " << i;
    ASSERT_FALSE(got.texture_ids.empty());
    EXPECT_EQ(std::count(got.texture_ids.begin(), got.texture_ids.end(), got.texture_ids[0]),
              long(got.texture_ids.size()));
    layer_texture.push_back(got.texture_ids[0]);
  }
  EXPECT_EQ(r.textures.size(), png_paths.size());
  EXPECT_EQ(r.png_textures, int(png_paths.size()));
  EXPECT_EQ(r.wrapped_textures, int(png_paths.size()));
  for (std::size_t i = 0; i < png_paths.size() && i < layer_texture.size(); ++i) {
    const auto it = r.textures.find(layer_texture[i]);
    ASSERT_NE(it, r.textures.end());
    EXPECT_TRUE(it->second == export_test::read_text(png_paths[i])) << "texture of mesh " << i;
  }
}

TEST(Writers, Lib3mfReadsOurThreeMFBackWithEqualGeometryUVsAndTextureBytes) {
  ThreeMFCase c;
  const strata::Status s = c.write();
  ASSERT_TRUE(s.ok()) << s.message();
  expect_lib3mf_reads_back(export_test::read_with_lib3mf(c.path), {&c.a, &c.b}, c.png_paths);
}

TEST(Writers, ThreeMFOnOneThreadIsByteForByteTheSame) {
  ThreeMFCase c;
  ASSERT_TRUE(c.write(1).ok());
  const std::string one = export_test::read_text(c.path);
  ASSERT_TRUE(c.write(3).ok());
  EXPECT_TRUE(one == export_test::read_text(c.path));
}

// more than one deflate chunk per element kind: the chunks must join into one valid stream
TEST(Writers, ALargeLayerSpanningManyDeflateChunksReadsBackExactly) {
  const auto sphere = fixtures::uv_sphere(300, 150, 0.05f);
  strata::PrintMesh big;
  big.name = "Big";
  for (std::size_t i = 0; i < sphere.positions.size(); ++i) big.positions_mm.push_back(sphere.positions[i] * 1000.0f);
  big.tri_vertices = sphere.tris;
  for (std::size_t t = 0; t < big.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const float* p = &big.positions_mm[std::size_t(big.tri_vertices[t * 3 + k]) * 3];
      big.corner_uvs.push_back(p[0] / 100.0f + 0.5f);
      big.corner_uvs.push_back(p[1] / 100.0f + 0.5f);
    }
  big.tri_materials.assign(big.triangle_count(), 0);
  ASSERT_GT(big.triangle_count(), 80000u);
  ThreeMFCase c;
  ASSERT_TRUE(strata::write_3mf(c.path, {&big}, {c.png_paths[0]}, {"big.png"}).ok());
  expect_lib3mf_reads_back(export_test::read_with_lib3mf(c.path), {&big}, {c.png_paths[0]});
  if (export_test::have_program("unzip")) {
    const std::string out = export_test::run("unzip -t '" + c.path + "'");
    EXPECT_NE(out.find("No errors detected"), std::string::npos) << out;
  }
}

// Python's zipfile checks every entry's CRC; Savitar is Cura's 3MF reader (Debian python3-savitar)
TEST(Writers, PythonZipfileAndCurasSavitarReadOurThreeMF) {
  if (!export_test::have_program("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  ThreeMFCase c;
  ASSERT_TRUE(c.write().ok());
  const std::string script =
      "import sys, zipfile\n"
      "z = zipfile.ZipFile(sys.argv[1])\n"
      "print('testzip', z.testzip())\n"
      "print('names', ' '.join(sorted(z.namelist())))\n"
      "print('png stored', all(i.compress_type == zipfile.ZIP_STORED for i in z.infolist() if i.filename.endswith('.png')))\n"
      "try:\n"
      "    import Savitar\n"
      "except ImportError:\n"
      "    print('savitar missing'); sys.exit(0)\n"
      "scene = Savitar.ThreeMFParser().parse(z.read('3D/3dmodel.model'))\n"
      "print('unit', scene.getUnit())\n"
      "for n in scene.getSceneNodes():\n"
      "    m = n.getMeshData()\n"
      "    print('node', len(m.getFacesAsBytes()) // 12, len(m.getVerticesAsBytes()) // 12)\n";
  const std::string script_path = c.dir + "/check.py";
  {
    std::ofstream f(script_path);
    f << script;
  }
  const std::string out = export_test::run("/usr/bin/python3 '" + script_path + "' '" + c.path + "'");
  EXPECT_NE(out.find("testzip None"), std::string::npos) << out;
  EXPECT_NE(out.find("names 3D/3dmodel.model 3D/Textures/t0.png 3D/Textures/t1.png 3D/_rels/3dmodel.model.rels "
                     "[Content_Types].xml _rels/.rels"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("png stored True"), std::string::npos) << out;
  if (out.find("savitar missing") != std::string::npos) GTEST_SKIP() << "python3-savitar is not installed";
  EXPECT_NE(out.find("unit millimeter"), std::string::npos) << out;
  std::ostringstream nodes;
  for (const strata::PrintMesh* m : {&c.a, &c.b})
    nodes << "node " << m->triangle_count() << " " << m->vertex_count() << "\n";
  EXPECT_NE(out.find(nodes.str()), std::string::npos) << out;
}

TEST(Writers, AZipPassingFourGiBIsRefusedWithAClearMessage) {
  strata::detail::ZipWriter zip;
  std::vector<strata::detail::DeflateChunk> chunks(2);
  for (auto& ch : chunks) ch.raw_size = 3ull << 30;  // 6 GiB of text, as if deflated
  const strata::Status s = zip.add_deflated("3D/3dmodel.model", std::move(chunks));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("4 GiB"), std::string::npos) << s.message();
}

TEST(Writers, DeflateChunksEndedBySyncFlushJoinIntoOneStream) {
  std::string text;
  for (int i = 0; i < 200000; ++i) text += "<vertex x=\"" + std::to_string(i * 0.37) + "\"/>\n";
  const std::size_t cut[3] = {0, text.size() / 3, text.size() * 2 / 3};
  std::string joined;
  uint32_t crc = uint32_t(crc32(0L, nullptr, 0));
  for (int k = 0; k < 3; ++k) {
    const std::size_t end = k == 2 ? text.size() : cut[k + 1];
    strata::detail::DeflateChunk ch;
    ASSERT_TRUE(strata::detail::deflate_chunk(text.data() + cut[k], end - cut[k], k == 2, 1, ch).ok());
    joined.append(reinterpret_cast<const char*>(ch.bytes.data()), ch.bytes.size());
    crc = uint32_t(crc32_combine(crc, ch.crc, z_off_t(ch.raw_size)));
  }
  EXPECT_EQ(crc, uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(text.data()), uInt(text.size()))));
  z_stream z{};
  ASSERT_EQ(inflateInit2(&z, -15), Z_OK);
  std::string back(text.size() + 16, '\0');
  z.next_in = reinterpret_cast<Bytef*>(joined.data());
  z.avail_in = uInt(joined.size());
  z.next_out = reinterpret_cast<Bytef*>(back.data());
  z.avail_out = uInt(back.size());
  EXPECT_EQ(inflate(&z, Z_FINISH), Z_STREAM_END);  // one stream, final block last
  back.resize(back.size() - z.avail_out);
  inflateEnd(&z);
  EXPECT_TRUE(back == text);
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
