#include "core/pgm_image.h"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// A header followed by raw bytes (which may include '\0').
std::string WithBytes(const std::string& header, std::initializer_list<int> bytes) {
  std::string s = header;
  for (int b : bytes) s.push_back(static_cast<char>(static_cast<unsigned char>(b)));
  return s;
}

void ExpectInvalid(const Result<PgmImage>& r, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  for (const char* p : parts) EXPECT_TRUE(Contains(r.status().message(), p)) << p;
}

TEST(PgmImageTest, ParsesBinaryP5TopRowFirst) {
  // 3 x 2: top row 0 10 20, bottom row 30 40 255.
  const std::string bytes = WithBytes("P5\n3 2\n255\n", {0, 10, 20, 30, 40, 255});
  Result<PgmImage> r = ParsePgm(bytes, "m.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PgmImage& img = r.value();
  EXPECT_EQ(img.width, 3);
  EXPECT_EQ(img.height, 2);
  EXPECT_EQ(img.maxval, 255);
  ASSERT_EQ(img.pixels.size(), 6u);
  EXPECT_EQ(img.at(0, 0), 0);
  EXPECT_EQ(img.at(1, 0), 10);
  EXPECT_EQ(img.at(2, 0), 20);
  EXPECT_EQ(img.at(0, 1), 30);
  EXPECT_EQ(img.at(1, 1), 40);
  EXPECT_EQ(img.at(2, 1), 255);
}

TEST(PgmImageTest, P5DataMayStartWithWhitespaceBytes) {
  // Exactly one whitespace byte ends the header; the data bytes 10 ('\n')
  // and 32 (' ') that follow are pixels, not more header.
  const std::string bytes = WithBytes("P5 2 1 255\n", {10, 32});
  Result<PgmImage> r = ParsePgm(bytes, "ws.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->at(0, 0), 10);
  EXPECT_EQ(r->at(1, 0), 32);
}

TEST(PgmImageTest, ParsesPlainP2TopRowFirst) {
  Result<PgmImage> r = ParsePgm("P2\n2 3\n9\n1 2\n3 4\n5 9\n", "p.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PgmImage& img = r.value();
  EXPECT_EQ(img.width, 2);
  EXPECT_EQ(img.height, 3);
  EXPECT_EQ(img.maxval, 9);
  EXPECT_EQ(img.at(0, 0), 1);
  EXPECT_EQ(img.at(1, 0), 2);
  EXPECT_EQ(img.at(0, 1), 3);
  EXPECT_EQ(img.at(1, 1), 4);
  EXPECT_EQ(img.at(0, 2), 5);
  EXPECT_EQ(img.at(1, 2), 9);
}

TEST(PgmImageTest, P2LayoutIsFreeForm) {
  // Plain PGM is whitespace separated: line breaks need not follow rows.
  Result<PgmImage> r = ParsePgm("P2 3 1 7 0\t7\n\n  3", "f.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->at(0, 0), 0);
  EXPECT_EQ(r->at(1, 0), 7);
  EXPECT_EQ(r->at(2, 0), 3);
}

TEST(PgmImageTest, AcceptsHeaderCommentsEverywhere) {
  // After the magic (with and without a space), on lines of their own,
  // between width and height, and before maxval.
  const std::string p2 =
      "P2# right after the magic\n"
      "# a whole line\n"
      "2 # after width\n"
      "# between width and height\n"
      "2\n"
      "# before maxval\n"
      "15\n"
      "0 15\n"
      "# between pixels\n"
      "8 4\n";
  Result<PgmImage> r = ParsePgm(p2, "c.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->width, 2);
  EXPECT_EQ(r->height, 2);
  EXPECT_EQ(r->maxval, 15);
  EXPECT_EQ(r->at(0, 0), 0);
  EXPECT_EQ(r->at(1, 0), 15);
  EXPECT_EQ(r->at(0, 1), 8);
  EXPECT_EQ(r->at(1, 1), 4);

  const std::string p5 = WithBytes("P5 # magic\n# CREATOR: GIMP\n2 #w\n1\n#maxval next\n200\n",
                                   {'#', 200});
  Result<PgmImage> b = ParsePgm(p5, "c5.pgm");
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->width, 2);
  EXPECT_EQ(b->height, 1);
  EXPECT_EQ(b->maxval, 200);
  // A '#' in the binary data is a pixel, not a comment.
  EXPECT_EQ(b->at(0, 0), '#');
  EXPECT_EQ(b->at(1, 0), 200);
}

TEST(PgmImageTest, SixteenBitP5IsBigEndian) {
  // maxval > 255: two bytes per pixel, most significant first.
  const std::string bytes =
      WithBytes("P5\n3 1\n1000\n", {0x03, 0xE8, 0x01, 0x02, 0x00, 0x07});
  Result<PgmImage> r = ParsePgm(bytes, "16.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->maxval, 1000);
  EXPECT_EQ(r->at(0, 0), 1000);
  EXPECT_EQ(r->at(1, 0), 0x0102);  // 258; little-endian would give 513
  EXPECT_EQ(r->at(2, 0), 7);

  Result<PgmImage> full = ParsePgm(WithBytes("P5 1 1 65535\n", {0xFF, 0xFE}), "16.pgm");
  ASSERT_TRUE(full.ok()) << full.status().message();
  EXPECT_EQ(full->at(0, 0), 0xFFFE);
}

TEST(PgmImageTest, SixteenBitP2) {
  Result<PgmImage> r = ParsePgm("P2 2 1 65535 65535 300\n", "16p.pgm");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->at(0, 0), 65535);
  EXPECT_EQ(r->at(1, 0), 300);
}

TEST(PgmImageTest, RejectsWrongMagicOnLineOne) {
  ExpectInvalid(ParsePgm(WithBytes("P6\n1 1\n255\n", {1, 2, 3}), "colour.ppm"),
                {"colour.ppm", ":1:"});
  ExpectInvalid(ParsePgm("xx\n1 1\n255\n0\n", "junk.pgm"), {"junk.pgm", ":1:", "xx"});
  ExpectInvalid(ParsePgm("P1\n1 1\n1\n", "bitmap.pbm"), {"bitmap.pbm", ":1:"});
  // A magic is the whole first token: "P55" is not "P5".
  ExpectInvalid(ParsePgm("P55 1 1 255 0", "p55.pgm"), {"p55.pgm", ":1:"});
}

TEST(PgmImageTest, RejectsTruncatedP5Data) {
  // 2 x 2 needs 4 bytes; 3 given.
  ExpectInvalid(ParsePgm(WithBytes("P5\n2 2\n255\n", {1, 2, 3}), "short.pgm"),
                {"short.pgm", "truncated"});
  // No data at all.
  ExpectInvalid(ParsePgm("P5\n2 2\n255\n", "none.pgm"), {"none.pgm", "truncated"});
  // 16-bit: 2 pixels need 4 bytes; 3 would be enough for 8-bit pixels.
  ExpectInvalid(ParsePgm(WithBytes("P5\n2 1\n1000\n", {0, 1, 0}), "short16.pgm"),
                {"short16.pgm", "truncated"});
  // The header ends at maxval with nothing after it.
  ExpectInvalid(ParsePgm("P5 2 2 255", "nows.pgm"), {"nows.pgm"});
}

// Parses `header` under an address space limit 256 MB above what the
// process uses now; exits 0 when that is a "truncated pixel data" error.
[[noreturn]] void ParseUnderMemoryLimitAndExit(const char* header) {
  std::size_t pages = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr || std::fscanf(f, "%zu", &pages) != 1) std::_Exit(2);
  std::fclose(f);
  const rlim_t limit = pages * static_cast<rlim_t>(sysconf(_SC_PAGESIZE)) + (rlim_t{256} << 20);
  const rlimit rl{limit, limit};
  if (setrlimit(RLIMIT_AS, &rl) != 0) std::_Exit(3);
  auto r = ParsePgm(header, "huge.pgm");
  std::_Exit(!r.ok() && r.status().message().find("truncated pixel data") != std::string::npos ? 0 : 1);
}

// A header that claims 20000 x 20000 pixels with no data behind it is an
// error without the 800 MB a full image would take: a parse that trusted
// the header would die of std::bad_alloc under the limit
// (fuzz/corpus/pgm/huge-header-no-data).
TEST(PgmImageTest, HugeHeaderWithoutDataAllocatesNothing) {
  EXPECT_EXIT(ParseUnderMemoryLimitAndExit("P5 20000 20000 255\n"), ::testing::ExitedWithCode(0), "");
  EXPECT_EXIT(ParseUnderMemoryLimitAndExit("P2 20000 20000 255\n7 "), ::testing::ExitedWithCode(0), "");
}

TEST(PgmImageTest, RejectsP5PixelAboveMaxval) {
  ExpectInvalid(ParsePgm(WithBytes("P5 2 1 100\n", {100, 101}), "hi.pgm"), {"hi.pgm"});
  ExpectInvalid(ParsePgm(WithBytes("P5 1 1 1000\n", {0x03, 0xE9}), "hi16.pgm"), {"hi16.pgm"});
}

TEST(PgmImageTest, RejectsTruncatedP2) {
  // Three of four values, the last on line 5.
  ExpectInvalid(ParsePgm("P2\n2 2\n9\n1 2\n3\n", "short.pgm"), {"short.pgm", "truncated"});
  ExpectInvalid(ParsePgm("P2 2 2 9", "empty-data.pgm"), {"empty-data.pgm", "truncated"});
}

TEST(PgmImageTest, RejectsBadP2Values) {
  // The 10 (> maxval 9) is on line 5.
  ExpectInvalid(ParsePgm("P2\n2 2\n9\n1 2\n3 10\n", "big.pgm"), {"big.pgm", ":5:", "10"});
  ExpectInvalid(ParsePgm("P2\n2 1\n9\n-1 2\n", "neg.pgm"), {"neg.pgm", ":4:"});
  ExpectInvalid(ParsePgm("P2\n2 1\n9\n1 x\n", "word.pgm"), {"word.pgm", ":4:"});
  ExpectInvalid(ParsePgm("P2\n2 1\n9\n1 2.5\n", "real.pgm"), {"real.pgm", ":4:"});
}

TEST(PgmImageTest, RejectsMissingOrBadHeaderFields) {
  ExpectInvalid(ParsePgm("P5", "m.pgm"), {"m.pgm", "width"});
  ExpectInvalid(ParsePgm("P2\n3\n", "m.pgm"), {"m.pgm", "height"});
  ExpectInvalid(ParsePgm("P5 3 2", "m.pgm"), {"m.pgm", "maxval"});
  ExpectInvalid(ParsePgm("P5 3 2 # only a comment\n", "m.pgm"), {"m.pgm", "maxval"});
  ExpectInvalid(ParsePgm("P2\n0 2\n9\n", "zero.pgm"), {"zero.pgm", ":2:", "width"});
  ExpectInvalid(ParsePgm("P2\n2\n-2\n9\n", "negh.pgm"), {"negh.pgm", ":3:", "height"});
  ExpectInvalid(ParsePgm("P2\n2 2\nabc\n", "bad.pgm"), {"bad.pgm", ":3:", "maxval"});
  ExpectInvalid(ParsePgm("P2\n1 1\n0\n0\n", "max0.pgm"), {"max0.pgm", "maxval"});
  ExpectInvalid(ParsePgm("P2\n1 1\n65536\n0\n", "max17.pgm"), {"max17.pgm", "maxval"});
}

TEST(PgmImageTest, RejectsEmptyInput) {
  ExpectInvalid(ParsePgm("", "nothing.pgm"), {"nothing.pgm"});
  ExpectInvalid(ParsePgm("   \n\n", "blank.pgm"), {"blank.pgm"});
  ExpectInvalid(ParsePgm("# just a comment\n", "comment.pgm"), {"comment.pgm"});
}

}  // namespace
}  // namespace vigil
