// StaticFiles on a real folder: a temporary web root with files, folders,
// a FIFO and symlinks that stay inside it or leave it; responses read
// through their content providers the way the server writes them.
#include "server/static_files.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace vigil::server {
namespace {

namespace fs = std::filesystem;

class StaticFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/static_files_test.XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    base_ = tmpl;
    root_ = base_ + "/web";
    fs::create_directories(root_ + "/pages");
    fs::create_directories(base_ + "/outside");
    Write(root_ + "/index.html", "<!doctype html><title>page</title>");
    Write(root_ + "/app.mjs", "export const x = 1;\n");
    for (int i = 0; i < 200000; ++i) big_ += static_cast<char>('a' + i % 26);
    Write(root_ + "/pages/big.js", big_);
    Write(root_ + "/.secret", "hidden");
    Write(root_ + "/empty.txt", "");
    Write(base_ + "/outside/secret.txt", "outside the root");
    fs::create_symlink(base_ + "/outside/secret.txt", root_ + "/leak.txt");
    fs::create_symlink(base_ + "/outside", root_ + "/leakdir");
    fs::create_symlink("pages/big.js", root_ + "/alias.js");  // stays inside
    ASSERT_EQ(mkfifo((root_ + "/fifo.txt").c_str(), 0600), 0);
  }
  void TearDown() override { fs::remove_all(base_); }
  static void Write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

  // The body a response's provider (or its content) gives.
  static std::string Body(http::Response& res) {
    if (!res.content_provider_) return res.body;
    std::string out;
    http::DataSink sink;
    bool done = false;
    sink.write = [&](const char* d, std::size_t n) {
      out.append(d, n);
      return true;
    };
    sink.done = [&] { done = true; };
    if (res.is_chunked_content_provider_) {
      while (!done && res.content_provider_(out.size(), 0, sink)) {
      }
      EXPECT_TRUE(done);
    } else {
      while (out.size() < res.content_length_ && res.content_provider_(out.size(), res.content_length_ - out.size(), sink)) {
      }
      EXPECT_EQ(out.size(), res.content_length_);
    }
    return out;
  }
  http::Response Get(const std::string& path, const http::Headers& headers = {}) {
    StaticFiles files(root_);
    http::Request req;
    req.method = "GET";
    req.path = path;
    req.headers = headers;
    http::Response res;
    files.Serve(req, res);
    return res;
  }

  std::string base_, root_, big_;
};

