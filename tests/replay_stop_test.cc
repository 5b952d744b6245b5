// Replays whose client goes away, against a real vigild and a real worker:
// a long trial is run by the worker, then replayed and abandoned midway,
// over REST (two clients that read a little of the event stream and reset
// the connection) and over gRPC (a call cancelled after a few frames).
// A replay takes a core and one of vigild's two replay slots for as long
// as it computes, so an abandoned one must stop at once: the test waits
// for vigild to say so (its log and /metrics), checks that a new replay is
// accepted right away, and that vigild's CPU time (/proc/PID/stat) stays
// flat afterwards instead of climbing with replays nobody reads.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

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
using test_util::Connect;
using test_util::HttpGet;
using test_util::Process;
using test_util::ReadUntil;
using test_util::ScratchDir;
using test_util::SendAll;
using test_util::Vigild;
using test_util::WaitFor;

// One trial long enough that what is left of it once a client goes takes
// seconds even without frames (a step takes a fraction of a microsecond then):
// the worker runs it in a few seconds, a replay that sends every frame
// takes minutes.
constexpr int kSteps = 10000000;  // vigild's --max-trial-steps at most

std::string LongSpec() {
  return R"({"name": "long", "base_seed": 5, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": [2]}, "fixed": {"steps": )" +
         std::to_string(kSteps) + "}}";
}

// The value of one line of vigild's /metrics page, or -1.
long long Metric(int rest_port, const std::string& name) {
  std::istringstream in(HttpGet(rest_port, "/metrics"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(name + " ", 0) == 0) return std::atoll(line.c_str() + name.size() + 1);
  }
  return -1;
}

// The CPU time vigild has used, user and system, in seconds.
double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Fields 14 and 15 (utime, stime) after the command's ")" (which may hold spaces).
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::atoll(field.c_str());
    if (i == 15) stime = std::atoll(field.c_str());
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

int Count(const std::string& text, const std::string& part) {
  int n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

class ReplayStopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<Vigild>(dir_, std::vector<std::string>{"--max-trial-steps", std::to_string(kSteps)});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    // The long trial, run by a real worker until it is done.
    const std::string spec = dir_.Write("long.json", LongSpec());
    const auto submitted = test_util::RunCommand(std::string(VIGIL_CLI_PATH) + " submit " + spec + " --server " +
                                                 server_->grpc_address());
    ASSERT_EQ(submitted.exit_code, 0) << submitted.out;
    worker_ = std::make_unique<Process>(
        std::vector<std::string>{VIGIL_WORKER_PATH, "--server", server_->grpc_address(), "--threads", "1",
                                 "--map-path", VIGIL_SHARED_MAPS_DIR},
        dir_.str() + "/worker.log");
    ASSERT_TRUE(WaitFor(
        [&] {
          auto j = Json::parse(HttpGet(server_->rest_port(), "/api/v1/sweeps/1"), nullptr, false);
          return j.is_object() && j["sweep"].value("state", "") == "done";
        },
        240))
        << worker_->Log();
    worker_.reset();  // its idle claims would be vigild's only other work
  }

  // Waits until vigild says `n` replays were abandoned and none computes.
  bool WaitStopped(int n) {
    return WaitFor(
        [&] {
          return Metric(server_->rest_port(), "vigil_replays_abandoned_total") >= n &&
                 Metric(server_->rest_port(), "vigil_replays_running") == 0;
        },
        30);
  }

  // vigild's CPU seconds over about `seconds` of wall time, sampled while
  // nothing is asked of it.
  double CpuOver(double seconds) {
    const double before = CpuSeconds(server_->pid());
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return CpuSeconds(server_->pid()) - before;
  }

  // The events of a REST replay head of steps 1..3 (a whole new replay
  // slot is needed for it like for any replay).
  std::string ReplayHead() {
    const int fd = Connect(server_->rest_port());
    if (fd < 0) return "";
    SendAll(fd, "GET /api/v1/sweeps/1/trials/0/replay?to=3 HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    const std::string in = ReadUntil(fd, "\r\n0\r\n\r\n", Clock::now() + std::chrono::seconds(30));
    close(fd);
    return in;
  }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
  std::unique_ptr<Process> worker_;
};

