// The request and response structs the routes use: header names without
// case, query values and paths decoded as browsers and curl encode them,
// and the three kinds of body a response can have.
#include "server/http_message.h"

#include <gtest/gtest.h>

namespace vigil::server::http {
namespace {

TEST(HttpMessageTest, HeaderNamesHaveNoCase) {
  Request req;
  req.headers.emplace("content-length", "12");
  EXPECT_TRUE(req.has_header("Content-Length"));
  EXPECT_EQ(req.get_header_value("CONTENT-LENGTH"), "12");
  EXPECT_EQ(req.get_header_value("Range"), "");
  Response res;
  res.set_header("X-A", "1");
  res.set_header("x-a", "2");  // replaces
  EXPECT_EQ(res.headers.size(), 1u);
  EXPECT_EQ(res.get_header_value("X-A"), "2");
  req.headers.emplace("Content-Type", "multipart/form-data; boundary=x");
  EXPECT_TRUE(req.is_multipart_form_data());
}

TEST(HttpMessageTest, PathsAndQueriesAreDecoded) {
  EXPECT_EQ(DecodeUrl("/a%20b/%2e%2E", false), "/a b/..");
  EXPECT_EQ(DecodeUrl("/a+b", false), "/a+b");
  EXPECT_EQ(DecodeUrl("a+b", true), "a b");
  EXPECT_EQ(DecodeUrl("/x%00y", false), std::string("/x\0y", 4));
  EXPECT_EQ(DecodeUrl("%u00e9%u002e", false), "\xC3\xA9.");
  EXPECT_EQ(DecodeUrl("%u0000", false), std::string(1, '\0'));
  // What is not an escape stays as it is.
  EXPECT_EQ(DecodeUrl("%zz%4", false), "%zz%4");
  EXPECT_EQ(DecodeUrl("%252e", false), "%2e");  // once, not twice

  Params p;
  ParseQuery("page_size=10&filter=k%3E2+and+n%3D6&flag&=v&order_by=", p);
  EXPECT_EQ(p.find("page_size")->second, "10");
  EXPECT_EQ(p.find("filter")->second, "k>2 and n=6");
  EXPECT_EQ(p.count("flag"), 1u);
  EXPECT_EQ(p.find("flag")->second, "");
  EXPECT_EQ(p.find("order_by")->second, "");
  Request req;
  req.params = p;
  EXPECT_TRUE(req.has_param("order_by"));
  EXPECT_FALSE(req.has_param("offset"));
  EXPECT_EQ(req.get_param_value("offset"), "");
}

TEST(HttpMessageTest, AResponseHasOneKindOfBody) {
  Response res;
  res.set_content("{}", "application/json");
  EXPECT_EQ(res.body, "{}");
  EXPECT_EQ(res.get_header_value("Content-Type"), "application/json");
  EXPECT_FALSE(res.content_provider_);

  std::string out;
  DataSink sink;
  sink.write = [&](const char* d, std::size_t n) {
    out.append(d, n);
    return true;
  };
  sink.done = [] {};
  res.set_content_provider(3, "text/plain", [](std::size_t offset, std::size_t length, DataSink& s) {
    const std::string all = "abc";
    return s.write(all.data() + offset, length);
  });
  EXPECT_EQ(res.content_length_, 3u);
  EXPECT_FALSE(res.is_chunked_content_provider_);
  ASSERT_TRUE(res.content_provider_(1, 2, sink));
  EXPECT_EQ(out, "bc");

  out.clear();
  res.set_chunked_content_provider("text/event-stream", [](std::size_t offset, DataSink& s) {
    return s.write(offset == 0 ? "x" : "y", 1);
  });
  EXPECT_TRUE(res.is_chunked_content_provider_);
  EXPECT_EQ(res.content_length_, 0u);
  ASSERT_TRUE(res.content_provider_(5, 0, sink));
  EXPECT_EQ(out, "y");
  EXPECT_EQ(res.get_header_value("Content-Type"), "text/event-stream");
}

}  // namespace
}  // namespace vigil::server::http
