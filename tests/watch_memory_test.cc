// Streams and memory held to their bounds, for real: a real vigild
// on loopback ports and its SQLite file, watches opened and then dropped
// the rude way (a TCP reset, a cancelled call), a fake worker pushing big
// telemetry frames through the real SendTelemetry, and results requests by
// the thousand. What they check is vigild's own view: its threads
// (/proc/PID/task), its memory (VmRSS), its /metrics gauges. Every wait is
// for a condition, and bounded.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/process.h"
#include "tests/process_checks.h"
#include "tests/raw_socket.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil {
namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;
using test_util::Process;
using test_util::ScratchDir;
using test_util::Vigild;
using test_util::WaitFor;
using test_util::Connect;
using test_util::ReadUntil;
using test_util::Rss;
using test_util::SendAll;
using test_util::StatusOf;

const std::string kToken = "watch-memory-test-token";

// One trial that no worker runs: it stays queued, so a watch of it never
// gets a frame.
std::string OneTrialSpec() {
  return R"({"name": "watched", "base_seed": 1, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [2]}})";
}

// 7 k x 3 algorithms x 2 PM = 42 short trials: a report with many points.
std::string ResultsSpec() {
  return R"({"name": "results", "base_seed": 5, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
    "fixed": {"steps": 700, "comm_range": 4}})";
}

// Closes with a reset (SO_LINGER 0), as a killed client's kernel would.
void Reset(int fd) {
  linger l{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof l);
  close(fd);
}

int Threads(pid_t pid) {
  std::error_code ec;
  int n = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    ++n;
  }
  return n;
}

// User + system CPU time of a process, in clock ticks.
long long CpuTicks(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close_paren = stat.rfind(')');
  if (close_paren == std::string::npos) return -1;
  std::istringstream rest(stat.substr(close_paren + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::atoll(field.c_str());
    if (i == 15) stime = std::atoll(field.c_str());
  }
  return utime + stime;
}

class WatchMemoryTest : public ::testing::Test {
 protected:
  void Start(const std::vector<std::string>& extra = {}, const std::string& db_from = "") {
    if (!db_from.empty()) std::filesystem::copy_file(db_from, dir_.str() + "/vigil.db");
    std::vector<std::string> args = {"--token-file", dir_.Write("token", kToken + "\n")};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<Vigild>(dir_, args);
    ASSERT_TRUE(server_->Start()) << server_->Log();
  }
  httplib::Result Get(const std::string& path, int timeout_s = 10) const {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_connection_timeout(timeout_s, 0);
    cli.set_read_timeout(timeout_s, 0);
    return cli.Get(path, {{"Authorization", "Bearer " + kToken}});
  }
  std::int64_t CreateSweep(const std::string& spec) const {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    auto r = cli.Post("/api/v1/sweeps", {{"Authorization", "Bearer " + kToken}}, spec, "application/json");
    EXPECT_TRUE(r);
    if (!r) return -1;
    EXPECT_EQ(r->status, 201) << r->body;
    return Json::parse(r->body, nullptr, false)["sweep"].value("id", std::int64_t{-1});
  }
  // A gauge of /metrics (first sample whose line starts with `series`); -1
  // when absent.
  double Metric(const std::string& series) const {
    auto r = Get("/metrics");
    if (!r || r->status != 200) return -1;
    std::istringstream in(r->body);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind(series + " ", 0) == 0) return std::atof(line.c_str() + series.size() + 1);
    }
    return -1;
  }
  // An SSE request on a raw socket: GET `path` with the token.
  int OpenStream(const std::string& path) const {
    const int fd = Connect(server_->rest_port());
    if (fd < 0) return -1;
    if (!SendAll(fd, "GET " + path + " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken + "\r\n\r\n")) {
      close(fd);
      return -1;
    }
    return fd;
  }
  std::unique_ptr<grpc::ClientContext> Ctx() const {
    auto c = std::make_unique<grpc::ClientContext>();
    c->AddMetadata("authorization", "Bearer " + kToken);
    return c;
  }
  std::shared_ptr<grpc::Channel> Channel() const {
    return grpc::CreateChannel(server_->grpc_address(), grpc::InsecureChannelCredentials());
  }
  pid_t pid() const { return server_->pid(); }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
};

