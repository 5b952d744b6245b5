#include "core/map_file_set.h"

#include <gtest/gtest.h>

#include <string>

namespace vigil {
namespace {

::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// A free 12 x 8 grid of 0.5 m cells (plain PGM), three patrol nodes, one
// source: the smallest map that assembles.
std::string Pgm() {
  std::string s = "P2\n12 8\n255\n";
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 12; ++x) s += x ? " 254" : "254";
    s += "\n";
  }
  return s;
}

MapFileSet TinyMap(bool with_scenario = true) {
  MapFileSet f;
  f.map = "t";
  if (with_scenario) {
    f.scenario = MapFile{"t.json", R"({"description": "tiny", "occupancy": "t.yaml", "graph": "t.graph",
      "sources": [{"name": "open", "x": 0.4, "y": 4.6, "note": "middle"}]})"};
  }
  f.yaml = {"t.yaml",
            "image: t.pgm\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
            "free_thresh: 0.196\n"};
  f.image = {"t.pgm", Pgm()};
  f.graph = {"t.graph",
             "3 12 8 0.5 0 0\n"
             "0 1 1 1\n1 E 4\n"
             "1 5 1 2\n0 W 4\n2 N 5\n"
             "2 5 6 1\n1 S 5\n"};
  return f;
}

// The canonical byte stream of the file comment, spelled out by hand.
std::string Canonical(const MapFileSet& f) {
  std::string s;
  auto add = [&s](const std::string& role, const MapFile& m) {
    s += role + " " + std::to_string(m.bytes.size()) + "\n" + m.bytes;
  };
  if (f.scenario) add("scenario", *f.scenario);
  add("yaml", f.yaml);
  add("image", f.image);
  add("graph", f.graph);
  return s;
}

TEST(Sha256Test, KnownVectors) {
  // FIPS 180-2, appendix B.1, and the empty message.
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_TRUE(IsSha256Hex(Sha256Hex("abc")));
  EXPECT_FALSE(IsSha256Hex("BA7816BF8F01CFEA414140DE5DAE2223B00361A396177A9CB410FF61F20015AD"));
  EXPECT_FALSE(IsSha256Hex("abc"));
  EXPECT_FALSE(IsSha256Hex(""));
}

TEST(MapContentSha256Test, IsTheSha256OfTheCanonicalStream) {
  const MapFileSet with = TinyMap(), without = TinyMap(false);
  EXPECT_EQ(MapContentSha256(with), Sha256Hex(Canonical(with)));
  EXPECT_EQ(MapContentSha256(without), Sha256Hex(Canonical(without)));
  EXPECT_NE(MapContentSha256(with), MapContentSha256(without));
}

TEST(MapContentSha256Test, ChangesWithAnyByteButNotWithNames) {
  const std::string base = MapContentSha256(TinyMap());
  MapFileSet f = TinyMap();
  f.image.bytes[f.image.bytes.size() - 2] = '3';  // one grey level
  EXPECT_NE(MapContentSha256(f), base);
  f = TinyMap();
  f.graph.bytes += " ";
  EXPECT_NE(MapContentSha256(f), base);
  // A byte moved from the end of one file to the start of the next is a
  // different map: the sizes keep the boundaries.
  f = TinyMap();
  f.graph.bytes = f.image.bytes.substr(f.image.bytes.size() - 1) + f.graph.bytes;
  f.image.bytes.pop_back();
  EXPECT_NE(MapContentSha256(f), base);
  // Names are implied by the bytes (the scenario and YAML name the files),
  // so they are not hashed.
  f = TinyMap();
  f.image.name = "other.pgm";
  EXPECT_EQ(MapContentSha256(f), base);
}

