#include "core/pgm_image.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>

namespace vigil {
namespace {

// Reads whitespace-separated tokens, skipping '#' comments, tracking lines.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view s) : s_(s) {}

  // Next token; empty at end of input.
  std::string_view Next() {
    SkipSpaceAndComments();
    std::size_t start = pos_;
    while (pos_ < s_.size() && !std::isspace(Byte(pos_)) && s_[pos_] != '#') ++pos_;
    return s_.substr(start, pos_ - start);
  }
  int line() const { return line_; }
  std::size_t pos() const { return pos_; }

  // After the maxval: exactly one whitespace byte precedes binary data.
  bool ConsumeSingleWhitespace() {
    if (pos_ >= s_.size() || !std::isspace(Byte(pos_))) return false;
    ++pos_;
    return true;
  }

 private:
  unsigned char Byte(std::size_t i) const { return static_cast<unsigned char>(s_[i]); }
  void SkipSpaceAndComments() {
    while (pos_ < s_.size()) {
      if (s_[pos_] == '\n') {
        ++line_;
        ++pos_;
      } else if (std::isspace(Byte(pos_))) {
        ++pos_;
      } else if (s_[pos_] == '#') {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

bool ParseInt(std::string_view tok, long long& out) {
  if (tok.empty()) return false;
  auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return ec == std::errc() && p == tok.data() + tok.size();
}

}  // namespace

Result<PgmImage> ParsePgm(std::string_view bytes, const std::string& source) {
  auto err = [&](int line, const std::string& what) {
    return Status::InvalidArgument(source + ":" + std::to_string(line) + ": " + what);
  };
  if (bytes.empty()) return Status::InvalidArgument(source + ": empty file, expected a PGM image");
  Tokenizer tok(bytes);
  std::string_view magic = tok.Next();
  if (magic != "P5" && magic != "P2") {
    return err(1, "unsupported image format '" + std::string(magic.substr(0, 8)) +
                      "': expected a PGM image (magic number P5 or P2)");
  }
  const bool binary = magic == "P5";

  long long header[3];
  const char* names[3] = {"width", "height", "maxval"};
  for (int i = 0; i < 3; ++i) {
    std::string_view t = tok.Next();
    if (t.empty()) return err(tok.line(), std::string("truncated header: missing ") + names[i]);
    if (!ParseInt(t, header[i]) || header[i] <= 0) {
      return err(tok.line(), std::string("bad ") + names[i] + " '" + std::string(t) +
                                 "': expected a positive integer");
    }
  }
  if (header[2] > 65535) return err(tok.line(), "maxval " + std::to_string(header[2]) + " exceeds 65535");
  // 32767 a side: the planner's jump table holds distances in 16 bits.
  if (header[0] > 32767 || header[1] > 32767 || header[0] * header[1] > 400'000'000LL) {
    return err(tok.line(), "image of " + std::to_string(header[0]) + " x " +
                               std::to_string(header[1]) + " pixels is too large");
  }

  PgmImage img;
  img.width = static_cast<int>(header[0]);
  img.height = static_cast<int>(header[1]);
  img.maxval = static_cast<int>(header[2]);
  const std::size_t n = static_cast<std::size_t>(img.width) * img.height;
  // The pixels are allocated only as far as the bytes present can fill
  // them: a 20-byte header must not claim 800 MB (found by fuzz/pgm_fuzz.cc).

  if (binary) {
    if (!tok.ConsumeSingleWhitespace()) {
      return err(tok.line(), "truncated header: no whitespace after maxval");
    }
    const std::size_t bpp = img.maxval > 255 ? 2 : 1;
    const std::size_t have = bytes.size() - tok.pos();
    if (have < n * bpp) {
      return Status::InvalidArgument(source + ": truncated pixel data: expected " +
                                     std::to_string(n * bpp) + " bytes for " +
                                     std::to_string(img.width) + " x " +
                                     std::to_string(img.height) + " pixels, found " +
                                     std::to_string(have));
    }
    img.pixels.resize(n);
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + tok.pos());
    for (std::size_t i = 0; i < n; ++i) {
      std::uint16_t v = bpp == 1 ? p[i] : static_cast<std::uint16_t>(p[2 * i] << 8 | p[2 * i + 1]);
      if (v > img.maxval) {
        return Status::InvalidArgument(source + ": pixel " + std::to_string(i) + " has value " +
                                       std::to_string(v) + " above maxval " +
                                       std::to_string(img.maxval));
      }
      img.pixels[i] = v;
    }
  } else {
    img.pixels.reserve(std::min(n, (bytes.size() - tok.pos()) / 2 + 1));  // a value and a separator
    for (std::size_t i = 0; i < n; ++i) {
      std::string_view t = tok.Next();
      if (t.empty()) {
        return err(tok.line(), "truncated pixel data: expected " + std::to_string(n) +
                                   " values, found " + std::to_string(i));
      }
      long long v;
      if (!ParseInt(t, v) || v < 0 || v > img.maxval) {
        return err(tok.line(), "bad pixel value '" + std::string(t.substr(0, 16)) +
                                   "': expected an integer in 0.." + std::to_string(img.maxval));
      }
      img.pixels.push_back(static_cast<std::uint16_t>(v));
    }
  }
  return img;
}

}  // namespace vigil
