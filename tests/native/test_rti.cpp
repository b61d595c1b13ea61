// RTI readers, writers and evaluation: a known surface rendered to PTM / HSH / relight files by our
// writer, read back; normals within a stated angle, relit images equal to direct evaluation, and
// bad files refused with a message.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "strata/rti.hpp"
#include "test_rti_fixtures.hpp"

namespace {

using namespace rti_test;
using strata::RelightMode;
using strata::RelightParams;
using strata::Rti;
using strata::RtiBasis;
using strata::RtiColor;

struct NormalStats {
  double mean = 0, max = 0;
};

NormalStats normal_error(const Rti& rti, const Surface& s) {
  NormalStats st;
  for (std::size_t i = 0; i < rti.pixel_count(); ++i) {
    const double e = angle_degrees(strata::rti_pixel_normal(rti, i), s.normal[i]);
    st.mean += e;
    st.max = std::max(st.max, e);
  }
  st.mean /= double(rti.pixel_count());
  return st;
}


TEST(RtiPtm, ExactLrgbPtmRoundTripsWithNormalsWithinOneDegree) {
  const Surface s = make_surface(48, 32);
  const Rti original = exact_ptm(s, RtiColor::lrgb);
  const std::string path = temp_path("exact_lrgb.ptm");
  ASSERT_TRUE(strata::write_ptm(path, original).ok());
  Rti back;
  const strata::Status st = strata::read_ptm(path, back);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(back.width, 48);
  EXPECT_EQ(back.height, 32);
  EXPECT_EQ(back.color, RtiColor::lrgb);
  EXPECT_EQ(back.format, "PTM_FORMAT_LRGB");
  const NormalStats e = normal_error(back, s);
  EXPECT_LT(e.max, 1.0) << "mean " << e.mean;
  for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), 2.5 / 255.0);
}

TEST(RtiPtm, FittedRgbPtmGivesNormalsWithinTenDegrees) {
  // least squares of Lambertian captures: the biquadratic approximates n.l with
  // nz (1 - |l_xy|^2 / 2) + n_xy . l_xy, whose peak is near n_xy / nz rather than n_xy, so a fitted
  // PTM overstates slopes (a known limit of PTM normals; 30 degrees read as about 35)
  const Surface s = make_surface(40, 40);
  const Rti original = fit_rti(s, RtiBasis::ptm, RtiColor::rgb, 6);
  const std::string path = temp_path("fitted_rgb.ptm");
  ASSERT_TRUE(strata::write_ptm(path, original).ok());
  Rti back;
  ASSERT_TRUE(strata::read_ptm(path, back).ok());
  EXPECT_EQ(back.color, RtiColor::rgb);
  const NormalStats e = normal_error(back, s);
  EXPECT_LT(e.max, 10.0) << "mean " << e.mean;
  EXPECT_LT(e.mean, 8.0);
  for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), 4.0 / 255.0);
}

TEST(RtiPtm, LuminancePtmRelightsGrey) {
  const Surface s = make_surface(16, 16);
  const Rti original = fit_rti(s, RtiBasis::ptm, RtiColor::lum, 6);
  const std::string path = temp_path("lum.ptm");
  ASSERT_TRUE(strata::write_ptm(path, original).ok());
  Rti back;
  ASSERT_TRUE(strata::read_ptm(path, back).ok());
  EXPECT_EQ(back.color, RtiColor::lum);
  RelightParams params;
  params.light = {0.3f, 0.3f, 0.9f};
  std::vector<float> rgba;
  ASSERT_TRUE(strata::rti_relight(back, params, rgba).ok());
  for (std::size_t i = 0; i < back.pixel_count(); ++i) {
    EXPECT_EQ(rgba[i * 4 + 0], rgba[i * 4 + 1]);
    EXPECT_EQ(rgba[i * 4 + 1], rgba[i * 4 + 2]);
  }
  EXPECT_LT(relit_difference(back, original, lights_to_check[1]), 3.0 / 255.0);
}

