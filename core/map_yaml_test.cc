#include "core/map_yaml.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

void ExpectInvalid(const Result<MapYaml>& r, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  for (const char* p : parts) EXPECT_TRUE(Contains(r.status().message(), p)) << p;
}

TEST(MapYamlTest, ParsesAllKeysWithoutTrailingNewline) {
  Result<MapYaml> r = ParseMapYaml(
      "image: a.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0 #comment\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.19",
      "a.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->image, "a.pgm");
  EXPECT_EQ(r->image_line, 1);
  EXPECT_DOUBLE_EQ(r->resolution, 0.05);
  EXPECT_EQ(r->origin, (Point{0.0, 0.0}));
  EXPECT_FALSE(r->negate);
  EXPECT_DOUBLE_EQ(r->occupied_thresh, 0.65);
  EXPECT_DOUBLE_EQ(r->free_thresh, 0.19);
}

TEST(MapYamlTest, ParsesCommentsOtherOrderAndNegate) {
  Result<MapYaml> r = ParseMapYaml(
      "# map of the office\n"
      "\n"
      "resolution: 0.075   # metres per pixel\n"
      "negate: 1\n"
      "image: maps/office map.pgm\n"
      "free_thresh: 0.25\n"
      "occupied_thresh: 0.7\n"
      "origin: [-12.5, 3.25, 0]  # x, y, yaw\n",
      "office.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->image, "maps/office map.pgm");
  EXPECT_EQ(r->image_line, 5);
  EXPECT_DOUBLE_EQ(r->resolution, 0.075);
  EXPECT_EQ(r->origin, (Point{-12.5, 3.25}));
  EXPECT_TRUE(r->negate);
  EXPECT_DOUBLE_EQ(r->free_thresh, 0.25);
  EXPECT_DOUBLE_EQ(r->occupied_thresh, 0.7);
}

TEST(MapYamlTest, NegateDefaultsToZero) {
  Result<MapYaml> r = ParseMapYaml(
      "image: b.pgm\nresolution: 1\norigin: [1, 2, 0.0]\noccupied_thresh: 0.6\nfree_thresh: 0.1\n",
      "b.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->negate);
  EXPECT_EQ(r->origin, (Point{1.0, 2.0}));
  EXPECT_DOUBLE_EQ(r->resolution, 1.0);
}

const char* const kValid =
    "image: a.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n";

// kValid with the line starting with `key:` replaced by `replacement` (or
// dropped when empty).
std::string Edit(const std::string& key, const std::string& replacement) {
  std::string out;
  std::string text = kValid;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.rfind(key + ":", 0) == 0) {
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += line + "\n";
    }
  }
  return out;
}

TEST(MapYamlTest, EditHelperKeepsTheValidDocumentValid) {
  ASSERT_TRUE(ParseMapYaml(Edit("nothing", ""), "v.yaml").ok());
  ASSERT_EQ(Edit("nothing", ""), kValid);
}

TEST(MapYamlTest, MissingRequiredKeysAreNamed) {
  for (const char* key : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"}) {
    SCOPED_TRACE(key);
    ExpectInvalid(ParseMapYaml(Edit(key, ""), "missing.yaml"), {"missing.yaml", key});
  }
}

TEST(MapYamlTest, BadResolutionIsReportedAtItsLine) {
  // resolution is on line 2 of kValid.
  ExpectInvalid(ParseMapYaml(Edit("resolution", "resolution: -0.05"), "src"),
                {"src:2:", "resolution"});
  ExpectInvalid(ParseMapYaml(Edit("resolution", "resolution: 0"), "src"), {"src:2:", "resolution"});
  ExpectInvalid(ParseMapYaml(Edit("resolution", "resolution: fine"), "src"),
                {"src:2:", "resolution"});
  ExpectInvalid(ParseMapYaml(Edit("resolution", "resolution: .nan"), "src"),
                {"src:2:", "resolution"});
}

TEST(MapYamlTest, RefusesRotatedMapsAndBadOrigins) {
  ExpectInvalid(ParseMapYaml(Edit("origin", "origin: [0.0, 0.0, 0.5]"), "rot.yaml"),
                {"rot.yaml:3:", "yaw"});
  ExpectInvalid(ParseMapYaml(Edit("origin", "origin: [0.0, 0.0]"), "o.yaml"), {"o.yaml:3:", "origin"});
  ExpectInvalid(ParseMapYaml(Edit("origin", "origin: [0.0, x, 0.0]"), "o.yaml"), {"o.yaml:3:", "origin"});
  ExpectInvalid(ParseMapYaml(Edit("origin", "origin: 0.0"), "o.yaml"), {"o.yaml:3:", "origin"});
}

TEST(MapYamlTest, NegateMustBeZeroOrOne) {
  for (const char* v : {"2", "-1", "0.5", "yes"}) {
    SCOPED_TRACE(v);
    ExpectInvalid(ParseMapYaml(Edit("negate", std::string("negate: ") + v), "neg.yaml"),
                  {"neg.yaml:4:", "negate"});
  }
  Result<MapYaml> one = ParseMapYaml(Edit("negate", "negate: 1"), "neg.yaml");
  ASSERT_TRUE(one.ok()) << one.status().message();
  EXPECT_TRUE(one->negate);
}

TEST(MapYamlTest, ThresholdsMustBeProbabilitiesInOrder) {
  ExpectInvalid(ParseMapYaml(Edit("occupied_thresh", "occupied_thresh: 1.5"), "t.yaml"),
                {"t.yaml:5:", "occupied_thresh"});
  ExpectInvalid(ParseMapYaml(Edit("free_thresh", "free_thresh: -0.1"), "t.yaml"),
                {"t.yaml:6:", "free_thresh"});
  ExpectInvalid(ParseMapYaml(Edit("free_thresh", "free_thresh: 0.8"), "t.yaml"),
                {"t.yaml:6:", "free_thresh"});
}

TEST(MapYamlTest, RejectsNonMappingsAndBadYaml) {
  ExpectInvalid(ParseMapYaml("", "empty.yaml"), {"empty.yaml"});
  ExpectInvalid(ParseMapYaml("- a\n- b\n", "list.yaml"), {"list.yaml"});
  ExpectInvalid(ParseMapYaml("image: [unclosed\n", "broken.yaml"), {"broken.yaml"});
  ExpectInvalid(ParseMapYaml(Edit("image", "image: [a, b]"), "img.yaml"), {"img.yaml:1:", "image"});
}

// A PGM built in memory: rows top first.
PgmImage Image(int w, int h, int maxval, std::vector<std::uint16_t> px) {
  PgmImage img;
  img.width = w;
  img.height = h;
  img.maxval = maxval;
  img.pixels = std::move(px);
  return img;
}

MapYaml Yaml(double free_thresh, double occupied_thresh, bool negate) {
  MapYaml y;
  y.image = "x.pgm";
  y.resolution = 0.25;
  y.origin = {-1.0, 2.0};
  y.free_thresh = free_thresh;
  y.occupied_thresh = occupied_thresh;
  y.negate = negate;
  return y;
}

TEST(MakeOccupancyGridTest, ThresholdsLeaveOnlyClearlyLightPixelsFree) {
  // maxval 8, negate 0: p = (8 - v) / 8, exactly representable.
  // v:   8    7      6     4    2     1      0
  // p:   0  .125   .25   .5   .75   .875    1
  // free: p < .25 -> v = 8, 7; everything else is occupied or unknown
  // (unknown counts as occupied), including p == free_thresh exactly and
  // p == occupied_thresh exactly.
  const PgmImage img = Image(7, 1, 8, {8, 7, 6, 4, 2, 1, 0});
  const OccupancyGrid g = MakeOccupancyGrid(img, Yaml(0.25, 0.75, false));
  ASSERT_EQ(g.width(), 7);
  ASSERT_EQ(g.height(), 1);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.25);
  EXPECT_EQ(g.origin(), (Point{-1.0, 2.0}));
  const bool expect_free[7] = {true, true, false, false, false, false, false};
  for (int x = 0; x < 7; ++x) EXPECT_EQ(g.free({x, 0}), expect_free[x]) << "x=" << x;
}

