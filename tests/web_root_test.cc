// The page's static files as a hostile client meets them, for real: a
// vigild with a token serving a web root on loopback, raw sockets for the
// requests a browser would never send (1,024 byte ranges, a Range of
// 8 KB, NUL and newlines in a path, '..' encoded every way), and a
// temporary web root with symlinks that leave it. The files need no token;
// none of this may cost vigild memory per range, serve a byte from outside
// the root, or answer without the page's security headers.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/process.h"
#include "tests/raw_socket.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"

namespace vigil {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;
using test_util::Connect;
using test_util::Rss;
using test_util::ScratchDir;
using test_util::SendAll;
using test_util::StatusOf;
using test_util::Vigild;

const std::string kToken = "web-root-test-token";
const std::string kOutsideMarker = "outside-the-web-root-b7f3";

// A raw reply: status, headers (names lower-cased), body.
struct Reply {
  int status = -1;
  std::map<std::string, std::string> headers;
  std::string body;
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

Reply Parse(const std::string& raw) {
  Reply r;
  r.status = StatusOf(raw);
  const auto head_end = raw.find("\r\n\r\n");
  if (head_end == std::string::npos) return r;
  std::size_t at = raw.find("\r\n") + 2;
  while (at < head_end) {
    const auto eol = raw.find("\r\n", at);
    const std::string line = raw.substr(at, eol - at);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string name = line.substr(0, colon);
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      r.headers[name] = line.substr(line.find_first_not_of(' ', colon + 1));
    }
    at = eol + 2;
  }
  r.body = raw.substr(head_end + 4);
  return r;
}

// One request on its own connection ("Connection: close" added), the
// reply read until vigild closes (or 20 s).
Reply Raw(int port, const std::string& method, const std::string& target, const std::string& headers = "") {
  const int fd = Connect(port);
  if (fd < 0) return {};
  SendAll(fd, method + " " + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n" + headers + "\r\n");
  const std::string raw = test_util::ReadUntil(fd, "\x01never\x02", Clock::now() + std::chrono::seconds(20));
  close(fd);
  return Parse(raw);
}

void ExpectPageHeaders(const Reply& r, const std::string& what) {
  EXPECT_NE(r.header("content-security-policy").find("default-src 'self'"), std::string::npos) << what;
  EXPECT_NE(r.header("content-security-policy").find("frame-ancestors 'none'"), std::string::npos) << what;
  EXPECT_EQ(r.header("x-content-type-options"), "nosniff") << what;
}

class WebRootTest : public ::testing::Test {
 protected:
  void Start(const std::string& web_root) {
    server_ = std::make_unique<Vigild>(
        dir_, std::vector<std::string>{"--token-file", dir_.Write("token", kToken + "\n"), "--web-root", web_root});
    ASSERT_TRUE(server_->Start()) << server_->Log();
  }
  int port() const { return server_->rest_port(); }

  // A web root of every kind of file, with symlinks that leave it (to a
  // file and to a folder holding the marker) and one that stays inside.
  std::string MakeRoot() {
    dir_.Write("outside/secret.txt", kOutsideMarker);
    dir_.Write("outside/token", kOutsideMarker);
    const std::string root = dir_.str() + "/web";
    dir_.Write("web/index.html", "<!doctype html><title>t</title>");
    dir_.Write("web/app.mjs", "export const a = 1;\n");
    dir_.Write("web/style.css", "body{}");
    dir_.Write("web/pic.svg", "<svg xmlns='http://www.w3.org/2000/svg'/>");
    dir_.Write("web/pic.png", std::string("\x89PNG\r\n\x1a\n", 8));
    dir_.Write("web/data.json", "{}");
    dir_.Write("web/blob.bin", "xyz");
    dir_.Write("web/pages/view.js", "export {};\n");
    fs::create_symlink(dir_.str() + "/outside/secret.txt", root + "/leak.txt");
    fs::create_symlink(dir_.str() + "/outside", root + "/leakdir");
    fs::create_symlink("pages/view.js", root + "/alias.js");
    return root;
  }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
};

// A 3 KB request asking for 1,024 ranges "0-" of the vendored script made a
// 149 MB body each; ten clients that never read took vigild to 2.4 GB.
// Several ranges now get the whole file once, streamed from the file as the
// socket takes it: the clients that read nothing cost vigild a buffer each.
TEST_F(WebRootTest, ManyRangesFromClientsThatNeverReadCostNoMemory) {
  ASSERT_NO_FATAL_FAILURE(Start(VIGIL_WEB_ROOT));
  const std::string script = "/vendor/uplot/uPlot.esm.js";
  const auto size = fs::file_size(std::string(VIGIL_WEB_ROOT) + script);
  std::string ranges = "bytes=0-";
  for (int i = 1; i < 1024; ++i) ranges += ",0-";
  const std::int64_t rss_before = Rss(server_->pid());
  ASSERT_GT(rss_before, 0);

  constexpr int kClients = 8;
  std::vector<int> fds;
  for (int i = 0; i < kClients; ++i) {
    const int fd = Connect(port());
    ASSERT_GE(fd, 0);
    // A small receive buffer: the client reads the status line and
    // nothing after it.
    int small = 4096;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    ASSERT_TRUE(SendAll(fd, "GET " + script + " HTTP/1.1\r\nHost: x\r\nRange: " + ranges + "\r\n\r\n"));
    fds.push_back(fd);
  }
  // Each answer has started (its head is out): whatever vigild holds for
  // it, it holds now.
  for (int fd : fds) {
    const Reply head = Parse(test_util::ReadUntil(fd, "\r\n\r\n", Clock::now() + std::chrono::seconds(60)));
    EXPECT_EQ(head.status, 200) << "several ranges get the whole file";
    EXPECT_EQ(head.header("content-length"), std::to_string(size));
    EXPECT_EQ(head.header("content-range"), "");
  }
  const std::int64_t grown = Rss(server_->pid()) - rss_before;
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(grown, 32 << 20) << kClients << " clients of 1,024 ranges grew vigild by " << grown << " bytes";
  }
  for (int fd : fds) close(fd);
  EXPECT_TRUE(server_->running()) << server_->Log();

  // vigild serves on, and a single range is what it asks for.
  const std::string file = test_util::ReadAll(std::string(VIGIL_WEB_ROOT) + script);
  Reply r = Raw(port(), "GET", script, "Range: bytes=100-299\r\n");
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.header("content-range"), "bytes 100-299/" + std::to_string(size));
  EXPECT_EQ(r.body, file.substr(100, 200));
  ExpectPageHeaders(r, "206");
}

