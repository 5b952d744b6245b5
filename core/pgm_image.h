// PgmImage: a greyscale Netpbm image, binary (P5) or plain (P2).
//
// ROS map_server maps store their occupancy as PGM. The parser works on the
// file's bytes already in memory (the core does no I/O); `source` is the file
// name used in error messages. Header comments ('#' to end of line) are
// accepted anywhere in the header, as the Netpbm spec allows. Pixels are kept
// top row first, as in the file.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace vigil {

struct PgmImage {
  int width = 0;
  int height = 0;
  int maxval = 255;
  std::vector<std::uint16_t> pixels;  // width * height, top row first

  std::uint16_t at(int col, int row_from_top) const {
    return pixels[static_cast<std::size_t>(row_from_top) * width + col];
  }
};

// Errors name `source` and, for header and P2 problems, the line.
Result<PgmImage> ParsePgm(std::string_view bytes, const std::string& source);

}  // namespace vigil
