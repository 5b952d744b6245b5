#include "report/raster.h"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace vigil {

void HeatColour(double t, std::uint8_t rgb[3]) {
  static constexpr std::array<std::array<double, 3>, 5> stops = {
      {{20, 24, 82}, {120, 28, 109}, {214, 48, 49}, {250, 142, 30}, {252, 240, 170}}};
  t = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - i;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = static_cast<std::uint8_t>(std::lround(stops[i][c] * (1 - f) + stops[i + 1][c] * f));
  }
}

Raster OccupancyRaster(const OccupancyGrid& grid) {
  Raster r{grid.width(), grid.height(), 3, {}};
  r.pixels.resize(static_cast<std::size_t>(r.width) * r.height * 3);
  for (int row = 0; row < r.height; ++row) {
    const int y = r.height - 1 - row;
    for (int x = 0; x < r.width; ++x) {
      const std::uint8_t v = grid.occupied({x, y}) ? 64 : 255;
      std::uint8_t* px = &r.pixels[(static_cast<std::size_t>(row) * r.width + x) * 3];
      px[0] = px[1] = px[2] = v;
    }
  }
  return r;
}

Raster SignalRaster(const SignalMap& map, const OccupancyGrid& grid, const HeatmapScale& scale, bool overlay) {
  const int ch = overlay ? 4 : 3;
  Raster r{grid.width(), grid.height(), ch, {}};
  r.pixels.assign(static_cast<std::size_t>(r.width) * r.height * ch, 0);
  const double span = scale.hi_dbm - scale.lo_dbm;
  for (int row = 0; row < r.height; ++row) {
    const int y = r.height - 1 - row;
    for (int x = 0; x < r.width; ++x) {
      std::uint8_t* px = &r.pixels[(static_cast<std::size_t>(row) * r.width + x) * ch];
      const Cell c{x, y};
      const float v = map.rssi(c);
      if (std::isnan(v)) continue;  // a wall: black, or transparent
      if (!overlay && c == map.source_cell()) {
        px[0] = px[1] = px[2] = 255;
        continue;
      }
      HeatColour((v - scale.lo_dbm) / span, px);
      if (overlay) px[3] = 255;
    }
  }
  return r;
}

namespace {

void AppendBytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}

void NoFlush(png_structp) {}

}  // namespace

Result<std::string> EncodePng(const Raster& raster) {
  const int types[] = {0, PNG_COLOR_TYPE_GRAY, 0, PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
  if (raster.width <= 0 || raster.height <= 0 || raster.channels < 1 || raster.channels > 4 ||
      raster.channels == 2 ||
      raster.pixels.size() != static_cast<std::size_t>(raster.width) * raster.height * raster.channels) {
    return Status::InvalidArgument("png: the raster's size does not match its pixels");
  }
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return Status::IoError("png: libpng could not start");
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return Status::IoError("png: libpng failed while encoding");
  }
  png_set_write_fn(png, &out, AppendBytes, NoFlush);
  png_set_IHDR(png, info, raster.width, raster.height, 8, types[raster.channels], PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const std::size_t stride = static_cast<std::size_t>(raster.width) * raster.channels;
  for (int row = 0; row < raster.height; ++row) {
    png_write_row(png, const_cast<png_bytep>(&raster.pixels[row * stride]));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace vigil
