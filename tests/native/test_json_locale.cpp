// The files we write for other programs (report.json, relight's info.json, the PTM header) hold
// numbers that must read back the same under any C locale. Blender sets LC_NUMERIC from the
// user's environment on some systems, and printf then writes "0,36": invalid JSON, and a PTM
// header other viewers misread. These tests write and read under a comma-decimal locale.
#include <gtest/gtest.h>

#include <clocale>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "strata/print_export.hpp"
#include "strata/rti.hpp"
#include "test_rti_fixtures.hpp"

namespace {

namespace fs = std::filesystem;

// sets a comma-decimal LC_NUMERIC for one test and gives the old one back
class CommaDecimalLocale : public ::testing::Test {
protected:
  void SetUp() override {
    previous_ = std::setlocale(LC_NUMERIC, nullptr);
    const char* set = nullptr;
    for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"})
      if ((set = std::setlocale(LC_NUMERIC, name))) break;
    // setup.sh generates de_DE.UTF-8: without it this test would prove nothing, so it fails
    ASSERT_NE(set, nullptr) << "no comma-decimal locale is installed (scripts/setup.sh generates de_DE.UTF-8)";
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.2f", 0.5);
    ASSERT_STREQ(buf, "0,50") << "the locale " << set << " does not write a decimal comma";
  }
  void TearDown() override { std::setlocale(LC_NUMERIC, previous_.c_str()); }

private:
  std::string previous_;
};

std::string read_text(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

using CommaLocaleJson = CommaDecimalLocale;

TEST_F(CommaLocaleJson, ReportJsonIsValidAndKeepsEveryNumberExactly) {
  strata::PrintReport report;
  report.unit_scale_mm = 1000.0;
  report.inset = 0.35;
  report.seconds = 1.0 / 3.0;
  report.windows = {"Window \"front\"", "Fenster\tzwei"};  // a quote and a tab must be escaped
  report.files = {"Shell.stl", "report.json"};
  report.timings = {{"clip", 0.125}, {"write", 2.5e-7}};
  report.notes = {"Sch\xc3\xa4" "del"};  // UTF-8 kept as it is
  strata::LayerReport layer;
  layer.name = "Sch\xc3\xa4" "del";
  layer.bbox_min_mm = {-12.345678901234, 0.1, 1e-9};
  layer.bbox_max_mm = {12.5, std::numeric_limits<double>::quiet_NaN(), 3.0};
  layer.triangles_in = 1234567;
  report.layers.push_back(layer);

  const std::string text = strata::report_json(report);
  EXPECT_EQ(text.find("0,35"), std::string::npos) << text;
  const auto json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(json.is_discarded()) << "report.json is not valid JSON under a comma locale:\n" << text;
  EXPECT_EQ(json["inset"].get<double>(), 0.35);
  EXPECT_EQ(json["seconds"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(json["timings_s"]["write"].get<double>(), 2.5e-7);
  EXPECT_EQ(json["windows"][0].get<std::string>(), "Window \"front\"");
  EXPECT_EQ(json["windows"][1].get<std::string>(), "Fenster\tzwei");
  const auto& l = json["layers"][0];
  EXPECT_EQ(l["name"].get<std::string>(), "Sch\xc3\xa4" "del");
  EXPECT_EQ(l["triangles_in"].get<long>(), 1234567);
  EXPECT_EQ(l["bbox_mm"]["min"][0].get<double>(), -12.345678901234);
  EXPECT_EQ(l["bbox_mm"]["min"][2].get<double>(), 1e-9);
  EXPECT_TRUE(l["bbox_mm"]["max"][1].is_null()) << "a NaN is written as null, never as 'nan'";
}

TEST_F(CommaLocaleJson, AnInvalidUtf8NameStillGivesValidJson) {
  strata::PrintReport report;
  strata::LayerReport layer;
  layer.name = "broken \xff name";
  report.layers.push_back(layer);
  const auto json = nlohmann::json::parse(strata::report_json(report), nullptr, false);
  ASSERT_FALSE(json.is_discarded());
  EXPECT_EQ(json["layers"][0]["name"].get<std::string>(), "broken \xef\xbf\xbd name");  // U+FFFD
}

TEST_F(CommaLocaleJson, RelightInfoJsonRoundTripsScaleAndBiasExactly) {
  const rti_test::Surface s = rti_test::make_surface(16, 12);
  const strata::Rti original = rti_test::fit_rti(s, strata::RtiBasis::ptm, strata::RtiColor::lrgb, 6);
  const std::string folder = rti_test::temp_path("relight_comma_locale");
  ASSERT_TRUE(strata::write_relight(folder, original, "png").ok());

  const std::string text = read_text(fs::path(folder) / "info.json");
  const auto info = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(info.is_discarded()) << "info.json is not valid JSON under a comma locale:\n" << text;
  const auto& scale = info["materials"][0]["scale"];
  ASSERT_EQ(scale.size(), 9u);
  for (const auto& v : scale) EXPECT_GT(v.get<double>(), 0.0);

  strata::Rti back;
  const strata::Status st = strata::read_relight(folder, back);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(back.width, 16);
  EXPECT_EQ(back.height, 12);
  for (const auto& l : rti_test::lights_to_check)
    EXPECT_LT(rti_test::relit_difference(back, original, l), 3.0 / 255.0);
}

TEST_F(CommaLocaleJson, PtmHeaderScalesUseADecimalPoint) {
  const rti_test::Surface s = rti_test::make_surface(8, 8);
  const strata::Rti original = rti_test::fit_rti(s, strata::RtiBasis::ptm, strata::RtiColor::lrgb, 6);
  const std::string path = rti_test::temp_path("comma_locale.ptm");
  ASSERT_TRUE(strata::write_ptm(path, original).ok());
  const std::string bytes = read_text(path);
  // header: PTM_1.2, format, width, height, then the six scales on line 5
  std::size_t at = 0;
  for (int line = 0; line < 4; ++line) at = bytes.find('\n', at) + 1;
  const std::string scales = bytes.substr(at, bytes.find('\n', at) - at);
  EXPECT_EQ(scales.find(','), std::string::npos) << scales;
  EXPECT_NE(scales.find('.'), std::string::npos) << scales;
  strata::Rti back;
  const strata::Status st = strata::read_ptm(path, back);
  ASSERT_TRUE(st.ok()) << st.message();
  for (const auto& l : rti_test::lights_to_check)
    EXPECT_LT(rti_test::relit_difference(back, original, l), 3.0 / 255.0);
}

}  // namespace
