// Hardening, for real: a real vigild on loopback ports and its SQLite
// file, raw sockets for what a well-behaved client would not send, signals,
// a second vigild. Each test says which limit it holds and what a client
// could do to vigild without it. Every wait is for a condition (a log line,
// a reply, an exit), and bounded.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/client_unary_call.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sqlite3.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/grpc_health.h"
#include "tests/process.h"
#include "tests/process_checks.h"
#include "tests/raw_socket.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"

namespace vigil {
namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;
using test_util::Process;
using test_util::ScratchDir;
using test_util::Vigild;
using test_util::Connect;
using test_util::GrpcHealth;
using test_util::Rss;
using test_util::SendAll;
using test_util::StatusOf;

const std::string kToken = "hardening-test-token";

// A one-trial spec, `pad` bytes of description longer.
std::string Spec(std::size_t pad = 0) {
  Json j = Json::parse(R"({"name": "hardening", "base_seed": 1, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [2]}})");
  if (pad) j["description"] = std::string(pad, 'x');
  return j.dump();
}

// What arrives on `fd` within `ms` or until the peer closes, or a whole
// response with a Content-Length is in.
std::string ReadReply(int fd, int ms) {
  std::string in;
  const auto end = Clock::now() + std::chrono::milliseconds(ms);
  char buf[4096];
  while (Clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
    if (poll(&p, 1, static_cast<int>(std::max<long>(1, left))) <= 0) continue;
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    in.append(buf, static_cast<std::size_t>(n));
    const auto head = in.find("\r\n\r\n");
    const auto cl = in.find("Content-Length: ");
    if (head != std::string::npos && cl != std::string::npos && cl < head &&
        in.size() >= head + 4 + std::stoul(in.substr(cl + 16))) {
      break;
    }
  }
  return in;
}

// What arrives on `fd` until it holds `text` (or `ms` pass, or the peer
// closes).
std::string ReadUntil(int fd, const std::string& text, int ms) {
  return test_util::ReadUntil(fd, text, Clock::now() + std::chrono::milliseconds(ms));
}

std::string Chunked(const std::string& data) {
  char size[32];
  std::snprintf(size, sizeof size, "%zx\r\n", data.size());
  return size + data + "\r\n";
}

class HardeningTest : public ::testing::Test {
 protected:
  void Start(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"--token-file", dir_.Write("token", kToken + "\n")};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<Vigild>(dir_, args);
    ASSERT_TRUE(server_->Start()) << server_->Log();
  }
  httplib::Result Get(const std::string& path, int timeout_s = 10) {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_connection_timeout(timeout_s, 0);
    cli.set_read_timeout(timeout_s, 0);
    return cli.Get(path, {{"Authorization", "Bearer " + kToken}});
  }
  pid_t pid() const { return server_->pid(); }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
};