TEST_F(StaticFilesTest, ServesFilesInsideTheRootOnly) {
  StaticFiles files(root_);
  ASSERT_TRUE(files.ok());
  EXPECT_TRUE(files.Open("/index.html").ok());
  EXPECT_TRUE(files.Open("/").ok());  // its index.html
  EXPECT_TRUE(files.Open("/pages/big.js").ok());
  EXPECT_TRUE(files.Open("//pages/./big.js").ok());
  EXPECT_TRUE(files.Open("/alias.js").ok());  // a symlink that stays inside
  for (const std::string path : {"/leak.txt", "/leakdir/secret.txt", "/leakdir/", "/pages", "/pages/", "/.secret",
                                 "/missing.js", "/fifo.txt", "", "index.html", "/../outside/secret.txt",
                                 "/pages/../../outside/secret.txt", "/..", "/pages/..", "/pages/../index.html"}) {
    auto r = files.Open(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(r.status().code(), Status::Code::kNotFound) << path;
  }
  // A root given through a symlink is resolved once; what it serves is
  // the same.
  fs::create_symlink(root_, base_ + "/via-link");
  StaticFiles linked(base_ + "/via-link");
  ASSERT_TRUE(linked.ok());
  EXPECT_EQ(linked.root(), fs::canonical(root_).string());
  EXPECT_TRUE(linked.Open("/app.mjs").ok());
  EXPECT_FALSE(linked.Open("/leak.txt").ok());
  EXPECT_FALSE(StaticFiles(base_ + "/nothing").ok());
  EXPECT_FALSE(StaticFiles(root_ + "/index.html").ok());
}

TEST_F(StaticFilesTest, AWholeFileIsStreamedWithThePageHeaders) {
  http::Response res = Get("/pages/big.js");
  EXPECT_EQ(res.status, 200);
  EXPECT_TRUE(res.body.empty());  // nothing held: a provider reads the file
  EXPECT_EQ(res.content_length_, big_.size());
  EXPECT_EQ(res.get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(res.get_header_value("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(res.get_header_value("Cache-Control"), "no-cache");
  EXPECT_EQ(res.get_header_value("Content-Security-Policy"), kPageCsp);
  EXPECT_EQ(Body(res), big_);
  // With gzip on offer: chunked, for the server to compress as it goes.
  http::Response gz = Get("/pages/big.js", {{"Accept-Encoding", "gzip"}});
  EXPECT_TRUE(gz.is_chunked_content_provider_);
  EXPECT_EQ(Body(gz), big_);
  http::Response empty = Get("/empty.txt");
  EXPECT_EQ(empty.status, 200);
  EXPECT_EQ(Body(empty), "");
}

TEST_F(StaticFilesTest, OneRangeIsA206AndSeveralGetTheWholeFile) {
  http::Response res = Get("/pages/big.js", {{"Range", "bytes=1000-1999"}});
  EXPECT_EQ(res.status, 206);
  EXPECT_EQ(res.get_header_value("Content-Range"), "bytes 1000-1999/200000");
  EXPECT_EQ(Body(res), big_.substr(1000, 1000));
  res = Get("/pages/big.js", {{"Range", "bytes=-10"}});
  EXPECT_EQ(res.status, 206);
  EXPECT_EQ(Body(res), big_.substr(big_.size() - 10));
  res = Get("/pages/big.js", {{"Range", "bytes=199990-"}});
  EXPECT_EQ(res.get_header_value("Content-Range"), "bytes 199990-199999/200000");
  EXPECT_EQ(Body(res), big_.substr(199990));

  std::string many = "bytes=0-";
  for (int i = 0; i < 1023; ++i) many += ",0-";
  res = Get("/pages/big.js", {{"Range", many}});
  EXPECT_EQ(res.status, 200);
  EXPECT_FALSE(res.has_header("Content-Range"));
  EXPECT_EQ(res.content_length_, big_.size());
  // An If-Range (whose validator vigild never issues): the whole file.
  res = Get("/pages/big.js", {{"Range", "bytes=0-9"}, {"If-Range", "\"x\""}});
  EXPECT_EQ(res.status, 200);

  for (const std::string bad : {"bytes=200000-", "bytes=-0"}) {
    res = Get("/pages/big.js", {{"Range", bad}});
    EXPECT_EQ(res.status, 416) << bad;
    EXPECT_EQ(res.get_header_value("Content-Range"), "bytes */200000") << bad;
    EXPECT_EQ(res.get_header_value("Content-Security-Policy"), kPageCsp) << bad;
    EXPECT_EQ(nlohmann::json::parse(res.body)["error"]["code"], "OUT_OF_RANGE") << bad;
  }
  res = Get("/pages/big.js", {{"Range", "lines=1-2"}});
  EXPECT_EQ(res.status, 416);
  EXPECT_EQ(nlohmann::json::parse(res.body)["error"]["field"], "Range");
}

TEST_F(StaticFilesTest, ErrorsCarryThePageHeaders) {
  for (const std::string path : {"/leak.txt", "/missing", "/../x"}) {
    http::Response res = Get(path);
    EXPECT_EQ(res.status, 404) << path;
    EXPECT_EQ(res.get_header_value("Content-Security-Policy"), kPageCsp) << path;
    EXPECT_EQ(res.get_header_value("X-Content-Type-Options"), "nosniff") << path;
    EXPECT_EQ(nlohmann::json::parse(res.body)["error"]["field"], "path") << path;
    EXPECT_EQ(res.body.find("outside the root"), std::string::npos);
  }
}

TEST(StaticFilesParseTest, RangesAsRfc9110SaysAndNoMore) {
  using K = ByteRange::Kind;
  EXPECT_EQ(ParseRange("bytes=0-", 10).kind, K::kOne);
  EXPECT_EQ(ParseRange("bytes=0-", 10).last, 9u);
  EXPECT_EQ(ParseRange("bytes=2-100", 10).last, 9u);
  EXPECT_EQ(ParseRange(" Bytes = 3-4 ", 10).first, 3u);
  EXPECT_EQ(ParseRange("bytes=-100", 10).first, 0u);
  EXPECT_EQ(ParseRange("bytes=10-", 10).kind, K::kUnsatisfiable);
  EXPECT_EQ(ParseRange("bytes=0-0", 0).kind, K::kUnsatisfiable);
  EXPECT_EQ(ParseRange("bytes=-5", 0).kind, K::kUnsatisfiable);
  EXPECT_EQ(ParseRange("bytes=0-1,5-6", 10).kind, K::kWhole);
  EXPECT_EQ(ParseRange("bytes=0-1, ,5-", 10).kind, K::kWhole);
  for (const std::string bad : {"", "bytes", "bytes=", "bytes=-", "bytes=5-1", "bytes=a-b", "bytes=+1-2", "bytes=0-1,x",
                                "bytes=1-2-3", "bytesx=1-2", "bytes=99999999999999999999-", "items=0-1"}) {
    EXPECT_EQ(ParseRange(bad, 10).kind, K::kMalformed) << bad;
  }
}

TEST(StaticFilesParseTest, ControlCharactersAndTypes) {
  EXPECT_EQ(ControlCharacterIn("/index.html"), "");
  EXPECT_EQ(ControlCharacterIn("/caf\xC3\xA9.html"), "");
  EXPECT_EQ(ControlCharacterIn(std::string("/index.html\0.htm", 16)), "byte 0x00 at offset 11");
  EXPECT_EQ(ControlCharacterIn("/a\nb"), "byte 0x0A at offset 2");
  EXPECT_EQ(ControlCharacterIn("/a\x7f"), "byte 0x7F at offset 2");
  EXPECT_EQ(ControlCharacterIn("/a\xC2\x85"), "U+0085 at offset 2");
  EXPECT_EQ(MimeTypeOf("/x/app.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(MimeTypeOf("/INDEX.HTML"), "text/html; charset=utf-8");
  EXPECT_EQ(MimeTypeOf("/a.svg"), "image/svg+xml");
  EXPECT_EQ(MimeTypeOf("/a.dir/noext"), "application/octet-stream");
  EXPECT_EQ(MimeTypeOf("/a.unknown"), "application/octet-stream");
}

}  // namespace
}  // namespace vigil::server
