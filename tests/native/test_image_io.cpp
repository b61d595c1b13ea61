#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "strata/image_io.hpp"

namespace {

std::filesystem::path temp_file(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / "strata_image_io_test";
  std::filesystem::create_directories(dir);
  return dir / name;
}

TEST(ImageIO, PngRoundTripKeepsStraightAlphaBytesAndBottomRowFirstOrder) {
  strata::ImageRGBA8 image;
  image.width = 3;
  image.height = 2;
  image.pixels.assign(3 * 2 * 4, 0);
  image.texel(0, 0)[0] = 255;  // bottom-left red, opaque
  image.texel(0, 0)[3] = 255;
  image.texel(2, 1)[1] = 200;  // top-right green, alpha 7
  image.texel(2, 1)[3] = 7;
  const auto path = temp_file("round trip.png").string();
  ASSERT_TRUE(strata::write_image_rgba8(path, image).ok());

  strata::ImageFile file;
  ASSERT_TRUE(strata::read_image(path, file).ok());
  EXPECT_EQ(file.width, 3);
  EXPECT_EQ(file.height, 2);
  EXPECT_EQ(file.channels, 4);
  EXPECT_EQ(file.bits_per_channel, 8);
  EXPECT_FLOAT_EQ(file.rgba[0], 1.0f);
  EXPECT_FLOAT_EQ(file.rgba[3], 1.0f);
  const float* top_right = file.rgba.data() + (1 * 3 + 2) * 4;
  EXPECT_NEAR(top_right[1] * 255.0f, 200.0f, 1e-3);
  EXPECT_NEAR(top_right[3] * 255.0f, 7.0f, 1e-3);

  // a fully transparent white texel (the print export's window colour) stays white
  image.pixels.assign(3 * 2 * 4, 255);
  image.texel(1, 0)[3] = 0;
  ASSERT_TRUE(strata::write_image_rgba8(path, image).ok());
  ASSERT_TRUE(strata::read_image(path, file).ok());
  const float* window = file.rgba.data() + 1 * 4;
  EXPECT_FLOAT_EQ(window[0], 1.0f);
  EXPECT_FLOAT_EQ(window[3], 0.0f);
}

TEST(ImageIO, CorruptPngIsAClearIoErrorNotACrash) {
  const auto path = temp_file("corrupt.png").string();
  {
    std::ofstream f(path, std::ios::binary);
    f << "\x89PNG\r\n\x1a\n" << "this is not a png body";
  }
  strata::ImageFile file;
  const strata::Status s = strata::read_image(path, file);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), strata::StatusCode::io_error);
  EXPECT_NE(s.message().find("corrupt.png"), std::string::npos) << s.message();
}

TEST(ImageIO, RefusesEmptyAndAbsurdSizesBeforeAllocating) {
  EXPECT_EQ(strata::check_image_size(0, 5, "x").code(), strata::StatusCode::invalid_input);
  const strata::Status s = strata::check_image_size(65536, 65536, "texture");
  EXPECT_EQ(s.code(), strata::StatusCode::out_of_memory);
  EXPECT_NE(s.message().find("16.0 GiB"), std::string::npos) << s.message();
}

TEST(ImageIO, EightBitFilesReadAsTheirBytesInTheOrderAndChannelsOfTheFloatRead) {
  // RGBA, RGB, grey and grey + alpha files: the bytes, bottom row first, rgb spread and alpha
  // 255 where the file has none, are the float read's values x 255
  const int w = 5, h = 3;
  for (const int channels : {4, 3, 1, 2}) {
    const auto path = temp_file("bytes " + std::to_string(channels) + ".png").string();
    {
      std::vector<uint8_t> file(std::size_t(w) * h * channels);
      for (std::size_t i = 0; i < file.size(); ++i) file[i] = uint8_t(i * 53 % 256);
      auto out = OIIO::ImageOutput::create(path);
      ASSERT_TRUE(out);
      OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
      spec.attribute("oiio:UnassociatedAlpha", 1);
      ASSERT_TRUE(out->open(path, spec));
      ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, file.data()));
      ASSERT_TRUE(out->close());
    }
    strata::ImageFile header, floats;
    ASSERT_TRUE(strata::read_image_info(path, header).ok());
    ASSERT_TRUE(strata::read_image(path, floats).ok());
    std::vector<uint8_t> bytes(std::size_t(w) * h * 4, 7);
    ASSERT_TRUE(strata::read_image_rgba8(path, header, bytes.data()).ok()) << channels;
    for (std::size_t i = 0; i < bytes.size(); ++i)
      ASSERT_EQ(bytes[i], uint8_t(std::lround(floats.rgba[i] * 255.0f))) << channels << " channels, value " << i;
  }
  // a 16-bit file is refused by name (its bytes would lose what it holds)
  const auto deep = temp_file("deep.png").string();
  {
    std::vector<uint16_t> file(std::size_t(w) * h * 4, 40000);
    auto out = OIIO::ImageOutput::create(deep);
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(out->open(deep, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, file.data()));
    ASSERT_TRUE(out->close());
  }
  strata::ImageFile header;
  ASSERT_TRUE(strata::read_image_info(deep, header).ok());
  std::vector<uint8_t> bytes(std::size_t(w) * h * 4);
  const strata::Status refused = strata::read_image_rgba8(deep, header, bytes.data());
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("16-bit"), std::string::npos) << refused.message();
}

}  // namespace