// A chunked body is held to --max-request-bytes before the token is
// checked and after it: read whole before the 401, 500 MiB would take
// vigild's memory, and a 10 MB body with the token must be refused too.
TEST_F(HardeningTest, ChunkedBodiesAreHeldToTheLimitBeforeAndAfterTheToken) {
  ASSERT_NO_FATAL_FAILURE(Start({"--max-request-bytes", "65536"}));
  const std::int64_t rss_before = Rss(pid());
  ASSERT_GT(rss_before, 0);

  // Without the token: 64 MiB offered in chunks of 64 KiB. vigild answers
  // 401 without reading the body and closes; the sender stops when its
  // writes fail. Its memory must not have grown by anything like 64 MiB.
  {
    const int fd = Connect(server_->rest_port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                            "Transfer-Encoding: chunked\r\n\r\n"));
    const std::string chunk = Chunked(std::string(64 << 10, ' '));
    std::size_t sent = 0;
    for (int i = 0; i < 1024 && SendAll(fd, chunk); ++i) sent += chunk.size();
    const std::string reply = ReadReply(fd, 5000);
    close(fd);
    EXPECT_LT(sent, std::size_t{64} << 20) << "vigild read the whole body of a caller without the token";
    if (!reply.empty()) {
      EXPECT_EQ(StatusOf(reply), 401) << reply.substr(0, 300);
    }
  }
  const std::int64_t grown = Rss(pid()) - rss_before;
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(grown, 16 << 20) << "vigild's memory grew by " << grown << " bytes for a refused body";
  }

  // With the token: a chunked spec over the limit is 413, naming the body.
  auto post_chunked = [&](const std::string& body, std::size_t piece) {
    const int fd = Connect(server_->rest_port());
    EXPECT_GE(fd, 0);
    std::string out = "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nAuthorization: Bearer " +
                      kToken + "\r\nTransfer-Encoding: chunked\r\n\r\n";
    for (std::size_t at = 0; at < body.size(); at += piece) out += Chunked(body.substr(at, piece));
    out += "0\r\n\r\n";
    SendAll(fd, out);  // may fail part-way once vigild has answered
    const std::string reply = ReadReply(fd, 10000);
    close(fd);
    return reply;
  };
  const std::string big = post_chunked(Spec(1 << 20), 16 << 10);
  EXPECT_EQ(StatusOf(big), 413) << big.substr(0, 400);
  EXPECT_NE(big.find("\"field\":\"body\""), std::string::npos) << big.substr(0, 400);
  EXPECT_NE(big.find("65536"), std::string::npos) << big.substr(0, 400);
  // Chunked within the limit is fine, in small chunks too.
  const std::string small = post_chunked(Spec(1000), 100);
  EXPECT_EQ(StatusOf(small), 201) << small.substr(0, 400);
  // Only that one sweep was stored, and the server still answers.
  auto list = Get("/api/v1/sweeps");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(Json::parse(list->body)["sweeps"].size(), 1u) << list->body.substr(0, 400);
}

// The limit holds for every body: a compressed body is held to the
// limit by its decoded bytes (httplib decompresses it before any handler),
// else 64 KiB of gzip would stand for megabytes.
TEST_F(HardeningTest, CompressedBodiesAreHeldToTheLimitByTheirDecodedBytes) {
  ASSERT_NO_FATAL_FAILURE(Start({"--max-request-bytes", "65536"}));
  httplib::Client cli("127.0.0.1", server_->rest_port());
  cli.set_compress(true);  // Content-Encoding: gzip
  cli.set_read_timeout(10, 0);
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  auto big = cli.Post("/api/v1/sweeps", auth, Spec(1 << 20), "application/json");
  ASSERT_TRUE(big) << httplib::to_string(big.error());
  EXPECT_EQ(big->status, 413) << big->body.substr(0, 400);
  EXPECT_EQ(Json::parse(big->body, nullptr, false)["error"].value("field", ""), "body") << big->body.substr(0, 400);
  auto small = cli.Post("/api/v1/sweeps", auth, Spec(1000), "application/json");
  ASSERT_TRUE(small) << httplib::to_string(small.error());
  EXPECT_EQ(small->status, 201) << small->body.substr(0, 400);
  auto list = Get("/api/v1/sweeps");
  ASSERT_TRUE(list);
  EXPECT_EQ(Json::parse(list->body)["sweeps"].size(), 1u) << list->body.substr(0, 400);
}

