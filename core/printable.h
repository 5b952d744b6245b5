// Text that came from someone else (a sweep's or a worker's name) and ends
// up on a terminal: control characters in it are instructions to the
// terminal (ESC [2J clears the screen, U+202E turns the rest of the line
// around, NUL cuts it short). Names refuse them (FirstControl), and the
// CLI prints whatever it did not check itself through TerminalSafe.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace vigil {

namespace printable_detail {

// The code point at text[i] and its length in bytes; length 0 when the
// bytes there are not UTF-8.
inline std::pair<std::uint32_t, std::size_t> Decode(std::string_view text, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return {c, 1};
  std::size_t n = c >= 0xF0 && c <= 0xF4 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 && c < 0xE0 ? 2 : 0;
  if (n == 0 || i + n > text.size()) return {0, 0};
  std::uint32_t cp = c & (n == 2 ? 0x1F : n == 3 ? 0x0F : 0x07);
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xC0) != 0x80) return {0, 0};
    cp = (cp << 6) | (b(k) & 0x3F);
  }
  const bool overlong = (n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF));
  if (overlong || (cp >= 0xD800 && cp <= 0xDFFF)) return {0, 0};
  return {cp, n};
}

inline bool IsControl(std::uint32_t cp) {
  return cp < 0x20 || (cp >= 0x7F && cp <= 0x9F) ||  // C0 (NUL, ESC, CR, ...), DEL, C1
         cp == 0x200E || cp == 0x200F ||              // left-to-right / right-to-left marks
         (cp >= 0x2028 && cp <= 0x202E) ||            // line and paragraph separators, bidi embeddings
         (cp >= 0x2066 && cp <= 0x2069);              // bidi isolates
}

}  // namespace printable_detail

// The first control character of `text` as "U+001B", or "" when it has
// none. Bytes that are not UTF-8 are not judged here (the JSON parser
// refuses those already).
inline std::string FirstControl(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    auto [cp, n] = printable_detail::Decode(text, i);
    if (n == 0) {
      ++i;
      continue;
    }
    if (printable_detail::IsControl(cp)) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(cp));
      return buf;
    }
    i += n;
  }
  return "";
}

// `text` with each control character written as \u{1B} and each byte that
// is not UTF-8 as \xFF, and backslashes doubled, so that the escapes are
// unambiguous: safe to print on a terminal. With `keep_newlines`, '\n'
// stays (a multi-line error message).
inline std::string TerminalSafe(std::string_view text, bool keep_newlines = false) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    auto [cp, n] = printable_detail::Decode(text, i);
    char buf[16];
    if (n == 0) {
      std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(static_cast<unsigned char>(text[i])));
      out += buf;
      ++i;
      continue;
    }
    if (printable_detail::IsControl(cp) && !(keep_newlines && cp == '\n')) {
      std::snprintf(buf, sizeof buf, "\\u{%X}", static_cast<unsigned>(cp));
      out += buf;
    } else if (cp == '\\') {
      out += "\\\\";
    } else {
      out.append(text.substr(i, n));
    }
    i += n;
  }
  return out;
}

}  // namespace vigil