// SSE watches of queued trials closed by TCP reset must not hold REST
// threads: a watch that never gets a frame never writes, so it has to find
// its client gone another way, or enough of them leave /healthz dead until
// a restart. Here: three times as many watches as --http-threads. Only
// the stream bound's worth are served (half the threads); the rest are
// refused at once with a 503 naming --max-streams, and /healthz and an
// authorised call answer while they are open. Then every socket is reset:
// the watches end (the gauges drop to 0) and as many can be opened again.
TEST_F(WatchMemoryTest, SseWatchesResetByTheirClientsEndAndNeverHoldTheRestThreads) {
  constexpr int kThreads = 8, kStreamBound = kThreads / 2, kWatches = 3 * kThreads;
  ASSERT_NO_FATAL_FAILURE(Start({"--http-threads", std::to_string(kThreads)}));
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  const std::string path = "/api/v1/sweeps/1/trials/0/telemetry";

  std::vector<int> fds;
  for (int i = 0; i < kWatches; ++i) {
    const int fd = OpenStream(path);
    ASSERT_GE(fd, 0) << i;
    fds.push_back(fd);
  }
  // Every one is answered: 200 and a stream, or 503 at once.
  const auto end = Clock::now() + std::chrono::seconds(10);
  // A refusal is the stream bound's (RESOURCE_EXHAUSTED, naming
  // --max-streams), or, when the sockets come faster than the pool takes
  // them (seen under TSan), the full connection queue's "too many
  // connections"; at least one must be the stream bound's.
  int streaming = 0, refused = 0, by_stream_bound = 0;
  for (int fd : fds) {
    const std::string head = ReadUntil(fd, "\r\n\r\n", end);
    const int status = StatusOf(head);
    if (status == 200) {
      ++streaming;
    } else if (status == 503) {
      ++refused;
      const std::string refusal = head + ReadUntil(fd, "}}", end);
      if (refusal.find("RESOURCE_EXHAUSTED") != std::string::npos) {
        ++by_stream_bound;
        EXPECT_NE(refusal.find("--max-streams"), std::string::npos) << refusal;
      } else {
        EXPECT_NE(refusal.find("too many connections"), std::string::npos) << refusal;
      }
    }
  }
  EXPECT_LE(streaming, kStreamBound);
  EXPECT_GE(streaming, 1);
  EXPECT_EQ(streaming + refused, kWatches) << "some watches got no answer within 10 s";
  EXPECT_GE(by_stream_bound, 1) << "no watch was refused by the stream bound";

  // The open streams leave the rest of the pool to everyone else.
  auto health = Get("/healthz", 5);
  ASSERT_TRUE(health) << "/healthz did not answer: " << httplib::to_string(health.error());
  EXPECT_EQ(health->status, 200) << health->body;
  auto list = Get("/api/v1/sweeps", 5);
  ASSERT_TRUE(list) << "an authorised call did not answer: " << httplib::to_string(list.error());
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(Metric("vigil_open_streams{api=\"rest\"}"), streaming);

  for (int fd : fds) Reset(fd);
  // No frame will ever come: the watches must notice the resets themselves.
  EXPECT_TRUE(WaitFor([&] { return Metric("vigil_open_streams{api=\"rest\"}") == 0; }, 10))
      << "REST streams still open after their clients reset: " << Metric("vigil_open_streams{api=\"rest\"}");
  EXPECT_TRUE(WaitFor([&] { return Metric("vigil_telemetry_watchers") == 0; }, 10))
      << "telemetry watchers left: " << Metric("vigil_telemetry_watchers");

  // The slots are free again: as many streams open as before.
  std::vector<int> again;
  const auto end2 = Clock::now() + std::chrono::seconds(10);
  for (int i = 0; i < kStreamBound; ++i) again.push_back(OpenStream(path));
  for (int fd : again) {
    ASSERT_GE(fd, 0);
    EXPECT_EQ(StatusOf(ReadUntil(fd, "\r\n\r\n", end2)), 200);
  }
  for (int fd : again) Reset(fd);
  auto health2 = Get("/healthz", 5);
  ASSERT_TRUE(health2);
  EXPECT_EQ(health2->status, 200);
}

