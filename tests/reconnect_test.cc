// A worker that reaches vigild by a DNS name, for real: vigild comes back
// at another address under the same name, as a restarted container does
// (its network gives it a new address), and the worker must find it and
// claim again soon, not when gRPC's resolver next allows itself to ask
// (30 s after its last lookup by default).
//
// The name is served by a small DNS server in this test process, on a
// loopback UDP port: the worker's target is dns://127.0.0.1:PORT/vigild.test
// (gRPC's c-ares resolver asks the server the target names). It answers
// every A query with the address of the moment, 127.0.0.2 and then
// 127.0.0.3 (all of 127/8 is loopback), and every other query with no
// record. vigild and vigil-worker are the real processes.
//
// The wait after the restart is a condition with a deadline, as every wait
// here: well below the 30 s of gRPC's default, well above the second or so
// the worker takes (measured and printed, not asserted).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "tests/process.h"
#include "tests/process_checks.h"
#include "tests/test_util.h"

namespace vigil {
namespace {

using test_util::HttpGet;
using test_util::Process;
using test_util::RunCommand;
using test_util::ScratchDir;
using test_util::WaitFor;
using Clock = std::chrono::steady_clock;

const std::string kVigil = VIGIL_CLI_PATH;
const std::string kVigild = VIGILD_PATH;
// The build's worker, or $VIGIL_TEST_WORKER (another build's, to run the
// test against it).
const std::string kWorker = std::getenv("VIGIL_TEST_WORKER") && *std::getenv("VIGIL_TEST_WORKER")
                                ? std::getenv("VIGIL_TEST_WORKER")
                                : VIGIL_WORKER_PATH;
const std::string kMaps = VIGIL_SHARED_MAPS_DIR;

// A DNS server on 127.0.0.1 (UDP, an ephemeral port) that answers A queries
// for any name with address(), and other queries (AAAA) with no record.
// queries() counts the A queries answered.
class TinyDns {
 public:
  TinyDns() {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      return;
    }
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~TinyDns() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) close(fd_);
  }
  int port() const { return port_; }
  void set_address(const std::string& ipv4) {
    std::lock_guard lock(mu_);
    inet_pton(AF_INET, ipv4.c_str(), &addr_);
  }
  int queries() const { return queries_.load(); }

 private:
  void Serve() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      unsigned char q[512];
      sockaddr_in from{};
      socklen_t flen = sizeof from;
      const ssize_t n = recvfrom(fd_, q, sizeof q, 0, reinterpret_cast<sockaddr*>(&from), &flen);
      if (n < 12) continue;
      // The question: the name's labels up to the empty one, then type and class.
      std::size_t at = 12;
      while (at < static_cast<std::size_t>(n) && q[at] != 0) at += q[at] + 1;
      if (at + 5 > static_cast<std::size_t>(n)) continue;
      const int qtype = q[at + 1] << 8 | q[at + 2];
      const std::size_t question_end = at + 5;
      std::string r(reinterpret_cast<char*>(q), question_end);
      r[2] = static_cast<char>(0x80 | (q[2] & 0x01));  // a response; RD as asked
      r[3] = static_cast<char>(0x80);                  // RA, no error
      r[6] = r[8] = r[9] = r[10] = r[11] = 0;          // answers, authority, additional
      r[7] = qtype == 1 ? 1 : 0;
      r[4] = 0, r[5] = 1;
      if (qtype == 1) {
        in_addr addr;
        {
          std::lock_guard lock(mu_);
          addr = addr_;
        }
        // The name by pointer to the question, A, IN, TTL 0, 4 bytes.
        const unsigned char rr[] = {0xc0, 0x0c, 0, 1, 0, 1, 0, 0, 0, 0, 0, 4};
        r.append(reinterpret_cast<const char*>(rr), sizeof rr);
        r.append(reinterpret_cast<const char*>(&addr), 4);
        ++queries_;
      }
      sendto(fd_, r.data(), r.size(), 0, reinterpret_cast<sockaddr*>(&from), flen);
    }
  }

  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> queries_{0};
  std::mutex mu_;
  in_addr addr_{};
  std::thread thread_;
};

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class ReconnectTest : public ::testing::Test {
 protected:
  ~ReconnectTest() override {
    worker_.reset();
    server_.reset();
    if (::testing::Test::HasFailure()) {
      for (const char* name : {"worker.log", "vigild-1.log", "vigild-2.log"}) {
        const std::string text = test_util::ReadAll(dir_.str() + "/" + name);
        std::cout << "---- " << name << " (last 3000 bytes)\n" << text.substr(text.size() > 3000 ? text.size() - 3000 : 0)
                  << "\n";
      }
    }
  }

  // vigild on `listen` (HOST:PORT, port 0 for any), REST on 127.0.0.1.
  void StartServer(const std::string& listen) {
    const std::string log = dir_.str() + "/vigild-" + std::to_string(++starts_) + ".log";
    server_ = std::make_unique<Process>(
        std::vector<std::string>{kVigild, "--db", dir_.str() + "/vigil.db", "--listen", listen, "--http-listen",
                                 "127.0.0.1:0", "--maps", kMaps, "--lease-ms", "3000", "--heartbeat-ms", "500"},
        log);
    ASSERT_TRUE(server_->WaitForLog("\nlistening on ", 60)) << server_->Log();
    const std::string text = server_->Log();
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, std::regex("\nlistening on ([0-9.]+:[0-9]+)"))) << text;
    address_ = m[1];
    ASSERT_TRUE(std::regex_search(text, m, std::regex("rest api on 127\\.0\\.0\\.1:([0-9]+)"))) << text;
    rest_port_ = std::atoi(m[1].str().c_str());
  }
  // A counter from GET /metrics; -1 when it cannot be read.
  long long Metric(const std::string& name) {
    const std::string body = HttpGet(rest_port_, "/metrics");
    std::smatch m;
    if (!std::regex_search(body, m, std::regex("(^|\n)" + name + " ([0-9]+)"))) return -1;
    return std::atoll(m[2].str().c_str());
  }

  ScratchDir dir_;
  std::unique_ptr<Process> server_, worker_;
  std::string address_;
  int rest_port_ = 0, starts_ = 0;
};

