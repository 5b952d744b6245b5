// Text that came from someone else (a sweep's or a worker's name) and ends
// up on a terminal: control characters in it are instructions to the
// terminal (ESC [2J clears the screen, U+202E turns the rest of the line
// around, NUL cuts it short), and invisible format characters (U+200B,
// U+FEFF, U+061C, ...) make two names that look the same differ. Names
// refuse both (FirstControl), free text the C0 and C1 controls but for
// lines and tabs (FirstControlInText), and the CLI prints whatever it did
// not check itself through TerminalSafe.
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

inline bool IsC0C1(std::uint32_t cp) { return cp < 0x20 || (cp >= 0x7F && cp <= 0x9F); }  // and DEL

// Unicode's general category Cf (format characters: invisible, they change
// how the text around them shows), as of Unicode 15.0: soft hyphen, the
// Arabic and Syriac number signs and letter mark, the Mongolian vowel
// separator, zero-width space and joiners, direction marks, embeddings and
// isolates, word joiner and invisible operators, the BOM, interlinear
// annotation, and the tags and shorthand format controls of the planes
// beyond the first.
inline bool IsFormat(std::uint32_t cp) {
  static constexpr std::uint32_t kRanges[][2] = {
      {0x00AD, 0x00AD},   {0x0600, 0x0605},   {0x061C, 0x061C},   {0x06DD, 0x06DD},   {0x070F, 0x070F},
      {0x0890, 0x0891},   {0x08E2, 0x08E2},   {0x180E, 0x180E},   {0x200B, 0x200F},   {0x202A, 0x202E},
      {0x2060, 0x2064},   {0x2066, 0x206F},   {0xFEFF, 0xFEFF},   {0xFFF9, 0xFFFB},   {0x110BD, 0x110BD},
      {0x110CD, 0x110CD}, {0x13430, 0x1343F}, {0x1BCA0, 0x1BCA3}, {0x1D173, 0x1D17A}, {0xE0001, 0xE0001},
      {0xE0020, 0xE007F},
  };
  for (const auto& r : kRanges) {
    if (cp < r[0]) return false;
    if (cp <= r[1]) return true;
  }
  return false;
}

inline bool IsControl(std::uint32_t cp) {
  return IsC0C1(cp) ||                     // NUL, ESC, CR, ..., DEL, C1
         IsFormat(cp) ||                   // invisible: bidi marks and embeddings, zero-width characters, BOM
         (cp >= 0x2028 && cp <= 0x2029);   // line and paragraph separators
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

// The first C0 or C1 control character of `text` other than '\n' and '\t'
// as "U+001B", or "" when it has none: the check of free text (a sweep's
// description), where lines and tabs are the author's and the invisible
// characters of other scripts (joiners) are allowed.
inline std::string FirstControlInText(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    auto [cp, n] = printable_detail::Decode(text, i);
    if (n == 0) {
      ++i;
      continue;
    }
    if (printable_detail::IsC0C1(cp) && cp != '\n' && cp != '\t') {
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