// The progress streams likewise: open /events streams must not stop REST
// calls while they are open. Twice the threads' worth here: half the pool at most is
// streams, the rest 503, and ordinary calls go on.
TEST_F(WatchMemoryTest, SweepEventStreamsLeaveRestThreadsForOtherCalls) {
  constexpr int kThreads = 8, kStreams = 2 * kThreads;
  ASSERT_NO_FATAL_FAILURE(Start({"--http-threads", std::to_string(kThreads)}));
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  std::vector<int> fds;
  for (int i = 0; i < kStreams; ++i) fds.push_back(OpenStream("/api/v1/sweeps/1/events"));
  const auto end = Clock::now() + std::chrono::seconds(10);
  int streaming = 0, refused = 0;
  for (int fd : fds) {
    ASSERT_GE(fd, 0);
    const int status = StatusOf(ReadUntil(fd, "\r\n\r\n", end));
    streaming += status == 200;
    refused += status == 503;
  }
  EXPECT_LE(streaming, kThreads / 2);
  EXPECT_EQ(streaming + refused, kStreams);
  for (int i = 0; i < 3; ++i) {
    auto r = Get("/api/v1/sweeps/1", 5);
    ASSERT_TRUE(r) << "an authorised call did not answer with the streams open: " << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 200);
  }
  for (int fd : fds) Reset(fd);
  EXPECT_TRUE(WaitFor([&] { return Metric("vigil_open_streams{api=\"rest\"}") == 0; }, 10));
}