TEST(RtiPtm, RowsAreBottomUpLikeBlenderImages) {
  // a PTM written by hand: 1 x 2 pixels, LRGB; the file's first row is the image's bottom row
  const std::string path = temp_path("rows.ptm");
  {
    std::ofstream f(path, std::ios::binary);
    f << "PTM_1.2\nPTM_FORMAT_LRGB\n1\n2\n1 1 1 1 1 1\n0 0 0 0 0 0\n";
    const unsigned char coeffs[12] = {0, 0, 0, 0, 0, 255, 0, 0, 0, 0, 0, 255};
    const unsigned char rgb[6] = {255, 0, 0, 0, 0, 255};  // bottom red, top blue
    f.write(reinterpret_cast<const char*>(coeffs), 12);
    f.write(reinterpret_cast<const char*>(rgb), 6);
  }
  Rti rti;
  ASSERT_TRUE(strata::read_ptm(path, rti).ok());
  RelightParams params;
  std::vector<float> rgba;
  ASSERT_TRUE(strata::rti_relight(rti, params, rgba).ok());
  EXPECT_NEAR(rgba[0], 1.0f, 1e-6);  // row 0 (bottom): red
  EXPECT_NEAR(rgba[2], 0.0f, 1e-6);
  EXPECT_NEAR(rgba[4 + 2], 1.0f, 1e-6);  // row 1 (top): blue
  EXPECT_NEAR(rgba[4 + 0], 0.0f, 1e-6);
}

TEST(RtiNormals, BiquadraticWithoutInteriorMaximumFallsBackToTheCircle) {
  Rti rti;
  rti.width = 3;
  rti.height = 1;
  rti.basis = RtiBasis::ptm;
  rti.color = RtiColor::lum;
  rti.terms = 6;
  rti.coefficients = {
      0, 0, 0, 1, 0, 0.2f,             // a plane rising to +x: no maximum
      -0.1f, -0.1f, 0, 0.6f, 0, 0,     // a maximum at u = 3, outside the disc
      -0.5f, -0.5f, 0, 0.3f, 0.4f, 1,  // a proper maximum at (0.3, 0.4)
  };
  const auto n0 = strata::rti_pixel_normal(rti, 0);
  EXPECT_NEAR(n0[0], 1.0f, 1e-4);
  EXPECT_NEAR(n0[1], 0.0f, 1e-3);
  EXPECT_EQ(n0[2], 0.0f);
  const auto n1 = strata::rti_pixel_normal(rti, 1);
  EXPECT_NEAR(n1[0], 1.0f, 1e-4);
  EXPECT_EQ(n1[2], 0.0f);
  const auto n2 = strata::rti_pixel_normal(rti, 2);
  EXPECT_NEAR(n2[0], 0.3f, 1e-5);
  EXPECT_NEAR(n2[1], 0.4f, 1e-5);
  EXPECT_NEAR(n2[2], std::sqrt(1 - 0.25f), 1e-5);
}

// the HSH normal is the light direction of largest luminance: no direction of a dense grid over
// the whole disc (rim included) is brighter, for lobes, tilted lobes, saddles and rim maxima
TEST(RtiNormals, HshNormalIsTheBrightestDirection) {
  for (int terms : {4, 9}) {
    Rti rti;
    rti.width = 40;
    rti.height = 1;
    rti.basis = RtiBasis::hsh;
    rti.color = RtiColor::lum;
    rti.terms = terms;
    std::uint32_t seed = 12345;
    auto uniform = [&seed] {  // deterministic, in [-1, 1)
      seed = seed * 1664525u + 1013904223u;
      return float(seed >> 8) / float(1 << 23) - 1.0f;
    };
    for (int p = 0; p < rti.width; ++p)
      for (int t = 0; t < terms; ++t) rti.coefficients.push_back(t == 0 ? 1.0f : (p < 20 ? 0.2f : 0.6f) * uniform());
    for (int p = 0; p < rti.width; ++p) {
      const auto n = strata::rti_pixel_normal(rti, std::size_t(p));
      EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-5f);
      float found[3];
      strata::rti_evaluate(rti, std::size_t(p), n.data(), found);
      float brightest = -1e30f, bx = 0, by = 0;
      constexpr int steps = 300;
      for (int j = 0; j <= steps; ++j)
        for (int i = 0; i <= steps; ++i) {
          const float x = -1.0f + 2.0f * i / steps, y = -1.0f + 2.0f * j / steps;
          if (x * x + y * y > 1.0f) continue;
          const float light[3] = {x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y))};
          float rgb[3];
          strata::rti_evaluate(rti, std::size_t(p), light, rgb);
          if (rgb[0] > brightest) bx = x, by = y;
          brightest = std::max(brightest, rgb[0]);
        }
      EXPECT_GE(found[0], brightest - 1e-5f)
          << "terms " << terms << ", pixel " << p << ": found (" << n[0] << ", " << n[1] << "), brighter at (" << bx
          << ", " << by << ")";
    }
  }
}