TEST(BuildMapBundleTest, AssemblesFromBytesWithTheContentHash) {
  const MapFileSet f = TinyMap();
  auto r = BuildMapBundle(f, {"", "", "", ""});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const MapBundle& b = *r.value();
  EXPECT_EQ(b.name(), "t");
  EXPECT_EQ(b.description(), "tiny");
  EXPECT_EQ(b.sha256(), MapContentSha256(f));
  EXPECT_EQ(b.grid().width(), 12);
  EXPECT_EQ(b.graph().size(), 3);
  ASSERT_EQ(b.sources().size(), 1u);
  EXPECT_EQ(b.sources()[0].name, "open");
  EXPECT_EQ(b.sources()[0].note, "middle");
  // Unnamed origins fall back to the file names.
  EXPECT_EQ(b.files().scenario, "t.json");
  EXPECT_EQ(b.files().image, "t.pgm");

  // A bare map (no scenario) has no sources; `where` names the files.
  auto bare = BuildMapBundle(TinyMap(false), {"", "vigild:t/t.yaml", "vigild:t/t.pgm", "vigild:t/t.graph"});
  ASSERT_TRUE(bare.ok()) << bare.status().message();
  EXPECT_TRUE(bare.value()->sources().empty());
  EXPECT_TRUE(bare.value()->files().scenario.empty());
  EXPECT_EQ(bare.value()->files().graph, "vigild:t/t.graph");
  EXPECT_EQ(bare.value()->sha256(), MapContentSha256(TinyMap(false)));
}

TEST(BuildMapBundleTest, ErrorsNameTheFileTheyAreAbout) {
  const MapFiles where{"vigild:t/t.json", "vigild:t/t.yaml", "vigild:t/t.pgm", "vigild:t/t.graph"};
  MapFileSet f = TinyMap();
  f.image.bytes = "P2\n12 8\n255\n1 2 3\n";  // too few pixels
  auto r = BuildMapBundle(f, where);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "vigild:t/t.pgm")) << r.status().message();

  f = TinyMap();
  f.graph.bytes = "3 12 8 0.5 0 0\n0 1 1\n";
  r = BuildMapBundle(f, where);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "vigild:t/t.graph")) << r.status().message();

  f = TinyMap();
  f.scenario->bytes = "{\"occupancy\": \"t.yaml\"";
  r = BuildMapBundle(f, where);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "vigild:t/t.json:1:")) << r.status().message();
}

TEST(BuildMapBundleTest, TheFilesMustNameEachOther) {
  MapFileSet f = TinyMap();
  f.yaml.name = "u.yaml";  // the scenario names t.yaml
  auto r = BuildMapBundle(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "/occupancy: names 't.yaml', but the map's YAML is 'u.yaml'"))
      << r.status().message();

  f = TinyMap();
  f.graph.name = "u.graph";
  r = BuildMapBundle(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "/graph: names 't.graph'")) << r.status().message();

  f = TinyMap();
  f.image.name = "u.pgm";  // the YAML names t.pgm
  r = BuildMapBundle(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "t.yaml:1: image 't.pgm' is not the map's image 'u.pgm'"))
      << r.status().message();

  // Names are bare file names and the map's name is a plain word.
  f = TinyMap();
  f.image.name = "../t.pgm";
  r = BuildMapBundle(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "not a bare file name")) << r.status().message();
  f = TinyMap();
  f.map = "../t";
  r = BuildMapBundle(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "not a plain name")) << r.status().message();
}

TEST(ParseMapScenarioTest, NamesTheFileAndPointer) {
  EXPECT_TRUE(ParseMapScenario(R"({"occupancy": "a.yaml", "graph": "a.graph"})", "a.json").ok());
  auto r = ParseMapScenario(R"({"occupancy": "../a.yaml", "graph": "a.graph"})", "a.json");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "a.json: /occupancy: must be a bare file name"));
  r = ParseMapScenario(R"({"occupancy": "a.yaml", "graph": "a.graph", "sources": [{"name": "s", "x": 1}]})",
                       "a.json");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "a.json: /sources/0/y: required"));
}

// fuzz/corpus/map_scenario/crash-number-overflow: a number too large for a
// double made nlohmann::json throw out_of_range, which escaped the parser.
TEST(ParseMapScenarioTest, NumberTooLargeIsAnErrorNotAnException) {
  Result<MapScenario> r = Status::InvalidArgument("not run");
  ASSERT_NO_THROW(r = ParseMapScenario(R"({"occupancy": "a.yaml", "graph": "a.graph",
      "sources": [{"name": "s", "x": 1e400, "y": 1}]})", "a.json"));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "a.json: not valid JSON: a number too large"))
      << r.status().message();
}

}  // namespace
}  // namespace vigil