// POST …:cancel with no body and no Content-Length (as `curl -X POST`
// sends it) is an empty body, answered at once, not a wait for a body
// until the read times out.
TEST_F(HardeningTest, PostWithNoBodyAtAllIsAnEmptyBody) {
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Client cli("127.0.0.1", server_->rest_port());
  auto created = cli.Post("/api/v1/sweeps", {{"Authorization", "Bearer " + kToken}}, Spec(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const int fd = Connect(server_->rest_port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, "POST /api/v1/sweeps/1:cancel HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken +
                              "\r\n\r\n"));
  const std::string reply = ReadReply(fd, 5000);
  close(fd);
  ASSERT_EQ(StatusOf(reply), 200) << reply.substr(0, 400);
  EXPECT_NE(reply.find("\"state\":\"cancelled\""), std::string::npos) << reply.substr(0, 400);
}

// Slow sockets (a header byte a second) must not hold every REST thread.
// Here: twice as many slow sockets as threads, each reopened
// as soon as vigild drops it, while an authorised client keeps calling.
// The header timeout is the default (10 s): what frees the threads in time
// is the 1 s vigild gives headers while other connections wait.
TEST_F(HardeningTest, SlowClientsDoNotStarveAnAuthorisedClient) {
  constexpr int kThreads = 4, kSlow = 2 * kThreads, kBoundMs = 5000;
  ASSERT_NO_FATAL_FAILURE(Start({"--http-threads", std::to_string(kThreads)}));
  const int port = server_->rest_port();
  std::atomic<bool> stop{false};
  std::atomic<int> dropped{0};
  std::thread slowloris([&] {
    std::vector<int> fds(kSlow, -1);
    const std::string request = "GET /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nX-Slow: ";
    std::vector<std::size_t> sent(kSlow, 0);
    while (!stop) {
      for (int i = 0; i < kSlow; ++i) {
        if (fds[i] < 0) {
          fds[i] = Connect(port);
          sent[i] = 0;
        }
        if (fds[i] < 0) continue;
        // One more byte of a header that never ends; a failed write or a
        // reply means vigild dropped it.
        const char byte = sent[i] < request.size() ? request[sent[i]] : 'a';
        pollfd p{fds[i], POLLIN, 0};
        if (send(fds[i], &byte, 1, MSG_NOSIGNAL) != 1 || poll(&p, 1, 0) > 0) {
          close(fds[i]);
          fds[i] = -1;
          ++dropped;
          continue;
        }
        ++sent[i];
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the attack's pace, not a wait for vigild
    }
    for (int fd : fds) {
      if (fd >= 0) close(fd);
    }
  });
  // Let the slow sockets take every thread first: wait until vigild has
  // dropped some, so the pool is known to have been full of them.
  test_util::WaitFor([&] { return dropped >= kThreads; }, 10, 20);
  EXPECT_GE(dropped.load(), kThreads) << "vigild never dropped a slow client";

  // The real client: every call answered, each within a bound (it may wait
  // behind slow sockets queued before it, each cut at the header deadline).
  int answered = 0;
  const auto test_end = Clock::now() + std::chrono::seconds(5);
  while (Clock::now() < test_end) {
    const auto t0 = Clock::now();
    auto r = Get("/api/v1/sweeps", 10);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
    ASSERT_TRUE(r) << "no answer: " << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 200) << r->body;
    EXPECT_LT(ms, kBoundMs) << "an authorised call waited " << ms << " ms";
    ++answered;
  }
  stop = true;
  slowloris.join();
  EXPECT_GE(answered, 2);
  EXPECT_TRUE(server_->running());
}

// SIGTERM stops vigild cleanly (exit 0 and its shutdown line), not by the
// signal's default action (exit 143): the signals are blocked before
// gRPC starts its threads, so none of them takes SIGTERM.
TEST(VigildSignalTest, SigtermStopsVigildCleanlyEveryTime) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    SCOPED_TRACE("attempt " + std::to_string(attempt));
    ScratchDir dir;
    Vigild server(dir, {});
    ASSERT_TRUE(server.Start()) << server.Log();
    // A live event stream stays open through the shutdown: a sweep no
    // worker runs never ends on its own.
    httplib::Client cli("127.0.0.1", server.rest_port());
    auto created = cli.Post("/api/v1/sweeps", Spec(), "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const int fd = Connect(server.rest_port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/v1/sweeps/1/events HTTP/1.1\r\nHost: x\r\n\r\n"));
    const std::string first = ReadUntil(fd, "event: progress", 10000);
    ASSERT_NE(first.find("event: progress"), std::string::npos) << first;

    server.Kill(SIGTERM);
    EXPECT_EQ(server.Wait(15), 0) << server.Log();
    close(fd);
    const std::string log = server.Log();
    EXPECT_NE(log.find("shutting down"), std::string::npos) << log;
    EXPECT_NE(log.find("closing the database"), std::string::npos) << log;
    EXPECT_NE(log.find("vigild stopped"), std::string::npos) << log;
  }
}

