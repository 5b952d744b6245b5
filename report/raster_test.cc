#include "report/raster.h"

#include <png.h>

#include <gtest/gtest.h>

#include <cmath>

namespace vigil {
namespace {

// Decodes PNG bytes with libpng's simplified reader into RGBA.
bool DecodeRgba(const std::string& bytes, int& w, int& h, std::vector<std::uint8_t>& rgba) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&img, bytes.data(), bytes.size())) return false;
  img.format = PNG_FORMAT_RGBA;
  w = static_cast<int>(img.width);
  h = static_cast<int>(img.height);
  rgba.resize(PNG_IMAGE_SIZE(img));
  return png_image_finish_read(&img, nullptr, rgba.data(), 0, nullptr) != 0;
}

TEST(RasterTest, OccupancyIsTopRowFirst) {
  OccupancyGrid g(3, 2, 0.5);
  g.set_occupied({2, 1}, true);  // top-right cell (y counts from the bottom)
  const Raster r = OccupancyRaster(g);
  ASSERT_EQ(r.pixels.size(), 3u * 2 * 3);
  EXPECT_EQ(r.pixels[(0 * 3 + 2) * 3], 64);   // image row 0 = grid row 1
  EXPECT_EQ(r.pixels[(1 * 3 + 2) * 3], 255);  // grid row 0 is free
}

TEST(RasterTest, PngRoundTrips) {
  OccupancyGrid g(4, 3, 1.0);
  g.set_occupied({0, 0}, true);  // bottom-left: image row 2
  auto png = EncodePng(OccupancyRaster(g));
  ASSERT_TRUE(png.ok()) << png.status().message();
  EXPECT_EQ(png->substr(1, 3), "PNG");
  int w = 0, h = 0;
  std::vector<std::uint8_t> px;
  ASSERT_TRUE(DecodeRgba(png.value(), w, h, px));
  EXPECT_EQ(w, 4);
  EXPECT_EQ(h, 3);
  EXPECT_EQ(px[(2 * 4 + 0) * 4], 64);
  EXPECT_EQ(px[(0 * 4 + 0) * 4], 255);
  EXPECT_EQ(px[(2 * 4 + 0) * 4 + 3], 255);  // opaque
}

TEST(RasterTest, SignalOverlayHidesWallsAndColoursByRssi) {
  OccupancyGrid g(5, 1, 1.0);
  g.set_occupied({2, 0}, true);
  SignalParams sp;
  auto computed = SignalMap::Compute(g, {0.5, 0.5}, sp);
  ASSERT_TRUE(computed.ok()) << computed.status().message();
  const SignalMap& m = computed.value();
  const Raster r = SignalRaster(m, g, HeatmapScale{}, /*overlay=*/true);
  ASSERT_EQ(r.channels, 4);
  EXPECT_EQ(r.pixels[2 * 4 + 3], 0);    // the wall is transparent
  EXPECT_EQ(r.pixels[0 * 4 + 3], 255);  // free cells are opaque
  // Nearer the source reads hotter: more red than a cell behind the wall.
  EXPECT_GT(r.pixels[0 * 4 + 0], r.pixels[4 * 4 + 0]);
  std::uint8_t hot[3], cold[3];
  HeatColour(1.0, hot);
  HeatColour(0.0, cold);
  EXPECT_EQ(hot[0], 252);
  EXPECT_EQ(cold[2], 82);
}

TEST(RasterTest, MismatchedSizeIsRefused) {
  Raster r{2, 2, 3, std::vector<std::uint8_t>(5)};
  EXPECT_FALSE(EncodePng(r).ok());
}

}  // namespace
}  // namespace vigil