// Over gRPC: a cancelled WatchTrial call must end on vigild and give its
// thread back, or cancelled watches pile up threads for good. Here 60 watches of a queued
// trial are opened (vigild's threads rise with them), then cancelled by
// their clients: the threads must come back near where they were, and no
// watcher stays subscribed. A cancelled sweep ends its watches at once.
TEST_F(WatchMemoryTest, CancelledGrpcWatchesEndAndGiveTheirThreadsBack) {
  constexpr int kWatches = 60;
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  auto channel = Channel();
  auto trials = v1::TrialService::NewStub(channel);
  // A call on the channel first, so that its connection's threads are in
  // the baseline.
  {
    auto ctx = Ctx();
    v1::GetTrialRequest req;
    req.set_sweep_id(1);
    v1::GetTrialResponse resp;
    ASSERT_TRUE(trials->GetTrial(ctx.get(), req, &resp).ok());
  }
  const int baseline = Threads(pid());
  ASSERT_GT(baseline, 0);

  struct Watch {
    std::unique_ptr<grpc::ClientContext> ctx;
    std::unique_ptr<grpc::ClientReader<v1::TelemetryFrame>> reader;
  };
  std::vector<Watch> watches;
  v1::WatchTrialRequest req;
  req.set_sweep_id(1);
  req.set_index(0);
  for (int i = 0; i < kWatches; ++i) {
    Watch w{Ctx(), nullptr};
    w.reader = trials->WatchTrial(w.ctx.get(), req);
    watches.push_back(std::move(w));
  }
  // Open for real: vigild holds a thread for each.
  EXPECT_TRUE(WaitFor([&] { return Threads(pid()) >= baseline + kWatches / 2; }, 15))
      << "threads " << Threads(pid()) << ", baseline " << baseline;
  const int open_threads = Threads(pid());
  for (Watch& w : watches) w.ctx->TryCancel();
  for (Watch& w : watches) EXPECT_EQ(w.reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // No frame will ever come; the watches must see the cancellation.
  EXPECT_TRUE(WaitFor([&] { return Threads(pid()) <= baseline + 8; }, 15))
      << "threads still " << Threads(pid()) << " (baseline " << baseline << ", " << open_threads << " open)";
  EXPECT_TRUE(WaitFor([&] { return Metric("vigil_telemetry_watchers") == 0; }, 10))
      << "watchers left: " << Metric("vigil_telemetry_watchers");
  EXPECT_EQ(Metric("vigil_open_streams{api=\"grpc\"}"), 0);

  // A cancelled sweep: its watches end with the reason, over both doors.
  std::vector<Watch> more;
  for (int i = 0; i < 3; ++i) {
    Watch w{Ctx(), nullptr};
    w.reader = trials->WatchTrial(w.ctx.get(), req);
    more.push_back(std::move(w));
  }
  const int sse = OpenStream("/api/v1/sweeps/1/trials/0/telemetry");
  ASSERT_GE(sse, 0);
  ASSERT_EQ(StatusOf(ReadUntil(sse, "\r\n\r\n", Clock::now() + std::chrono::seconds(10))), 200);
  ASSERT_TRUE(WaitFor([&] { return Metric("vigil_telemetry_watchers") == 4; }, 10));
  httplib::Client cli("127.0.0.1", server_->rest_port());
  auto cancelled = cli.Post("/api/v1/sweeps/1:cancel", {{"Authorization", "Bearer " + kToken}}, "", "application/json");
  ASSERT_TRUE(cancelled);
  ASSERT_EQ(cancelled->status, 200) << cancelled->body;
  for (Watch& w : more) {
    v1::TelemetryFrame f;
    EXPECT_FALSE(w.reader->Read(&f));
    const grpc::Status st = w.reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << st.error_message();
    EXPECT_NE(st.error_message().find("was cancelled"), std::string::npos) << st.error_message();
  }
  const std::string tail = ReadUntil(sse, "was cancelled", Clock::now() + std::chrono::seconds(10));
  EXPECT_NE(tail.find("event: error"), std::string::npos) << tail;
  close(sse);
}

// gRPC streams are bounded too (--max-streams), with a
// clear RESOURCE_EXHAUSTED beyond, and a closed one frees its slot.
TEST_F(WatchMemoryTest, GrpcStreamsBeyondMaxStreamsAreRefusedClearly) {
  constexpr int kMax = 4;
  ASSERT_NO_FATAL_FAILURE(Start({"--max-streams", std::to_string(kMax)}));
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  auto sweeps = v1::SweepService::NewStub(Channel());
  struct Watch {
    std::unique_ptr<grpc::ClientContext> ctx;
    std::unique_ptr<grpc::ClientReader<v1::SweepProgress>> reader;
  };
  v1::WatchSweepRequest req;
  req.set_id(1);
  std::vector<Watch> open;
  for (int i = 0; i < kMax; ++i) {
    Watch w{Ctx(), nullptr};
    w.reader = sweeps->WatchSweep(w.ctx.get(), req);
    v1::SweepProgress p;
    ASSERT_TRUE(w.reader->Read(&p)) << i;  // the first progress: it is open
    open.push_back(std::move(w));
  }
  {
    auto ctx = Ctx();
    auto reader = sweeps->WatchSweep(ctx.get(), req);
    v1::SweepProgress p;
    EXPECT_FALSE(reader->Read(&p));
    const grpc::Status st = reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
    EXPECT_NE(st.error_message().find("--max-streams"), std::string::npos) << st.error_message();
  }
  open.back().ctx->TryCancel();
  open.back().reader->Finish();
  open.pop_back();
  ASSERT_TRUE(WaitFor([&] { return Metric("vigil_open_streams{api=\"grpc\"}") == kMax - 1; }, 10));
  auto ctx = Ctx();
  auto reader = sweeps->WatchSweep(ctx.get(), req);
  v1::SweepProgress p;
  EXPECT_TRUE(reader->Read(&p)) << "a freed slot was not given to the next stream";
  ctx->TryCancel();
  reader->Finish();
  for (Watch& w : open) {
    w.ctx->TryCancel();
    w.reader->Finish();
  }
}

// A watcher that does not read is held to a budget in bytes, not frames:
// counted in frames, 300 frames of 1 MiB would grow vigild by hundreds of
// MB. Here a fake
// worker sends 200 such frames through the real SendTelemetry to an SSE
// watcher that reads nothing after its headers. vigild may hold the
// watcher's budget (--watch-buffer-bytes, 8 MiB by default), not the
// frames; the watcher, once it reads again, learns that it was cut off
// (a "lagged" event).
TEST_F(WatchMemoryTest, ATelemetryWatcherThatDoesNotReadIsHeldToItsByteBudget) {
  constexpr int kFrames = 200;
  // A fixed mmap threshold in vigild's malloc (glibc's own tunable): blocks
  // of 128 KiB and more are then mapped and unmapped one by one, so that
  // its RSS is the frames it holds, not what the allocator keeps of the
  // ones that passed through (31-104 MiB, run to run, without it).
  // Process children inherit the environment.
  setenv("GLIBC_TUNABLES", "glibc.malloc.mmap_threshold=131072", 1);
  Start();
  unsetenv("GLIBC_TUNABLES");
  if (HasFatalFailure()) return;
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  const int fd = OpenStream("/api/v1/sweeps/1/trials/0/telemetry");
  ASSERT_GE(fd, 0);
  ASSERT_EQ(StatusOf(ReadUntil(fd, "\r\n\r\n", Clock::now() + std::chrono::seconds(10))), 200);

  v1::TelemetryFrame frame;
  frame.set_sweep_id(1);
  frame.set_index(0);
  for (int i = 0; i < (1 << 20) / 8; ++i) frame.add_node_idleness(i);
  const std::int64_t rss_before = Rss(pid());
  ASSERT_GT(rss_before, 0);
  {
    auto workers = v1::WorkerService::NewStub(Channel());
    auto ctx = Ctx();
    v1::SendTelemetryResponse resp;
    auto writer = workers->SendTelemetry(ctx.get(), &resp);
    for (int i = 0; i < kFrames; ++i) {
      frame.set_step(i);
      ASSERT_TRUE(writer->Write(frame)) << i;
    }
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
  }
  // Every frame has been handed to the hub (Finish returned).
  const std::int64_t grown = Rss(pid()) - rss_before;
  // Measured: 10-62 MiB (the budget, the frames being written, gRPC's
  // buffers); a cap in frames instead of bytes lets it pass 200 MiB.
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(grown, std::int64_t{100} << 20) << "vigild grew by " << (grown >> 20) << " MiB for " << kFrames
                                             << " MiB of frames to a watcher that does not read";
  }
  // Reading again: what was queued, then the end and its reason. Only the
  // tail is kept (the frames are megabytes of JSON).
  std::string tail;
  const auto end = Clock::now() + std::chrono::seconds(30);
  char buf[65536];
  while (Clock::now() < end && tail.find("--watch-buffer-bytes") == std::string::npos) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    tail.append(buf, static_cast<std::size_t>(n));
    if (tail.size() > (256 << 10)) tail.erase(0, tail.size() - (128 << 10));
  }
  close(fd);
  // REST ends such a stream with its own event, "lagged", not an error.
  EXPECT_NE(tail.find("event: lagged\ndata: {\"budget_bytes\":"), std::string::npos)
      << tail.substr(tail.size() > 600 ? tail.size() - 600 : 0);
  EXPECT_EQ(tail.find("event: error"), std::string::npos);
  EXPECT_NE(tail.find("--watch-buffer-bytes"), std::string::npos);
  EXPECT_TRUE(WaitFor([&] { return Metric("vigil_telemetry_watchers") == 0; }, 10));
  EXPECT_TRUE(server_->running());
}