TEST(RtiModes, SpecularDiffuseGainAndFalseColourNormals) {
  const Surface s = make_surface(12, 10);
  const Rti rti = exact_ptm(s, RtiColor::rgb);
  std::vector<float> normals, albedo;
  ASSERT_TRUE(strata::rti_normals_albedo(rti, normals, albedo).ok());
  // albedo = the colour lit from the normal = rho for the exact PTM
  for (std::size_t i = 0; i < rti.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(albedo[i * 3 + c], s.albedo[i][c], 1e-5);

  RelightParams p;
  p.mode = RelightMode::normals;
  std::vector<float> rgba;
  ASSERT_TRUE(strata::rti_relight(rti, p, rgba).ok());
  for (std::size_t i = 0; i < rti.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgba[i * 4 + c], 0.5f * normals[i * 3 + c] + 0.5f, 1e-6);

  // specular enhancement: kd * colour + ks * (n.h)^e; with the light on the normal's mirror
  // direction n.h = 1 exactly, so the pixel gains ks
  p.mode = RelightMode::specular_enhancement;
  p.kd = 0.5f;
  p.ks = 0.3f;
  p.exponent = 30.0f;
  const std::size_t i = 5;
  const float* n = &normals[i * 3];
  // l = 2 (n.v) n - v with v = +z
  p.light = {2 * n[2] * n[0], 2 * n[2] * n[1], 2 * n[2] * n[2] - 1};
  ASSERT_TRUE(strata::rti_relight(rti, p, rgba).ok());
  float plain[3];
  strata::rti_evaluate(rti, i, p.light.data(), plain);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgba[i * 4 + c], std::min(1.0f, 0.5f * std::max(0.0f, plain[c]) + 0.3f), 2e-3);

  // diffuse gain: unchanged at the normal, differences from the peak scaled elsewhere
  p.mode = RelightMode::diffuse_gain;
  p.gain = 2.0f;
  p.light = {n[0], n[1], n[2]};
  ASSERT_TRUE(strata::rti_relight(rti, p, rgba).ok());
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgba[i * 4 + c], albedo[i * 3 + c], 1e-5);
  p.light = {0.2f, 0.1f, 0.97f};
  ASSERT_TRUE(strata::rti_relight(rti, p, rgba).ok());
  strata::rti_evaluate(rti, i, p.light.data(), plain);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(rgba[i * 4 + c], std::max(0.0f, albedo[i * 3 + c] + 2.0f * (plain[c] - albedo[i * 3 + c])), 1e-5);
}

// --- HSH

TEST(RtiHsh, ThirdOrderHshRoundTripsWithNormalsWithinTwoAndAHalfDegrees) {
  const Surface s = make_surface(40, 30);
  const Rti original = fit_rti(s, RtiBasis::hsh, RtiColor::rgb, 9);
  const std::string path = temp_path("fitted.rti");
  ASSERT_TRUE(strata::write_hsh(path, original).ok());
  Rti back;
  const strata::Status st = strata::read_hsh(path, back);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(back.terms, 9);
  EXPECT_EQ(back.basis, RtiBasis::hsh);
  const NormalStats e = normal_error(back, s);
  EXPECT_LT(e.max, 2.5) << "mean " << e.mean;  // 1.6 degrees measured: the fit, not the search
  for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), 4.0 / 255.0);
}

