#include "core/params_json.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

namespace vigil {
namespace {

// What vigild wrote before TrialParamsJson: a JSON document of the
// formatted parameters, dumped. Leases must read exactly the same.
std::string ViaDocument(const TrialParams& p, int repeat) {
  nlohmann::json j = nlohmann::json::object();
  for (const ParamInfo& info : TrialParamInfo()) j[info.name] = FormatTrialParam(p, info.name);
  if (repeat >= 0) j["repeat"] = std::to_string(repeat);
  return j.dump();
}

TEST(TrialParamsJsonTest, WritesWhatAJsonDocumentOfTheParametersDumps) {
  TrialParams p;
  EXPECT_EQ(TrialParamsJson(p), ViaDocument(p, -1));
  EXPECT_EQ(TrialParamsJson(p, 0), ViaDocument(p, 0));
  p.seed = 18446744073709551615ull;
  p.comm_range = TrialParams::kGlobal;
  p.g1 = 0.1 + 0.2;  // needs 17 digits
  p.onset_min = -5;
  EXPECT_EQ(TrialParamsJson(p, 14), ViaDocument(p, 14));
}

TEST(TrialParamsJsonTest, EscapesStringsAsJsonDoes) {
  TrialParams p;
  p.source = "a \"quoted\" \\ path,\twith\ncontrol \x01 chars and UTF-8: \xc3\xa9";
  const std::string json = TrialParamsJson(p, 3);
  EXPECT_EQ(json, ViaDocument(p, 3));
  TrialParams back;
  int repeat = -1;
  ASSERT_TRUE(ApplyParamsJson(json, back, "lease", [&](const std::string& key, const std::string& text) {
                if (key != "repeat") return Status::InvalidArgument(key);
                repeat = std::stoi(text);
                return Status::Ok();
              }).ok());
  EXPECT_EQ(back.source, p.source);
  EXPECT_EQ(repeat, 3);
}

TEST(TrialParamsJsonTest, TheSameValueFormatsTheSameEveryTime) {
  // FormatDouble remembers texts by value: a remembered text must be the
  // value's own, whatever was formatted in between.
  TrialParams a, b;
  a.g1 = 0.7;
  b.g1 = 0.30000000000000004;
  const std::string first = FormatTrialParam(a, "g1");
  for (int i = 0; i < 5000; ++i) {  // past the memory's bound, so it is cleared on the way
    TrialParams c;
    c.g1 = 1.0 + i * 1e-3;
    (void)FormatTrialParam(c, "g1");
  }
  EXPECT_EQ(FormatTrialParam(a, "g1"), first);
  EXPECT_EQ(first, "0.7");
  EXPECT_EQ(FormatTrialParam(b, "g1"), "0.30000000000000004");
}

}  // namespace
}  // namespace vigil