TEST(MakeOccupancyGridTest, TypicalRosImage) {
  // 254 (free in map_saver's output), 205 (unknown), 0 (occupied) with the
  // usual thresholds 0.196 / 0.65 at maxval 255.
  const PgmImage img = Image(3, 1, 255, {254, 205, 0});
  const OccupancyGrid g = MakeOccupancyGrid(img, Yaml(0.196, 0.65, false));
  EXPECT_TRUE(g.free({0, 0}));
  EXPECT_TRUE(g.occupied({1, 0}));  // p = 50/255 = 0.196078 > 0.196: unknown
  EXPECT_TRUE(g.occupied({2, 0}));
}

TEST(MakeOccupancyGridTest, NegateInvertsGreyLevels) {
  // negate 1: p = v / 8. Free when v / 8 < .25, i.e. v = 0, 1.
  const PgmImage img = Image(7, 1, 8, {8, 7, 6, 4, 2, 1, 0});
  const OccupancyGrid g = MakeOccupancyGrid(img, Yaml(0.25, 0.75, true));
  const bool expect_free[7] = {false, false, false, false, false, true, true};
  for (int x = 0; x < 7; ++x) EXPECT_EQ(g.free({x, 0}), expect_free[x]) << "x=" << x;
}

TEST(MakeOccupancyGridTest, ImageTopRowBecomesTopGridRow) {
  // 3 x 4 image, one dark pixel per row at column = row index % 3:
  //   row 0 (top):    0 . .    -> grid y = 3
  //   row 1:          . 0 .    -> grid y = 2
  //   row 2:          . . 0    -> grid y = 1
  //   row 3 (bottom): 0 . .    -> grid y = 0
  const std::uint16_t W = 255, B = 0;
  const PgmImage img = Image(3, 4, 255, {B, W, W,  //
                                         W, B, W,  //
                                         W, W, B,  //
                                         B, W, W});
  const OccupancyGrid g = MakeOccupancyGrid(img, Yaml(0.196, 0.65, false));
  ASSERT_EQ(g.width(), 3);
  ASSERT_EQ(g.height(), 4);
  for (int row = 0; row < 4; ++row) {
    const int y = 3 - row;
    for (int x = 0; x < 3; ++x) {
      EXPECT_EQ(g.occupied({x, y}), x == row % 3) << "x=" << x << " y=" << y;
    }
  }
  EXPECT_EQ(g.free_cell_count(), 8);
}

TEST(MakeOccupancyGridTest, SixteenBitImage) {
  // maxval 1000: p = (1000 - v) / 1000. v = 900 -> 0.1 free; v = 500 -> 0.5
  // unknown; v = 100 -> 0.9 occupied.
  const PgmImage img = Image(3, 1, 1000, {900, 500, 100});
  const OccupancyGrid g = MakeOccupancyGrid(img, Yaml(0.196, 0.65, false));
  EXPECT_TRUE(g.free({0, 0}));
  EXPECT_TRUE(g.occupied({1, 0}));
  EXPECT_TRUE(g.occupied({2, 0}));
}

}  // namespace
}  // namespace vigil
