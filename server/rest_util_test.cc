#include "server/rest_util.h"

#include <gtest/gtest.h>

namespace vigil::server {
namespace {

TEST(RestUtilTest, FieldOfNamesTheOneWordBeforeTheColon) {
  EXPECT_EQ(FieldOf("/maps/0/map: unknown map 'x'"), "/maps/0/map");
  EXPECT_EQ(FieldOf("filter: 'ttf>x': 'x' is not a number"), "filter");
  EXPECT_EQ(FieldOf("two words: no field"), "");
  EXPECT_EQ(FieldOf("no colon at all"), "");
  EXPECT_EQ(FieldOf("/a: first\n/b: second"), "/a");
}

TEST(RestUtilTest, StatusCodesMapBothWays) {
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::INVALID_ARGUMENT), 400);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::FAILED_PRECONDITION), 409);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::RESOURCE_EXHAUSTED), 429);
  EXPECT_EQ(HttpStatusOf(grpc::StatusCode::DATA_LOSS), 500);
  for (auto code : {grpc::StatusCode::INVALID_ARGUMENT, grpc::StatusCode::UNAUTHENTICATED, grpc::StatusCode::NOT_FOUND,
                    grpc::StatusCode::UNAVAILABLE}) {
    EXPECT_EQ(CodeOfHttp(HttpStatusOf(code)), code);
  }
  EXPECT_EQ(CodeOfHttp(204), grpc::StatusCode::OK);
}

TEST(RestUtilTest, SendErrorHasTheSharedShape) {
  http::Response res;
  SendError(res, grpc::StatusCode::NOT_FOUND, "id: no sweep 9");
  EXPECT_EQ(res.status, 404);
  const Json j = Json::parse(res.body);
  EXPECT_EQ(j["error"]["code"], "NOT_FOUND");
  EXPECT_EQ(j["error"]["http"], 404);
  EXPECT_EQ(j["error"]["field"], "id");
  // Bytes that are not UTF-8 (echoed from a path) do not throw.
  SendError(res, grpc::StatusCode::INVALID_ARGUMENT, std::string("id: '\xff' bad"));
  EXPECT_EQ(res.status, 400);
  EXPECT_NE(res.body.find("\xEF\xBF\xBD"), std::string::npos);
}

TEST(RestUtilTest, ParseIntNamesTheFieldAndRange) {
  http::Response res;
  std::int64_t v = 0;
  EXPECT_TRUE(ParseInt("42", "page_size", 1, 1000, v, res));
  EXPECT_EQ(v, 42);
  for (const char* bad : {"", "0", "1001", "4x", "-1", "99999999999999999999"}) {
    EXPECT_FALSE(ParseInt(bad, "page_size", 1, 1000, v, res)) << bad;
    EXPECT_EQ(res.status, 400);
    EXPECT_EQ(Json::parse(res.body)["error"]["field"], "page_size") << bad;
  }
  std::uint64_t u = 0;
  EXPECT_TRUE(ParseUint("18446744073709551615", "seed", u, res));
  EXPECT_EQ(u, UINT64_MAX);
  EXPECT_FALSE(ParseUint("-1", "seed", u, res));
  bool b = false;
  EXPECT_TRUE(ParseBool("true", "x", b, res) && b);
  EXPECT_TRUE(ParseBool("0", "x", b, res) && !b);
  EXPECT_FALSE(ParseBool("yes", "x", b, res));
}

TEST(RestUtilTest, EventIsOneServerSentEvent) {
  EXPECT_EQ(Event("frame", Json{{"step", 3}}), "event: frame\ndata: {\"step\":3}\n\n");
}

}  // namespace
}  // namespace vigil::server
