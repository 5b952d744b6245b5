#include "client/heatmap_image.h"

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
  std::unique_ptr<std::FILE, FileCloser> f;
  if (png) {
    auto bytes = EncodePng(SignalRaster(map, grid, scale, /*overlay=*/false));
    if (!bytes.ok()) return Status::IoError(path + ": " + bytes.status().message());
    f.reset(std::fopen(path.c_str(), "wb"));
    if (!f || std::fwrite(bytes->data(), 1, bytes->size(), f.get()) != bytes->size()) return IoErr(path);
    return std::fflush(f.get()) == 0 ? Status::Ok() : IoErr(path);
  }
  const int w = grid.width(), h = grid.height();
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(w) * h);
  for (int row = 0; row < h; ++row) {
    const int y = h - 1 - row;  // images are top row first
    for (int x = 0; x < w; ++x) {
      const float v = map.rssi({x, y});
      // 0 for walls; free cells 1..255 from weak to strong.
      pixels[static_cast<std::size_t>(row) * w + x] =
          std::isnan(v) ? 0
                        : static_cast<std::uint8_t>(1 + std::lround(254 * std::clamp(Normalised(v, scale), 0.0, 1.0)));
    }
  }
  f.reset(std::fopen(path.c_str(), "wb"));
  if (!f) return IoErr(path);
  std::fprintf(f.get(), "P5\n# vigil signal heat map, %.1f..%.1f dBm\n%d %d\n255\n", scale.lo_dbm, scale.hi_dbm, w, h);
  if (std::fwrite(pixels.data(), 1, pixels.size(), f.get()) != pixels.size()) return IoErr(path);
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