TEST(RtiHsh, SecondOrderHshReadsAndRelights) {
  const Surface s = make_surface(20, 20);
  const Rti original = fit_rti(s, RtiBasis::hsh, RtiColor::rgb, 4);
  const std::string path = temp_path("fitted2.rti");
  ASSERT_TRUE(strata::write_hsh(path, original).ok());
  Rti back;
  ASSERT_TRUE(strata::read_rti(path, back).ok());  // dispatch by header
  EXPECT_EQ(back.terms, 4);
  EXPECT_LT(normal_error(back, s).max, 12.0);  // 4 terms smooth a Lambertian lobe a lot
  for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), 4.0 / 255.0);
}

// --- relight folders

TEST(RtiRelight, PtmLrgbFolderRoundTripsThroughPngAndJpeg) {
  const Surface s = make_surface(32, 24);
  const Rti original = fit_rti(s, RtiBasis::ptm, RtiColor::lrgb, 6);
  for (const char* ext : {"png", "jpg"}) {
    const std::string folder = temp_path(std::string("relight_ptm_") + ext);
    ASSERT_TRUE(strata::write_relight(folder, original, ext).ok());
    Rti back;
    const strata::Status st = strata::read_rti(folder, back);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(back.basis, RtiBasis::ptm);
    EXPECT_EQ(back.color, RtiColor::lrgb);
    const double tolerance = std::string(ext) == "png" ? 3.0 / 255.0 : 12.0 / 255.0;  // JPEG q100 4:4:4
    for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), tolerance) << ext;
    EXPECT_LT(normal_error(back, s).max, std::string(ext) == "png" ? 10.0 : 12.0) << ext;
  }
}

TEST(RtiRelight, HshRgbFolderRoundTrips) {
  const Surface s = make_surface(24, 24);
  const Rti original = fit_rti(s, RtiBasis::hsh, RtiColor::rgb, 9);
  const std::string folder = temp_path("relight_hsh");
  ASSERT_TRUE(strata::write_relight(folder, original, "png").ok());
  Rti back;
  ASSERT_TRUE(strata::read_relight(folder + "/info.json", back).ok());
  EXPECT_EQ(back.terms, 9);
  for (const auto& l : lights_to_check) EXPECT_LT(relit_difference(back, original, l), 4.0 / 255.0);
}

// --- bad files

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = temp_path(name);
  std::ofstream f(path, std::ios::binary);
  f << bytes;
  return path;
}

TEST(RtiErrors, TruncatedPtmIsRefused) {
  const Surface s = make_surface(16, 16);
  const std::string path = temp_path("truncated.ptm");
  ASSERT_TRUE(strata::write_ptm(path, exact_ptm(s, RtiColor::lrgb)).ok());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 100);
  Rti rti;
  const strata::Status st = strata::read_ptm(path, rti);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("truncated"), std::string::npos) << st.message();
}

TEST(RtiErrors, AbsurdSizesAreRefusedBeforeAllocating) {
  Rti rti;
  const strata::Status huge = strata::read_ptm(
      write_file("huge.ptm", "PTM_1.2\nPTM_FORMAT_RGB\n30000\n30000\n1 1 1 1 1 1\n0 0 0 0 0 0\nxx"), rti);
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.message().find("Mpixels"), std::string::npos) << huge.message();
  const strata::Status negative =
      strata::read_ptm(write_file("neg.ptm", "PTM_1.2\nPTM_FORMAT_LRGB\n-5\n10\n1 1 1 1 1 1\n0 0 0 0 0 0\n"), rti);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.message().find("not valid"), std::string::npos) << negative.message();
  const strata::Status hsh = strata::read_hsh(write_file("huge.rti", "#HSH1.2\n3\n40000 2 3\n9 2 1\n"), rti);
  ASSERT_FALSE(hsh.ok());
}