// A database holding ResultsSpec() run to the end by a real worker, made
// once for the results tests below (each starts its own vigild on a copy).
class ResultsMemoryTest : public WatchMemoryTest {
 protected:
  static void SetUpTestSuite() {
    store_dir_ = new ScratchDir();
    Vigild server(*store_dir_, {});
    ASSERT_TRUE(server.Start()) << server.Log();
    httplib::Client cli("127.0.0.1", server.rest_port());
    auto created = cli.Post("/api/v1/sweeps", ResultsSpec(), "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    Process worker({VIGIL_WORKER_PATH, "--server", server.grpc_address(), "--threads", "2"},
                   store_dir_->str() + "/worker.log");
    ASSERT_TRUE(WaitFor(
        [&] {
          auto r = cli.Get("/api/v1/sweeps/1");
          return r && Json::parse(r->body, nullptr, false)["sweep"].value("state", "") == "done";
        },
        240, 200))
        << worker.Log();
    worker.Kill(SIGTERM);
    worker.Wait(20);
    server.Kill(SIGTERM);
    ASSERT_EQ(server.Wait(20), 0) << server.Log();
  }
  static void TearDownTestSuite() {
    delete store_dir_;
    store_dir_ = nullptr;
  }
  static std::string Db() { return store_dir_->str() + "/vigil.db"; }

  static ScratchDir* store_dir_;
};
ScratchDir* ResultsMemoryTest::store_dir_ = nullptr;