TEST_F(ReplayStopTest, RestReplaysStopWhenTheirClientsReset) {
  // Both replay slots: two clients that read 64 KiB of frames, then reset.
  int fds[2];
  for (int& fd : fds) {
    fd = Connect(server_->rest_port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/v1/sweeps/1/trials/0/replay HTTP/1.1\r\nHost: x\r\n\r\n"));
  }
  for (int fd : fds) {
    std::string in;
    char buf[16384];
    const auto end = Clock::now() + std::chrono::seconds(60);
    while (in.size() < (64u << 10) && Clock::now() < end) {
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      in.append(buf, static_cast<std::size_t>(n));
    }
    ASSERT_GE(in.size(), 64u << 10) << in.substr(0, 400);
    ASSERT_NE(in.find("event: frame"), std::string::npos) << in.substr(0, 400);
  }
  EXPECT_EQ(Metric(server_->rest_port(), "vigil_replays_running"), 2) << "both replays should still compute";
  const double cpu_at_reset = CpuSeconds(server_->pid());
  for (int fd : fds) {
    linger hard{1, 0};  // close with a reset, as a killed browser tab does
    setsockopt(fd, SOL_SOCKET, SO_LINGER, &hard, sizeof hard);
    close(fd);
  }
  EXPECT_TRUE(WaitStopped(2)) << server_->Log();
  const std::string log = server_->Log();
  EXPECT_EQ(Count(log, "replay of sweep 1 trial 0 stopped after step "), 2) << log;
  EXPECT_NE(log.find(" of " + std::to_string(kSteps) + ": its client went away"), std::string::npos) << log;

  // A new replay gets a slot at once.
  const std::string head = ReplayHead();
  EXPECT_EQ(test_util::StatusOf(head), 200) << head;
  EXPECT_NE(head.find("event: more"), std::string::npos) << head;
  EXPECT_EQ(head.find("RESOURCE_EXHAUSTED"), std::string::npos) << head;
  // Nothing computes any more: vigild's CPU time stays flat from the reset
  // on (what was left of the two replays would take seconds of it).
  const double window = CpuOver(1.5);
  const double since_reset = CpuSeconds(server_->pid()) - cpu_at_reset;
  std::cout << "[ info ] vigild CPU: " << since_reset << " s from the reset to 1.5 s after the new replay, "
            << window << " s in those 1.5 s\n";
  if (test_util::kCpuBoundsHold) {
    EXPECT_LT(window, 0.3) << server_->Log();
    EXPECT_LT(since_reset, 0.5) << server_->Log();
  }
}

TEST_F(ReplayStopTest, GrpcReplayStopsWhenItsCallIsCancelled) {
  auto channel = grpc::CreateChannel(server_->grpc_address(), grpc::InsecureChannelCredentials());
  auto trials = v1::TrialService::NewStub(channel);
  v1::ReplayTrialRequest req;
  req.set_sweep_id(1);
  req.set_index(0);
  double cpu_at_cancel = 0;
  auto read_frames = [&](grpc::ClientContext& ctx, int n) {
    auto stream = trials->ReplayTrial(&ctx, req);
    v1::ReplayEvent e;
    int frames = 0;
    while (frames < n && stream->Read(&e) && e.has_frame()) ++frames;
    return std::make_pair(std::move(stream), frames);
  };
  {
    grpc::ClientContext ctx;
    auto [stream, frames] = read_frames(ctx, 200);
    ASSERT_EQ(frames, 200);
    EXPECT_EQ(Metric(server_->rest_port(), "vigil_replays_running"), 1);
    cpu_at_cancel = CpuSeconds(server_->pid());
    ctx.TryCancel();
    stream->Finish();
  }
  EXPECT_TRUE(WaitStopped(1)) << server_->Log();
  EXPECT_NE(server_->Log().find("replay of sweep 1 trial 0 stopped after step "), std::string::npos)
      << server_->Log();
  // Both slots are free: two new replays are accepted at once.
  {
    grpc::ClientContext a, b;
    auto [sa, fa] = read_frames(a, 5);
    auto [sb, fb] = read_frames(b, 5);
    EXPECT_EQ(fa, 5);
    EXPECT_EQ(fb, 5);
    a.TryCancel();
    b.TryCancel();
    sa->Finish();
    sb->Finish();
  }
  EXPECT_TRUE(WaitStopped(3)) << server_->Log();
  const double window = CpuOver(1.5);
  const double since_cancel = CpuSeconds(server_->pid()) - cpu_at_cancel;
  std::cout << "[ info ] vigild CPU: " << since_cancel << " s from the first cancel to 1.5 s after the last, "
            << window << " s in those 1.5 s\n";
  if (test_util::kCpuBoundsHold) {
    EXPECT_LT(window, 0.3) << server_->Log();
    EXPECT_LT(since_cancel, 0.5) << server_->Log();
  }
}

}  // namespace
}  // namespace vigil