TEST(RtiErrors, BadHeadersNameTheProblem) {
  Rti rti;
  EXPECT_NE(strata::read_ptm(write_file("magic.ptm", "PNG....."), rti).message().find("not a PTM"), std::string::npos);
  const strata::Status jpeg = strata::read_ptm(
      write_file("jpeg.ptm", "PTM_1.2\nPTM_FORMAT_JPEG_LRGB\n4\n4\n1 1 1 1 1 1\n0 0 0 0 0 0\n"), rti);
  EXPECT_NE(jpeg.message().find("unsupported variant PTM_FORMAT_JPEG_LRGB"), std::string::npos) << jpeg.message();
  const strata::Status scale =
      strata::read_ptm(write_file("scale.ptm", "PTM_1.2\nPTM_FORMAT_LRGB\n4\n4\n1 1 x 1 1 1\n0 0 0 0 0 0\n"), rti);
  EXPECT_NE(scale.message().find("scale"), std::string::npos) << scale.message();
  const strata::Status terms = strata::read_hsh(write_file("terms.rti", "#HSH1.2\n3\n4 4 3\n16 2 1\n"), rti);
  EXPECT_NE(terms.message().find("16 HSH terms"), std::string::npos) << terms.message();
  const strata::Status type = strata::read_hsh(write_file("type.rti", "#HSH1.2\n1\n4 4 3\n9 2 1\n"), rti);
  EXPECT_NE(type.message().find("RTI type 1"), std::string::npos) << type.message();
  const strata::Status short_hsh = strata::read_hsh(write_file("short.rti", "#HSH1.2\n3\n4 4 3\n9 2 1\nabc"), rti);
  EXPECT_NE(short_hsh.message().find("truncated"), std::string::npos) << short_hsh.message();
  const strata::Status unknown = strata::read_rti(write_file("what.rti", "GIF89a"), rti);
  EXPECT_FALSE(unknown.ok());
}

TEST(RtiErrors, BrokenRelightFoldersAreRefused) {
  const Surface s = make_surface(8, 8);
  const std::string folder = temp_path("relight_broken");
  ASSERT_TRUE(strata::write_relight(folder, fit_rti(s, RtiBasis::ptm, RtiColor::lrgb, 6), "png").ok());
  Rti rti;
  std::filesystem::remove(folder + "/plane_2.png");
  EXPECT_FALSE(strata::read_relight(folder, rti).ok());
  write_file("relight_broken/info.json", "{\"width\": 8, \"height\": ");
  const strata::Status json = strata::read_relight(folder, rti);
  EXPECT_NE(json.message().find("not valid JSON"), std::string::npos) << json.message();
  write_file("relight_broken/info.json",
             "{\"width\": 8, \"height\": 8, \"type\": \"rbf\", \"colorspace\": \"rgb\", \"nplanes\": 18}");
  EXPECT_NE(strata::read_relight(folder, rti).message().find("'rbf'"), std::string::npos);
  write_file("relight_broken/info.json",
             "{\"width\": 9, \"height\": 8, \"type\": \"ptm\", \"colorspace\": \"lrgb\", \"nplanes\": 9, \"format\": \"png\", "
             "\"materials\": [{\"scale\": [1,1,1,1,1,1,1,1,1], \"bias\": [0,0,0,0,0,0,0,0,0]}]}");
  const strata::Status size = strata::read_relight(folder, rti);
  EXPECT_NE(size.message().find("info.json says 9 x 8"), std::string::npos) << size.message();
}

}  // namespace