// The report cache is keyed by the caller's values (bootstrap, seed), so
// it must drop reports to stay within its budget, or distinct requests
// grow vigild without end. With a 1 MiB budget, 600 distinct requests (a
// 79 kB report each) must leave vigild's memory near where it was, and the
// cache within its budget.
TEST_F(ResultsMemoryTest, DistinctResultsRequestsStayWithinTheReportCacheBudget) {
  constexpr int kRequests = 600;
  constexpr std::int64_t kBudget = 1 << 20;
  ASSERT_NO_FATAL_FAILURE(Start({"--report-cache-bytes", std::to_string(kBudget)}, Db()));
  httplib::Client cli("127.0.0.1", server_->rest_port());
  cli.set_read_timeout(30, 0);
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  std::size_t report_bytes = 0;
  auto ask = [&](int seed) {
    auto r = cli.Get("/api/v1/sweeps/1/results?bootstrap=1&seed=" + std::to_string(seed), auth);
    ASSERT_TRUE(r) << seed;
    ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
    report_bytes = r->body.size();
  };
  // Warm up (the pool's threads, the allocator's arenas), then measure.
  for (int seed = 1; seed <= 50; ++seed) ASSERT_NO_FATAL_FAILURE(ask(seed));
  const std::int64_t rss_before = Rss(pid());
  for (int seed = 51; seed < 51 + kRequests; ++seed) ASSERT_NO_FATAL_FAILURE(ask(seed));
  const std::int64_t grown = Rss(pid()) - rss_before;
  // Unbounded, the cache would hold every report (JSON and table: more
  // than the JSON answer's size each).
  const std::int64_t unbounded = static_cast<std::int64_t>(report_bytes) * kRequests;
  ASSERT_GT(unbounded, std::int64_t{24} << 20) << "reports too small for this test to tell: " << report_bytes;
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(grown, std::int64_t{12} << 20) << "vigild grew by " << (grown >> 20) << " MiB over " << kRequests
                                             << " distinct requests of a " << report_bytes << "-byte report";
  }
  const double cached = Metric("vigil_report_cache_bytes");
  EXPECT_GT(cached, 0);
  EXPECT_LE(cached, kBudget);
}

// A big analysis (a million bootstrap resamples, about 20 s) must not
// hold every other results request while it runs. With two analysis threads, a big analysis takes one; an uncached
// small request, and a cached one, are answered while it still runs. The
// order of completion is the test, not a time.
TEST_F(ResultsMemoryTest, ABigAnalysisDoesNotHoldOtherResultsRequests) {
  ASSERT_NO_FATAL_FAILURE(Start({"--analysis-threads", "2", "--max-bootstrap", "1000000"}, Db()));
  const std::string results = "/api/v1/sweeps/1/results";
  auto cached = Get(results + "?bootstrap=10&seed=1");
  ASSERT_TRUE(cached);
  ASSERT_EQ(cached->status, 200);

  std::atomic<bool> big_done{false};
  int big_status = -1;
  const long long cpu_before = CpuTicks(pid());
  std::thread big([&] {
    auto r = Get(results + "?bootstrap=1000000&seed=2", 300);
    big_status = r ? r->status : -1;
    big_done = true;
  });
  // The big analysis is running once vigild has spent CPU on it (a
  // condition on vigild, not a pause; ticks are 10 ms).
  EXPECT_TRUE(WaitFor([&] { return CpuTicks(pid()) - cpu_before >= 30 || big_done; }, 30));
  ASSERT_FALSE(big_done) << "the big analysis finished before the test could ask anything else";
  auto again = Get(results + "?bootstrap=10&seed=1", 300);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(again->body, cached->body);
  EXPECT_FALSE(big_done) << "the cached report waited for the big analysis";
  auto small = Get(results + "?bootstrap=10&seed=3", 300);
  ASSERT_TRUE(small);
  EXPECT_EQ(small->status, 200) << small->body.substr(0, 300);
  EXPECT_FALSE(big_done) << "a small uncached analysis waited for the big one";
  big.join();
  EXPECT_EQ(big_status, 200);
}

// The bootstrap is bounded (--max-bootstrap, 20,000 by
// default), and the error names the field and the limit, over both doors.
TEST_F(WatchMemoryTest, BootstrapAboveTheLimitIsRefusedNamingTheField) {
  ASSERT_NO_FATAL_FAILURE(Start());
  ASSERT_EQ(CreateSweep(OneTrialSpec()), 1);
  auto r = Get("/api/v1/sweeps/1/results?bootstrap=20001");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  const Json e = Json::parse(r->body, nullptr, false)["error"];
  EXPECT_EQ(e.value("field", ""), "bootstrap") << r->body;
  EXPECT_NE(e.value("message", "").find("--max-bootstrap"), std::string::npos) << r->body;
  EXPECT_NE(e.value("message", "").find("20000"), std::string::npos) << r->body;

  auto sweeps = v1::SweepService::NewStub(Channel());
  auto ctx = Ctx();
  v1::GetSweepResultsRequest req;
  req.set_id(1);
  req.set_bootstrap(1000000);
  v1::GetSweepResultsResponse resp;
  const grpc::Status st = sweeps->GetSweepResults(ctx.get(), req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(st.error_message().rfind("bootstrap: ", 0), 0u) << st.error_message();
  // At the limit it is served.
  auto ok = Get("/api/v1/sweeps/1/results?bootstrap=20000");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body.substr(0, 300);
}

}  // namespace
}  // namespace vigil