TEST_F(WebRootTest, SingleRangesAreServedAndBadOnesAre416) {
  ASSERT_NO_FATAL_FAILURE(Start(VIGIL_WEB_ROOT));
  const std::string script = "/vendor/uplot/uPlot.esm.js";
  const std::string file = test_util::ReadAll(std::string(VIGIL_WEB_ROOT) + script);
  std::string total = "/";  // (not "/" + to_string: gcc 12 -O2 warns of a false overlap)
  total += std::to_string(file.size());

  Reply r = Raw(port(), "GET", script, "Range: bytes=0-0\r\n");
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.header("content-range"), "bytes 0-0" + total);
  EXPECT_EQ(r.body, file.substr(0, 1));
  r = Raw(port(), "GET", script, "Range: bytes=-500\r\n");
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.header("content-range"), "bytes " + std::to_string(file.size() - 500) + "-" +
                                           std::to_string(file.size() - 1) + total);
  EXPECT_EQ(r.body, file.substr(file.size() - 500));
  r = Raw(port(), "GET", script, "Range: bytes=140000-\r\n");
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.body, file.substr(140000));
  r = Raw(port(), "HEAD", script, "Range: bytes=10-19\r\n");
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.header("content-length"), "10");
  EXPECT_EQ(r.body, "");
  // The whole file, plain.
  r = Raw(port(), "GET", script);
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, file);
  EXPECT_EQ(r.header("accept-ranges"), "bytes");

  // Past the end: 416 saying the size, with the page's headers.
  r = Raw(port(), "GET", script, "Range: bytes=" + std::to_string(file.size()) + "-\r\n");
  EXPECT_EQ(r.status, 416);
  EXPECT_EQ(r.header("content-range"), "bytes *" + total);
  ExpectPageHeaders(r, "416");
  EXPECT_EQ(Json::parse(r.body, nullptr, false)["error"]["field"], "Range") << r.body;
  r = Raw(port(), "GET", script, "Range: bytes=9-1\r\n");
  EXPECT_EQ(r.status, 416);
  ExpectPageHeaders(r, "416 of a malformed range");
  EXPECT_LT(r.body.size(), 400u);

  // The longest Range httplib takes (8 KB, 2,700 ranges "0-" of a 4 kB
  // file): the whole file once, not 10.7 MB.
  std::string long_range = "bytes=0-";
  for (int i = 1; i < 2700; ++i) long_range += ",0-";
  const std::string app = test_util::ReadAll(std::string(VIGIL_WEB_ROOT) + "/app.js");
  r = Raw(port(), "GET", "/app.js", "Range: " + long_range + "\r\n");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, app);
  EXPECT_TRUE(server_->running()) << server_->Log();

  // The API ignores ranges: one copy of its answer whatever is asked.
  std::string many = "bytes=0-";
  for (int i = 1; i < 64; ++i) many += ",0-";
  r = Raw(port(), "GET", "/healthz", "Range: " + many + "\r\n");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(Json::parse(r.body, nullptr, false)["status"], "SERVING") << r.body.substr(0, 300);
  r = Raw(port(), "GET", "/api/v1/sweeps", "Range: " + many + "\r\n");
  EXPECT_EQ(r.status, 401);
  EXPECT_LT(r.body.size(), 400u) << "an error cut into 64 ranges";
}

