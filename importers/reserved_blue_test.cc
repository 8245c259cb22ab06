#include "importers/reserved_blue.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "importers/image_io.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
constexpr int kSize = 128;
constexpr double kRadius = 24.0;

// A photo with texture (a brick-like pattern), a band of blue sky, a band of ultramarine paint
// and a disk painted reserved blue in the middle.
Image8 TestPhoto() {
  Image8 photo(kSize, kSize, 3);
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      uint8_t* rgb = &photo.data[(static_cast<size_t>(y) * kSize + x) * 3];
      const int noise = static_cast<int>((x * 7919 + y * 104729) % 23) - 11;
      if (y < 24) {  // sky: a gradient of light blue
        rgb[0] = static_cast<uint8_t>(90 + y * 2 + noise / 2);
        rgb[1] = static_cast<uint8_t>(150 + y + noise / 2);
        rgb[2] = static_cast<uint8_t>(215 + y / 2);
      } else if (y >= kSize - 24) {  // a wall painted ultramarine
        rgb[0] = static_cast<uint8_t>(30 + noise);
        rgb[1] = static_cast<uint8_t>(50 + noise);
        rgb[2] = static_cast<uint8_t>(150 + noise);
      } else {  // bricks and mortar
        const bool mortar = y % 12 < 2 || (x + (y / 12 % 2) * 12) % 24 < 2;
        rgb[0] = static_cast<uint8_t>((mortar ? 200 : 150) + noise);
        rgb[1] = static_cast<uint8_t>((mortar ? 195 : 80) + noise);
        rgb[2] = static_cast<uint8_t>((mortar ? 185 : 60) + noise);
      }
      if (std::hypot(x - kSize / 2.0, y - kSize / 2.0) <= kRadius) {
        rgb[0] = 0;
        rgb[1] = 0;
        rgb[2] = 255;
      }
    }
  }
  return photo;
}

fs::path Write(const Image8& photo, const std::string& name, int quality, const std::string& subsampling) {
  const fs::path path = fs::temp_directory_path() / ("vdtm_blue_" + std::to_string(::getpid()) + "_" + name);
  auto out = OIIO::ImageOutput::create(path.string());
  EXPECT_TRUE(out);
  OIIO::ImageSpec spec(photo.width, photo.height, 3, OIIO::TypeDesc::UINT8);
  if (quality > 0) {
    spec.attribute("Compression", "jpeg:" + std::to_string(quality));
    spec.attribute("jpeg:subsampling", subsampling);
  }
  EXPECT_TRUE(out->open(path.string(), spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, photo.data.data()));
  out->close();
  return path;
}

struct Counts {
  int inside = 0, inside_masked = 0;  // pixels of the painted disk
  int far_masked = 0;                 // masked pixels more than dilation + 1 outside it
  int sky_or_paint_masked = 0;
};

Counts Score(const std::vector<uint8_t>& mask) {
  Counts c;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const bool masked = !mask.empty() && mask[static_cast<size_t>(y) * kSize + x];
      const double r = std::hypot(x - kSize / 2.0, y - kSize / 2.0);
      if (r <= kRadius) {
        ++c.inside;
        c.inside_masked += masked;
      } else if (r > kRadius + kLossyDilation + 1.5) {
        c.far_masked += masked;
      }
      if ((y < 24 || y >= kSize - 24) && masked) ++c.sky_or_paint_masked;
    }
  }
  return c;
}

TEST(ReservedBlue, JpegAtEveryQualityAndSubsampling) {
  const Image8 photo = TestPhoto();
  for (const int quality : {75, 90, 95}) {
    for (const std::string subsampling : {"4:4:4", "4:2:0"}) {
      const fs::path path = Write(photo, "q" + std::to_string(quality) + ".jpg", quality, subsampling);
      ASSERT_TRUE(IsLossyImageFile(path));
      const Image8 decoded = ReadImageSrgb8(path);
      // The exact test finds (almost) nothing of the painted disk.
      const Counts exact = Score(ReservedBlueMask(decoded, false));
      const Counts tolerant = Score(ReservedBlueMask(decoded, true));
      SCOPED_TRACE("quality " + std::to_string(quality) + " " + subsampling);
      EXPECT_EQ(tolerant.inside_masked, tolerant.inside);
      EXPECT_EQ(tolerant.far_masked, 0);
      EXPECT_EQ(tolerant.sky_or_paint_masked, 0);
      EXPECT_LT(exact.inside_masked, exact.inside / 2);  // why the tolerance exists
      fs::remove(path);
    }
  }
}

TEST(ReservedBlue, LosslessFilesKeepTheExactTest) {
  const Image8 photo = TestPhoto();
  const fs::path path = Write(photo, "lossless.png", 0, "");
  EXPECT_FALSE(IsLossyImageFile(path));
  const Counts c = Score(ReservedBlueMask(ReadImageSrgb8(path), IsLossyImageFile(path)));
  EXPECT_EQ(c.inside_masked, c.inside);
  EXPECT_EQ(c.far_masked, 0);
  fs::remove(path);
}

TEST(ReservedBlue, SkyAndBluePaintAreNeverMasked) {
  // A whole photo of sky and of saturated blue paint, as JPEG: nothing is masked.
  Image8 photo(64, 64, 3);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      uint8_t* rgb = &photo.data[(static_cast<size_t>(y) * 64 + x) * 3];
      if (x < 32) {  // deep evening sky
        rgb[0] = static_cast<uint8_t>(40 + y / 2);
        rgb[1] = static_cast<uint8_t>(90 + y);
        rgb[2] = static_cast<uint8_t>(200 + y / 3);
      } else {  // a blue-painted door, shaded
        rgb[0] = static_cast<uint8_t>(10 + (x + y) % 9);
        rgb[1] = static_cast<uint8_t>(40 + (x * y) % 13);
        rgb[2] = static_cast<uint8_t>(170 + y / 2);
      }
    }
  }
  const fs::path path = Write(photo, "sky.jpg", 90, "4:2:0");
  EXPECT_TRUE(ReservedBlueMask(ReadImageSrgb8(path), true).empty());
  fs::remove(path);
}

}  // namespace
}  // namespace vdtm