// A second vigild on the same ports or database is refused: with
// SO_REUSEPORT two would share the calls and race on the database.
TEST(VigildExclusiveTest, SecondVigildOnTheSamePortsOrDatabaseIsRefused) {
  ScratchDir dir, other;
  Vigild first(dir, {});
  ASSERT_TRUE(first.Start()) << first.Log();
  const std::string grpc_port = std::to_string(test_util::PortOf(first.grpc_address()));
  const std::string rest_port = std::to_string(first.rest_port());
  auto second = [&](const std::string& db, const std::string& listen, const std::string& http) {
    auto p = std::make_unique<Process>(std::vector<std::string>{Vigild::Binary(), "--db", db, "--listen", listen,
                                                                "--http-listen", http, "--maps",
                                                                VIGIL_SHARED_MAPS_DIR},
                                       other.str() + "/second-" + std::to_string(getpid()) + "-" +
                                           std::to_string(Clock::now().time_since_epoch().count()) + ".log");
    const int code = p->Wait(20);
    return std::make_pair(code, p->Log());
  };
  const std::string other_db = other.str() + "/other.db";
  auto [code_db, log_db] = second(first.db(), "127.0.0.1:0", "127.0.0.1:0");
  EXPECT_EQ(code_db, 1) << log_db;
  EXPECT_NE(log_db.find("in use by another vigild"), std::string::npos) << log_db;
  EXPECT_NE(log_db.find(first.db()), std::string::npos) << log_db;

  auto [code_grpc, log_grpc] = second(other_db, "127.0.0.1:" + grpc_port, "127.0.0.1:0");
  EXPECT_EQ(code_grpc, 1) << log_grpc;
  EXPECT_NE(log_grpc.find("cannot listen on 127.0.0.1:" + grpc_port), std::string::npos) << log_grpc;

  auto [code_rest, log_rest] = second(other.str() + "/third.db", "127.0.0.1:0", "127.0.0.1:" + rest_port);
  EXPECT_EQ(code_rest, 1) << log_rest;
  EXPECT_NE(log_rest.find("--http-listen: cannot bind 127.0.0.1:" + rest_port), std::string::npos) << log_rest;

  // The first one is untouched, and its database is free again once it
  // has stopped.
  EXPECT_TRUE(first.running());
  httplib::Client cli("127.0.0.1", first.rest_port());
  auto r = cli.Get("/api/v1/sweeps");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
}

// A hard link to the database, or a symlink, is the same file under
// another name: a second vigild started on it must be refused too (the
// lock beside the database is per name; the one on the file itself is
// not). Once the first stops, the link serves.
TEST(VigildExclusiveTest, SecondVigildOnAHardLinkOrSymlinkToTheDatabaseIsRefused) {
  ScratchDir dir, other;
  Vigild first(dir, {});
  ASSERT_TRUE(first.Start()) << first.Log();
  const std::string hard = other.str() + "/hard-link.db", soft = other.str() + "/symlink.db";
  ASSERT_EQ(link(first.db().c_str(), hard.c_str()), 0) << std::strerror(errno);
  ASSERT_EQ(symlink(first.db().c_str(), soft.c_str()), 0) << std::strerror(errno);
  for (const std::string& db : {hard, soft}) {
    Process p({Vigild::Binary(), "--db", db, "--listen", "127.0.0.1:0", "--http-listen", "127.0.0.1:0", "--maps",
               VIGIL_SHARED_MAPS_DIR},
              db + ".log");
    const int code = p.Wait(20);
    EXPECT_EQ(code, 1) << db << ": " << p.Log();
    EXPECT_NE(p.Log().find("in use by another vigild"), std::string::npos) << p.Log();
    EXPECT_NE(p.Log().find(db), std::string::npos) << p.Log();
    if (code == -1) p.Kill(SIGKILL);
  }
  EXPECT_TRUE(first.running());

  first.Kill(SIGTERM);
  ASSERT_EQ(first.Wait(30), 0) << first.Log();
  Process again({Vigild::Binary(), "--db", hard, "--listen", "127.0.0.1:0", "--http-listen", "127.0.0.1:0",
                 "--maps", VIGIL_SHARED_MAPS_DIR},
                other.str() + "/again.log");
  EXPECT_TRUE(again.WaitForLog("\nlistening on ")) << again.Log();
  EXPECT_TRUE(again.running()) << again.Log();
}