// /index.html%00.htm was served as text/html without the page's headers.
TEST_F(WebRootTest, ControlCharactersInAPathAre400WithThePageHeaders) {
  ASSERT_NO_FATAL_FAILURE(Start(MakeRoot()));
  for (const std::string target :
       {"/index.html%00.htm", "/index.html%00.svg", "/%00", "/index.html%0a", "/index%0d%0aX-Injected:%201",
        "/index.html%1b", "/index.html%7f", "/index.html%C2%85", "/index.html%u0000", "/api/v1/sweeps%00",
        "/ind\x01" "ex.html"}) {
    const Reply r = Raw(port(), "GET", target);
    EXPECT_EQ(r.status, 400) << target;
    ExpectPageHeaders(r, target);
    EXPECT_EQ(r.header("x-injected"), "") << target;
    const Json j = Json::parse(r.body, nullptr, false);
    EXPECT_EQ(j["error"]["field"], "path") << target << ": " << r.body;
    EXPECT_NE(j["error"]["message"].get<std::string>().find("control character"), std::string::npos) << r.body;
  }
  EXPECT_EQ(Raw(port(), "HEAD", "/index.html%00.htm").status, 400);
  EXPECT_EQ(Raw(port(), "GET", "/index.html").status, 200);
}

TEST_F(WebRootTest, EveryStaticAnswerCarriesThePageHeaders) {
  ASSERT_NO_FATAL_FAILURE(Start(MakeRoot()));
  const std::map<std::string, std::string> types = {
      {"/", "text/html"},          {"/index.html", "text/html"},  {"/app.mjs", "text/javascript"},
      {"/style.css", "text/css"},  {"/pic.svg", "image/svg+xml"}, {"/pic.png", "image/png"},
      {"/data.json", "application/json"}, {"/blob.bin", "application/octet-stream"},
      {"/pages/view.js", "text/javascript"}, {"/alias.js", "text/javascript"}};
  for (const auto& [path, type] : types) {
    const Reply r = Raw(port(), "GET", path);
    EXPECT_EQ(r.status, 200) << path;
    EXPECT_EQ(r.header("content-type").rfind(type, 0), 0u) << path << ": " << r.header("content-type");
    EXPECT_EQ(r.header("cache-control"), "no-cache") << path;
    ExpectPageHeaders(r, path);
  }
  for (const std::string path : {"/missing.js", "/pages", "/nothing/", "/api/v1/nothing"}) {
    const Reply r = Raw(port(), "GET", path);
    EXPECT_EQ(r.status, 404) << path;
    ExpectPageHeaders(r, path);
  }
  // Gzip on offer: still the page's headers, and the bytes of the file.
  const Reply gz = Raw(port(), "GET", "/index.html", "Accept-Encoding: gzip\r\n");
  EXPECT_EQ(gz.status, 200);
  EXPECT_EQ(gz.header("content-encoding"), "gzip");
  ExpectPageHeaders(gz, "gzip");
}

// A symlink inside the web root was followed: /etc/passwd and the token
// file came out without a token.
TEST_F(WebRootTest, NothingOutsideTheRealWebRootIsServed) {
  ASSERT_NO_FATAL_FAILURE(Start(MakeRoot()));
  EXPECT_EQ(Raw(port(), "GET", "/alias.js").status, 200) << "a symlink that stays inside is a file of the root";
  for (const std::string target :
       {"/leak.txt", "/leakdir/secret.txt", "/leakdir/token", "/leakdir/", "/../outside/secret.txt",
        "/%2e%2e/outside/secret.txt", "/%2E%2E/outside/token", "/..%2foutside%2fsecret.txt",
        "/%2e%2e%2foutside%2fsecret.txt", "/pages/%2e%2e/%2e%2e/outside/secret.txt", "/.%2e/outside/secret.txt",
        "/%252e%252e/outside/secret.txt", "/..%5coutside%5csecret.txt", "/pages/../../outside/secret.txt",
        "/%u002e%u002e/outside/secret.txt", "//../outside/secret.txt", "/./../outside/secret.txt"}) {
    for (const char* method : {"GET", "HEAD"}) {
      const Reply r = Raw(port(), method, target);
      EXPECT_EQ(r.status, 404) << method << " " << target;
      EXPECT_EQ(r.body.find(kOutsideMarker), std::string::npos) << method << " " << target;
      ExpectPageHeaders(r, target);
    }
  }
  EXPECT_TRUE(server_->running());
}

}  // namespace
}  // namespace vigil
