#include "client/heatmap_image.h"

#include <png.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

namespace vigil {
namespace {

struct Rgb {
  std::uint8_t r, g, b;
};

// A dark-to-bright ramp (deep blue, purple, red, orange, pale yellow): strong
// signal reads as hot, as in the paper's figure.
Rgb Ramp(double t) {
  static constexpr std::array<std::array<double, 3>, 5> stops = {{
      {20, 24, 82}, {120, 28, 109}, {214, 48, 49}, {250, 142, 30}, {252, 240, 170}}};
  t = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - i;
  auto mix = [&](int c) {
    return static_cast<std::uint8_t>(std::lround(stops[i][c] * (1 - f) + stops[i + 1][c] * f));
  };
  return {mix(0), mix(1), mix(2)};
}

double Normalised(float v, const HeatmapScale& s) { return (v - s.lo_dbm) / (s.hi_dbm - s.lo_dbm); }

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

Status IoErr(const std::string& path) {
  return Status::IoError(path + ": cannot write: " + std::strerror(errno));
}

}  // namespace

Status WriteHeatmap(const SignalMap& map, const OccupancyGrid& grid, const HeatmapScale& scale,
                    const std::string& path) {
  const bool png = EndsWith(path, ".png");
  if (!png && !EndsWith(path, ".pgm")) {
    return Status::InvalidArgument("--out " + path + ": the file name must end in .png or .pgm");
  }
  if (!(scale.hi_dbm > scale.lo_dbm)) {
    return Status::InvalidArgument("the heat-map scale needs --max-dbm above --min-dbm");
  }
  const int w = grid.width(), h = grid.height();
  const int channels = png ? 3 : 1;
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(w) * h * channels);
  for (int row = 0; row < h; ++row) {
    const int y = h - 1 - row;  // images are top row first
    for (int x = 0; x < w; ++x) {
      std::uint8_t* px = &pixels[(static_cast<std::size_t>(row) * w + x) * channels];
      const Cell c{x, y};
      const float v = map.rssi(c);
      if (png) {
        Rgb rgb{0, 0, 0};
        if (c == map.source_cell()) {
          rgb = {255, 255, 255};
        } else if (!std::isnan(v)) {
          rgb = Ramp(Normalised(v, scale));
        }
        px[0] = rgb.r;
        px[1] = rgb.g;
        px[2] = rgb.b;
      } else {
        // 0 for walls; free cells 1..255 from weak to strong.
        px[0] = std::isnan(v) ? 0
                              : static_cast<std::uint8_t>(1 + std::lround(254 * std::clamp(
                                                                  Normalised(v, scale), 0.0, 1.0)));
      }
    }
  }

  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
  if (!f) return IoErr(path);
  if (!png) {
    std::fprintf(f.get(), "P5\n# vigil signal heat map, %.1f..%.1f dBm\n%d %d\n255\n",
                 scale.lo_dbm, scale.hi_dbm, w, h);
    if (std::fwrite(pixels.data(), 1, pixels.size(), f.get()) != pixels.size()) return IoErr(path);
    return std::fflush(f.get()) == 0 ? Status::Ok() : IoErr(path);
  }
  png_structp png_ptr = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png_ptr) return Status::IoError(path + ": libpng could not start");
  png_infop info = png_create_info_struct(png_ptr);
  if (!info || setjmp(png_jmpbuf(png_ptr))) {
    png_destroy_write_struct(&png_ptr, info ? &info : nullptr);
    return Status::IoError(path + ": libpng failed while writing");
  }
  png_init_io(png_ptr, f.get());
  png_set_IHDR(png_ptr, info, w, h, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png_ptr, info);
  for (int row = 0; row < h; ++row) {
    png_write_row(png_ptr, &pixels[static_cast<std::size_t>(row) * w * 3]);
  }
  png_write_end(png_ptr, nullptr);
  png_destroy_write_struct(&png_ptr, &info);
  return std::fflush(f.get()) == 0 ? Status::Ok() : IoErr(path);
}

Status WriteSignalCsv(const SignalMap& map, const OccupancyGrid& grid,
                      const std::string& header_comment, const std::string& path) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "w"));
  if (!f) return IoErr(path);
  std::fputs(header_comment.c_str(), f.get());
  const int w = grid.width();
  std::string line;
  for (int y = grid.height() - 1; y >= 0; --y) {
    line.clear();
    for (int x = 0; x < w; ++x) {
      if (x) line += ',';
      const float v = map.rssi({x, y});
      if (!std::isnan(v)) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.4f", v);
        line += buf;
      }
    }
    line += '\n';
    if (std::fputs(line.c_str(), f.get()) < 0) return IoErr(path);
  }
  return std::fflush(f.get()) == 0 ? Status::Ok() : IoErr(path);
}

}  // namespace vigil