// One statement on the database through a connection of the test's own.
void Sql(const std::string& db, const std::string& sql) {
  sqlite3* c = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &c, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
  sqlite3_busy_timeout(c, 10000);
  char* err = nullptr;
  const int rc = sqlite3_exec(c, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(c);
}

// A sweep named with terminal escapes, U+202E or NUL is refused, naming
// the character, and `vigil list` and `status` escape what they print, so
// a name cannot rewrite a user's terminal.
TEST_F(HardeningTest, NamesWithControlCharactersAreRefusedAndTheCliEscapesWhatItPrints) {
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Client cli("127.0.0.1", server_->rest_port());
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  const std::vector<std::pair<std::string, std::string>> names = {
      {"x\x1b[2Jy", "U+001B"}, {"evil\xe2\x80\xaegpj.exe", "U+202E"}, {std::string("a\0b", 3), "U+0000"},
      {"two\nlines", "U+000A"}, {"c1\xc2\x9b" "31m", "U+009B"}};
  for (const auto& [name, code] : names) {
    Json spec = Json::parse(Spec());
    spec["name"] = name;
    auto r = cli.Post("/api/v1/sweeps", auth, spec.dump(), "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << code << ": " << r->body;
    const Json e = Json::parse(r->body, nullptr, false)["error"];
    EXPECT_EQ(e.value("field", ""), "/name") << r->body;
    EXPECT_NE(e.value("message", "").find(code), std::string::npos) << r->body;
  }
  // Plain Unicode is a name like any other.
  Json fine = Json::parse(Spec());
  fine["name"] = "Büro – Flur 2";
  auto ok = cli.Post("/api/v1/sweeps", auth, fine.dump(), "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 201) << ok->body;

  // A name already in the database (written there by hand, or by a vigild
  // that did not check names) is printed escaped.
  Sql(server_->db(), "UPDATE sweeps SET name = 'pre' || char(27) || '[2J' || char(8238) || 'x' WHERE id = 1");
  const std::string server = " --server " + server_->grpc_address() + " --token-file " + dir_.str() + "/token";
  for (const std::string& command : {std::string("list"), std::string("status 1")}) {
    const auto out = test_util::RunCommand(std::string(VIGIL_CLI_PATH) + " " + command + server);
    EXPECT_EQ(out.exit_code, 0) << out.out;
    EXPECT_EQ(out.out.find('\x1b'), std::string::npos) << command << " printed an escape: " << out.out;
    EXPECT_EQ(out.out.find("\xe2\x80\xae"), std::string::npos) << command << " printed U+202E: " << out.out;
    EXPECT_NE(out.out.find("pre\\u{1B}[2J\\u{202E}x"), std::string::npos) << command << ": " << out.out;
  }
}

// Found reading the code: /results.csv logged a store error mid-stream and
// then ended the response normally, so the client had a truncated CSV with
// HTTP 200 and no way to tell. The stream must be aborted instead. The
// store fails for real: its trials table is renamed away by a connection
// of the test's own, which the sweep itself (GetSweep, before the stream
// starts) does not need, and the export (after the header line is out)
// does.
TEST_F(HardeningTest, ResultsCsvIsAbortedWhenTheStoreFailsMidStream) {
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Client cli("127.0.0.1", server_->rest_port());
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  auto created = cli.Post("/api/v1/sweeps", auth, Spec(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  auto whole = Get("/api/v1/sweeps/1/results.csv");
  ASSERT_TRUE(whole);
  ASSERT_EQ(whole->status, 200);

  Sql(server_->db(), "ALTER TABLE trials RENAME TO trials_away");
  const int fd = Connect(server_->rest_port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, "GET /api/v1/sweeps/1/results.csv HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken +
                              "\r\n\r\n"));
  const std::string in = ReadReply(fd, 10000);  // until vigild closes
  close(fd);
  auto broken = Get("/api/v1/sweeps/1/results.csv");
  EXPECT_FALSE(broken) << "httplib's client took the aborted CSV for a whole one";
  Sql(server_->db(), "ALTER TABLE trials_away RENAME TO trials");
  ASSERT_EQ(StatusOf(in), 200) << in.substr(0, 300);
  EXPECT_NE(in.find(whole->body.substr(0, whole->body.find('\n'))), std::string::npos)
      << "the header line was not sent: " << in.substr(0, 600);
  // No last chunk: the client knows the table is not whole.
  EXPECT_FALSE(in.size() >= 5 && in.compare(in.size() - 5, 5, "0\r\n\r\n") == 0)
      << "the CSV ended as if it were whole: " << in.substr(0, 600);
  EXPECT_NE(server_->Log().find("the response is aborted"), std::string::npos) << server_->Log();
  // Once the store is back, the table is whole again.
  auto again = Get("/api/v1/sweeps/1/results.csv");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(again->body, whole->body);
}

// /healthz and the gRPC health service say whether the database answers
// and can be written, not merely that vigild runs. A read-only bind mount of the database's folder needs
// root; skipped otherwise.
TEST_F(HardeningTest, HealthSaysWhetherTheDatabaseCanBeWritten) {
  ASSERT_NO_FATAL_FAILURE(Start());
  auto health = [&] {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    auto r = cli.Get("/healthz");  // no token needed
    return r ? std::make_pair(r->status, Json::parse(r->body, nullptr, false)) : std::make_pair(-1, Json());
  };
  auto [status, body] = health();
  EXPECT_EQ(status, 200);
  EXPECT_EQ(body, Json({{"status", "SERVING"}, {"database", "ok"}}));
  EXPECT_EQ(GrpcHealth(server_->grpc_address()), 1);

  const std::string folder = dir_.str();
  if (mount(folder.c_str(), folder.c_str(), nullptr, MS_BIND, nullptr) != 0) {
    GTEST_SKIP() << "cannot bind-mount a folder read-only: " << std::strerror(errno);
  }
  const bool ro = mount(nullptr, folder.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) == 0;
  auto wait_for = [&](int want_http, int want_grpc) {
    // 60 s: each try opens a gRPC channel, seconds under TSan on a busy
    // machine.
    return test_util::WaitFor(
        [&] { return health().first == want_http && GrpcHealth(server_->grpc_address()) == want_grpc; }, 60, 100);
  };
  if (ro) {
    EXPECT_TRUE(wait_for(503, 2)) << health().second.dump();
    const Json j = health().second;
    EXPECT_EQ(j.value("status", ""), "NOT_SERVING");
    EXPECT_EQ(j.value("database", "").rfind("read-only: ", 0), 0u) << j.dump();
    // Reads go on all the same.
    auto list = Get("/api/v1/sweeps");
    ASSERT_TRUE(list);
    EXPECT_EQ(list->status, 200);
  }
  ASSERT_EQ(umount2(folder.c_str(), MNT_DETACH), 0) << std::strerror(errno);
  ASSERT_TRUE(ro) << "cannot remount read-only";
  EXPECT_TRUE(wait_for(200, 1)) << health().second.dump();
}

// A cancelled sweep's running trial must not run on to its end (10^7
// steps: minutes to hours) while the worker's other leases sit unrun and
// expire. The worker must stop it between two steps once a heartbeat
// says its sweep was cancelled, report nothing for it, and go on with the
// next sweep on the same (one) thread.
TEST_F(HardeningTest, CancelStopsARunningTrialAndItsWorkerGoesOn) {
  ASSERT_NO_FATAL_FAILURE(Start({"--max-trial-steps", "10000000", "--heartbeat-ms", "100"}));
  httplib::Client cli("127.0.0.1", server_->rest_port());
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  Json endless = Json::parse(Spec());
  endless["name"] = "endless";
  endless["fixed"] = {{"steps", 10000000}};
  auto a = cli.Post("/api/v1/sweeps", auth, endless.dump(), "application/json");
  ASSERT_TRUE(a);
  ASSERT_EQ(a->status, 201) << a->body;
  Process worker({VIGIL_WORKER_PATH, "--server", server_->grpc_address(), "--threads", "1", "--token-file",
                  dir_.str() + "/token", "--map-path", VIGIL_SHARED_MAPS_DIR, "--log-level", "debug"},
                 dir_.str() + "/worker.log");
  auto sweep = [&](int id) {
    auto r = Get("/api/v1/sweeps/" + std::to_string(id));
    return r && r->status == 200 ? Json::parse(r->body, nullptr, false)["sweep"] : Json::object();
  };
  ASSERT_TRUE(test_util::WaitFor([&] { return sweep(1).value("leased", 0) == 1; }, 60)) << worker.Log();
  auto c = cli.Post("/api/v1/sweeps/1:cancel", auth, "", "application/json");
  ASSERT_TRUE(c);
  ASSERT_EQ(c->status, 200) << c->body;
  // The worker says it stopped the trial midway, not at its end.
  ASSERT_TRUE(worker.WaitForLog("sweep 1 trial 0: sweep cancelled; trial stopped after step ", 60)) << worker.Log();
  const std::string log = worker.Log();
  const std::size_t at = log.find("stopped after step ") + 19;
  EXPECT_LT(std::atoll(log.c_str() + at), 10000000) << log;
  EXPECT_NE(log.find(" of 10000000", at), std::string::npos) << log;
  // The same thread runs the next sweep, and nothing was stored for the stopped trial.
  auto b = cli.Post("/api/v1/sweeps", auth, Spec(), "application/json");
  ASSERT_TRUE(b);
  ASSERT_EQ(b->status, 201) << b->body;
  ASSERT_TRUE(test_util::WaitFor([&] { return sweep(2).value("state", "") == "done"; }, 60)) << worker.Log();
  const Json one = sweep(1);
  EXPECT_EQ(one.value("state", ""), "cancelled") << one.dump();
  EXPECT_EQ(one.value("done", -1), 0) << one.dump();
  EXPECT_EQ(one.value("leased", -1), 0) << one.dump();
}

// Trial length is bounded on vigild (--max-trial-steps),
// for new sweeps; the error names the spec path of the longest trial.
// Expanding a spec is checked the same way.
TEST_F(HardeningTest, TrialsLongerThanTheServersLimitAreRefused) {
  ASSERT_NO_FATAL_FAILURE(Start({"--max-trial-steps", "50000"}));
  httplib::Client cli("127.0.0.1", server_->rest_port());
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  Json fixed = Json::parse(Spec());
  fixed["fixed"] = {{"steps", 50001}};
  Json grid = Json::parse(Spec());
  grid["grid"]["steps"] = {2000, 60000};
  // Expanding a spec (what the page shows before "create") applies the
  // same check as creating it.
  for (const auto& [spec, path] : {std::pair{fixed, std::string("/fixed/steps")}, {grid, "/grid/steps/1"}}) {
    for (const char* route : {"/api/v1/sweeps", "/api/v1/sweeps:expand"}) {
      auto r = cli.Post(route, auth, spec.dump(), "application/json");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 400) << route << ": " << r->body;
      const Json e = Json::parse(r->body, nullptr, false)["error"];
      EXPECT_EQ(e.value("field", ""), path) << route << ": " << r->body;
      EXPECT_NE(e.value("message", "").find("over this server's limit of 50000"), std::string::npos)
          << route << ": " << r->body;
    }
  }
  auto list = Get("/api/v1/sweeps");
  ASSERT_TRUE(list);
  EXPECT_TRUE(Json::parse(list->body)["sweeps"].empty()) << list->body;  // nothing stored
  fixed["fixed"]["steps"] = 50000;  // at the limit: fine
  auto expanded = cli.Post("/api/v1/sweeps:expand", auth, fixed.dump(), "application/json");
  ASSERT_TRUE(expanded);
  EXPECT_EQ(expanded->status, 200) << expanded->body;
  auto ok = cli.Post("/api/v1/sweeps", auth, fixed.dump(), "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 201) << ok->body;
}

}  // namespace
}  // namespace vigil