TEST_F(ReconnectTest, WorkerFollowsItsServersNameToANewAddressAndClaimsAgain) {
  TinyDns dns;
  ASSERT_GT(dns.port(), 0) << std::strerror(errno);
  dns.set_address("127.0.0.2");
  ASSERT_NO_FATAL_FAILURE(StartServer("127.0.0.2:0"));
  const std::string port = address_.substr(address_.rfind(':') + 1);
  const std::string target = "dns://127.0.0.1:" + std::to_string(dns.port()) + "/vigild.test:" + port;
  // Claims of 4 whenever its queue runs dry: it holds a handful of trials
  // at any moment, so results past a handful after the restart were claimed
  // after it.
  worker_ = std::make_unique<Process>(std::vector<std::string>{kWorker, "--server", target, "--threads", "1",
                                                               "--map-path", kMaps, "--name", "w0",
                                                               "--queue-ahead-ms", "0", "--batch", "4"},
                                      dir_.str() + "/worker.log");
  ASSERT_TRUE(worker_->WaitForLog("registered with", 60)) << worker_->Log();
  EXPECT_GE(dns.queries(), 1) << "the worker did not ask the test's DNS server";

  // Cumberland, N = 6, 2,000 steps: a few tens of milliseconds a trial,
  // 672 trials, far more than this test lets the worker run.
  const std::string spec = dir_.Write("spec.json", R"({"name": "reconnect", "base_seed": 5, "repeats": 16,
  "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
  "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
  "fixed": {"steps": 2000, "comm_range": 4}})");
  const auto submitted = RunCommand(kVigil + " submit " + spec + " --server " + address_);
  ASSERT_EQ(submitted.exit_code, 0) << submitted.out;
  ASSERT_TRUE(WaitFor([&] { return Metric("vigil_results_stored_total") >= 10; }, 60)) << worker_->Log();

  // vigild goes, and comes back on the same port at the name's new address.
  server_->Kill(SIGKILL);
  ASSERT_EQ(server_->Wait(), 128 + SIGKILL);
  dns.set_address("127.0.0.3");
  ASSERT_NO_FATAL_FAILURE(StartServer("127.0.0.3:" + port));
  const auto answering = Clock::now();
  const auto since = [&] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - answering).count();
  };
  long long first_result_ms = -1;
  const bool working = WaitFor(
      [&] {
        const long long stored = Metric("vigil_results_stored_total");
        if (stored >= 1 && first_result_ms < 0) first_result_ms = since();
        return stored >= 12;
      },
      12, 20);
  ASSERT_TRUE(working) << "the worker did not claim from vigild at its new address within 12 s (stored "
                       << Metric("vigil_results_stored_total") << ")\n"
                       << worker_->Log();
  std::cout << "[ info ] after vigild answered at 127.0.0.3: first result stored in " << first_result_ms
            << " ms, 12 stored (so claimed since) in " << since() << " ms; " << dns.queries()
            << " A queries answered\n";
  // vigild's own view: the worker is connected, and it is the same worker
  // process that rode out the restart.
  const auto workers = nlohmann::json::parse(HttpGet(rest_port_, "/api/v1/workers"), nullptr, false);
  ASSERT_TRUE(workers.is_object()) << HttpGet(rest_port_, "/api/v1/workers");
  bool connected = false;
  for (const auto& w : workers["workers"]) connected = connected || (w.value("name", "") == "w0" && w.value("connected", false));
  EXPECT_TRUE(connected) << workers.dump();
  EXPECT_TRUE(worker_->running()) << worker_->Log();
  EXPECT_TRUE(Contains(worker_->Log(), "succeeded after")) << worker_->Log();
}

}  // namespace
}  // namespace vigil