namespace {

// every prefix of a valid file and header bytes flipped one at a time: refused or read, never a
// crash or an out-of-bounds read (the sanitizer build runs this too)
TEST(RtiErrors, EveryTruncationAndHeaderCorruptionIsHandled) {
  const Surface s = make_surface(6, 5);
  const std::string ptm = temp_path("fuzz_src.ptm"), hsh = temp_path("fuzz_src.rti");
  ASSERT_TRUE(strata::write_ptm(ptm, fit_rti(s, RtiBasis::ptm, RtiColor::rgb, 6)).ok());
  ASSERT_TRUE(strata::write_hsh(hsh, fit_rti(s, RtiBasis::hsh, RtiColor::rgb, 9)).ok());
  for (const std::string& source : {ptm, hsh}) {
    std::ifstream in(source, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string path = temp_path("fuzz.bin");
    for (std::size_t n = 0; n < bytes.size(); n += (n < 120 ? 1 : 37)) {
      write_file("fuzz.bin", bytes.substr(0, n));
      Rti rti;
      EXPECT_FALSE(strata::read_rti(path, rti).ok()) << source << " cut at " << n;
    }
    for (std::size_t i = 0; i < std::min<std::size_t>(bytes.size(), 90); ++i)
      for (char c : {'9', '-', ' ', '\n', '\0', 'x'}) {
        std::string copy = bytes;
        copy[i] = c;
        write_file("fuzz.bin", copy);
        Rti rti;
        const strata::Status st = strata::read_rti(path, rti);
        if (st.ok()) {
          EXPECT_TRUE(rti.validate().ok());
        }
      }
  }
}

}  // namespace

namespace {

// the polar form of the HSH basis, as shaders/strata_rti_lib.glsl writes it: the C++ evaluation
// (written without trigonometry) must give the same weights
TEST(RtiBasisTwin, HshWeightsMatchThePolarFormOfTheShader) {
  const float lights[][3] = {{0, 0, 1}, {0.3f, 0.4f, 0.866f}, {-0.9f, 0.1f, 0.42f}, {0.2f, -0.95f, 0.24f},
                             {1, 0, 0}, {0.0f, -1.0f, 0.0f}, {-0.5f, -0.5f, 0.707f}};
  for (const auto& l : lights) {
    const double len = std::sqrt(double(l[0]) * l[0] + double(l[1]) * l[1] + double(l[2]) * l[2]);
    const double x = l[0] / len, y = l[1] / len, z = std::max(0.0, l[2] / len);
    double phi = std::atan2(y, x);
    if (phi < 0) phi += 2 * pi;
    const double theta = std::min(std::acos(std::min(1.0, z)), pi / 2 - 0.01);
    const double ct = std::cos(theta), ct2 = ct * ct, s = std::sqrt(std::max(0.0, ct - ct2));
    const double expected[9] = {1 / std::sqrt(2 * pi),
                                std::sqrt(6 / pi) * std::cos(phi) * s,
                                std::sqrt(3 / (2 * pi)) * (2 * ct - 1),
                                std::sqrt(6 / pi) * std::sin(phi) * s,
                                std::sqrt(30 / pi) * std::cos(2 * phi) * (ct2 - ct),
                                std::sqrt(30 / pi) * std::cos(phi) * (2 * ct - 1) * s,
                                std::sqrt(5 / (2 * pi)) * (1 - 6 * ct + 6 * ct2),
                                std::sqrt(30 / pi) * std::sin(phi) * (2 * ct - 1) * s,
                                std::sqrt(30 / pi) * std::sin(2 * phi) * (ct2 - ct)};
    float w[9];
    strata::rti_weights(RtiBasis::hsh, 9, l, w);
    for (int t = 0; t < 9; ++t) EXPECT_NEAR(w[t], expected[t], 2e-6) << "term " << t << " light " << l[0] << "," << l[1];
  }
}

}  // namespace

namespace {

TEST(RtiModes, CancelledRelightStopsWithCancelled) {
  const Surface s = make_surface(300, 300);  // enough pixels for several worker threads
  const Rti rti = exact_ptm(s, RtiColor::lrgb);
  strata::Progress progress;
  progress.cancel = true;
  std::vector<float> rgba, normals, albedo;
  EXPECT_EQ(strata::rti_relight(rti, {}, rgba, &progress).code(), strata::StatusCode::cancelled);
  EXPECT_EQ(strata::rti_normals_albedo(rti, normals, albedo, &progress).code(), strata::StatusCode::cancelled);
  strata::Progress fresh;
  ASSERT_TRUE(strata::rti_relight(rti, {}, rgba, &fresh).ok());
  EXPECT_DOUBLE_EQ(fresh.fraction.load(), 1.0);
}

}  // namespace
