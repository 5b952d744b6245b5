// Faults, for real: real vigild and vigil-worker processes on
// loopback, disturbed the ways a deployment is — workers killed with
// SIGKILL at random moments, vigild killed and restarted on its database, a
// worker frozen past its lease, the database's folder made read-only, the
// disk filled up. Every scenario must end with exactly one result per trial
// (the export has each index once) and the same results as an undisturbed
// run of the sweep in one process (`vigil sweep run`): trials are pure
// functions of their parameters, so faults may cost time, never results.
//
// "Random moments" come from a seeded std::mt19937, so a failure can be
// replayed (the seed is printed). Waits are for conditions, with timeouts;
// no sleep decides a test's outcome.
//
// What vigild does when it cannot write (docs/STORAGE.md, "Errors"): a full
// disk or a read-only database file or folder makes every write call fail
// with UNAVAILABLE, naming the file and the cause, and change nothing.
//  - Submitting is refused: `vigil submit` prints the message and exits 5.
//    A new sweep is refused as soon as the disk has too little room for it
//    (ExperimentStore::CreateSweep checks the free space before writing), so
//    a full disk shows at the submission, not later and at random.
//  - Reads go on: status, list, export, results, /metrics.
//  - Workers' claims, heartbeats and reports are refused too, as
//    UNAVAILABLE, which a worker retries with backoff for ever, keeping its
//    finished results in memory: nothing is lost, and once the disk is
//    writable again the results arrive (the leases that ran out meanwhile
//    only cost reruns, which are duplicates the store ignores).
// On a full disk SQLite may still commit small transactions into WAL space
// it holds already, so there some reports get through and some are retried;
// on a read-only folder every write waits.
//
// The full-disk scenario needs root (a small tmpfs) and is skipped with a
// message otherwise. "Read-only" is chmod a-w of the database folder and its
// files, except for root, whom permission bits do not stop: there it is a
// read-only bind mount of the folder on itself (skipped if mounting is not
// allowed). Either way vigild still holds its files open for writing, so
// it is vigild's own check (ExperimentStore) that must notice.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <netinet/in.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "core/trial_table.h"
#include "tests/grpc_health.h"
#include "tests/process.h"
#include "tests/process_checks.h"
#include "tests/test_util.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil {
namespace {

namespace fs = std::filesystem;
using test_util::HttpGet;
using test_util::ParseTable;
using test_util::Process;
using test_util::ReadAll;
using test_util::RunCommand;
using test_util::ScratchDir;
using test_util::Table;
using test_util::WaitFor;
using Clock = std::chrono::steady_clock;

const std::string kVigil = VIGIL_CLI_PATH;
const std::string kVigild = VIGILD_PATH;
const std::string kWorker = VIGIL_WORKER_PATH;
const std::string kMaps = VIGIL_SHARED_MAPS_DIR;

// Cumberland, N = 6: 7 k x 3 algorithms x 2 PM x `repeats` trials, each a
// few tens of milliseconds at 2,000 steps.
std::string Spec(const std::string& name, int repeats, int steps = 2000, int base_seed = 77) {
  return R"({"name": ")" + name + R"(", "base_seed": )" + std::to_string(base_seed) +
         R"(, "repeats": )" + std::to_string(repeats) +
         R"(, "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
  "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
  "fixed": {"steps": )" + std::to_string(steps) + R"(, "comm_range": 4}})";
}
int SpecTrials(int repeats) { return 7 * 3 * 2 * repeats; }

// The random moments' seed: fixed, so a run can be replayed, unless
// $VIGIL_FAULT_SEED gives another (to explore, or to replay a printed one).
unsigned Seed(unsigned fixed) {
  const char* env = std::getenv("VIGIL_FAULT_SEED");
  return env != nullptr && *env != '\0' ? static_cast<unsigned>(std::strtoul(env, nullptr, 10)) : fixed;
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
int Count(const std::string& text, const std::string& part) {
  int n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + part.size())) ++n;
  return n;
}

class FaultTest : public ::testing::Test {
 protected:
  FaultTest() : db_path_(dir_.str() + "/db/vigil.db") {}

  ~FaultTest() override {
    // Processes first (a stopped one dies of SIGKILL too), then the mounts
    // they kept busy, then the scratch folder (ScratchDir's destructor).
    for (auto& w : workers_) w.reset();
    server_.reset();
    for (auto it = mounts_.rbegin(); it != mounts_.rend(); ++it) umount2(it->c_str(), MNT_DETACH);
    for (const std::string& d : chmodded_) {  // so that ScratchDir can remove them
      std::error_code ec;
      fs::permissions(d, fs::perms::owner_all, fs::perm_options::add, ec);
    }
    // The processes' logs: the end of each after a failure; all of them
    // copied to $VIGIL_FAULT_LOGS/TEST when that is set.
    const char* keep = std::getenv("VIGIL_FAULT_LOGS");
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_.path(), ec)) {
      if (e.path().extension() != ".log") continue;
      if (::testing::Test::HasFailure()) {
        const std::string text = ReadAll(e.path().string());
        std::cout << "---- " << e.path().filename().string() << " (last 3000 bytes)\n"
                  << text.substr(text.size() > 3000 ? text.size() - 3000 : 0) << "\n";
      }
      if (keep != nullptr && info != nullptr) {
        const fs::path to = fs::path(keep) / info->name();
        fs::create_directories(to, ec);
        fs::copy_file(e.path(), to / e.path().filename(), fs::copy_options::overwrite_existing, ec);
      }
    }
  }

  // Starts vigild on the database; `listen` ":0" picks a port, an address
  // (a restart) is retried while the old process's port is still taken.
  void StartServer(const std::string& listen = "127.0.0.1:0", const std::vector<std::string>& extra = {}) {
    for (int attempt = 0; attempt < 100; ++attempt) {
      const std::string log = dir_.str() + "/vigild-" + std::to_string(++server_starts_) + ".log";
      std::vector<std::string> argv = {kVigild, "--db", db_path_, "--listen", listen, "--http-listen", "127.0.0.1:0",
                                       "--maps", kMaps, "--lease-ms", "1500", "--heartbeat-ms", "300"};
      argv.insert(argv.end(), extra.begin(), extra.end());
      server_ = std::make_unique<Process>(argv, log);
      server_log_ = log;
      if (server_->WaitForLog("\nlistening on ", 60)) {
        const std::string text = server_->Log();
        std::smatch m;
        ASSERT_TRUE(std::regex_search(text, m, std::regex("\nlistening on (127\\.0\\.0\\.1:[0-9]+)"))) << text;
        address_ = m[1];
        ASSERT_TRUE(std::regex_search(text, m, std::regex("rest api on 127\\.0\\.0\\.1:([0-9]+)"))) << text;
        rest_port_ = std::atoi(m[1].str().c_str());
        return;
      }
      const int code = server_->Wait(10);
      const std::string text = server_->Log();
      ASSERT_TRUE(code != -1 && Contains(text, "cannot listen")) << "vigild did not start: " << text;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the port is still taken: try again
    }
    FAIL() << "vigild could not listen on " << listen << ": " << server_->Log();
  }

  void KillServer() {
    server_->Kill(SIGKILL);
    ASSERT_EQ(server_->Wait(), 128 + SIGKILL);
  }

  // Workers that call vigild every few trials (a claim of --batch whenever
  // their queue runs dry), not claims sized to a worker's speed: these
  // tests kill and restart things at moments of their own and need every worker to be talking to vigild then. A worker
  // with its default half second of work queued can sit out a 100 ms
  // outage, or finish a small sweep between two kills.
  static std::vector<std::string> Chatty() { return {"--queue-ahead-ms", "0"}; }

  Process& StartWorker(const std::string& name, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv{kWorker, "--server", address_, "--threads", "1", "--map-path", kMaps, "--name", name};
    argv.insert(argv.end(), extra.begin(), extra.end());
    workers_.push_back(std::make_unique<Process>(argv, dir_.str() + "/" + name + ".log"));
    return *workers_.back();
  }
  std::string WorkerLogs() const {
    std::string all;
    for (const auto& w : workers_) all += w->Log();
    return all;
  }

  test_util::CommandResult Cli(const std::string& args) {
    return RunCommand(kVigil + " " + args + " --server " + address_);
  }
  // The sweep as `vigil status --format json` shows it; {} when unreadable.
  nlohmann::json CliStatus(std::int64_t id) {
    auto j = nlohmann::json::parse(Cli("status " + std::to_string(id) + " --format json").out, nullptr, false);
    return j.is_object() ? j : nlohmann::json::object();
  }
  // The same from the REST API: cheap enough to poll every 20 ms.
  nlohmann::json Status(std::int64_t id) {
    auto j = nlohmann::json::parse(HttpGet(rest_port_, "/api/v1/sweeps/" + std::to_string(id)), nullptr, false);
    return j.is_object() && j.contains("sweep") && j["sweep"].is_object() ? j["sweep"] : nlohmann::json::object();
  }
  std::int64_t Done(std::int64_t id) { return Status(id).value("done", std::int64_t{-1}); }
  std::string SpecFile(const std::string& spec) {
    return dir_.Write("spec-" + std::to_string(std::hash<std::string>()(spec)) + ".json", spec);
  }
  test_util::CommandResult TrySubmit(const std::string& spec) { return Cli("submit " + SpecFile(spec)); }
  std::int64_t Submit(const std::string& spec) {
    const auto r = TrySubmit(spec);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    std::istringstream in(r.out);
    std::string line, last;
    while (std::getline(in, line)) {
      if (!line.empty()) last = line;
    }
    return std::atoll(last.c_str());
  }
  bool WaitDone(std::int64_t id, int seconds = 120) {
    return WaitFor([&] { return Status(id).value("state", "") == "done"; }, seconds);
  }
  bool WaitDoneAtLeast(std::int64_t id, std::int64_t n, int seconds = 60) {
    return WaitFor([&] { return Done(id) >= n; }, seconds, 20);
  }
  // REST's results.csv of the sweep, as curl saves it.
  std::string RestCsv(std::int64_t id) {
    const std::string file = dir_.str() + "/rest-" + std::to_string(id) + ".csv";
    const auto r = RunCommand("curl -sf -o " + file + " http://127.0.0.1:" + std::to_string(rest_port_) +
                              "/api/v1/sweeps/" + std::to_string(id) + "/results.csv");
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return ReadAll(file);
  }
  // A counter or gauge from GET /metrics; -1 when it cannot be read.
  // /healthz: the HTTP status and the body's JSON (no token needed).
  std::pair<int, nlohmann::json> Health() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(rest_port_));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    timeval tv{10, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string in;
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
      const std::string req = "GET /healthz HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
      if (send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
        char buf[4096];
        for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) in.append(buf, static_cast<std::size_t>(n));
      }
    }
    close(fd);
    const std::size_t body = in.find("\r\n\r\n");
    if (in.rfind("HTTP/1.", 0) != 0 || body == std::string::npos) return {-1, nullptr};
    return {std::atoi(in.substr(9, 3).c_str()), nlohmann::json::parse(in.substr(body + 4), nullptr, false)};
  }
  // Waits until /healthz answers `http` and the gRPC health service `grpc`.
  bool WaitHealth(int http, int grpc) {
    return WaitFor([&] { return Health().first == http && test_util::GrpcHealth(address_) == grpc; }, 60);
  }

  long long Metric(const std::string& name) {
    const std::string body = HttpGet(rest_port_, "/metrics");
    std::smatch m;
    if (!std::regex_search(body, m, std::regex("(^|\n)" + name + " ([0-9]+)"))) return -1;
    return std::atoll(m[2].str().c_str());
  }

  // The sweep's export holds every index 0..total-1 exactly once, and each
  // record is the one-process run's record of that index.
  void ExpectExactlyOnceAndSameAsLocalRun(std::int64_t id, const std::string& spec, int total) {
    SCOPED_TRACE("sweep " + std::to_string(id));
    const std::string file = dir_.str() + "/export-" + std::to_string(id) + ".csv";
    const auto r = Cli("export " + std::to_string(id) + " --out " + file);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    test_util::ExpectExportIsLocalRun(CliStatus(id), ReadAll(file), LocalRun(spec), total);
  }
  const Table& LocalRun(const std::string& spec) {
    auto it = local_runs_.find(spec);
    if (it != local_runs_.end()) return it->second;
    const std::string out = dir_.str() + "/local-" + std::to_string(local_runs_.size()) + ".csv";
    const auto r =
        RunCommand(kVigil + " sweep run " + SpecFile(spec) + " --out " + out + " --quiet --map-path " + kMaps);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return local_runs_.emplace(spec, ParseTable(ReadAll(out))).first->second;
  }

  // Mounts, undone in reverse order by the destructor (also after a failure).
  bool MountTmpfs(const std::string& dir, const std::string& options, std::string* why) {
    fs::create_directories(dir);
    if (mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) != 0) {
      *why = std::strerror(errno);
      return false;
    }
    mounts_.push_back(dir);
    return true;
  }
  // The database folder read-only, and writable again: for root, whom
  // permission bits do not stop, a read-only bind mount of the folder on
  // itself; for anyone else, chmod a-w of the folder and its files.
  bool MakeReadOnly(const std::string& dir, std::string* why) {
    if (geteuid() == 0) return MountReadOnly(dir, why);
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      fs::permissions(e.path(), fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                      fs::perm_options::remove, ec);
    }
    fs::permissions(dir, fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                    fs::perm_options::remove, ec);
    chmodded_.push_back(dir);
    *why = ec.message();
    return !ec;
  }
  void MakeWritable(const std::string& dir) {
    if (geteuid() == 0) return Unmount(dir);
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_write, fs::perm_options::add, ec);
    ASSERT_FALSE(ec) << ec.message();
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      fs::permissions(e.path(), fs::perms::owner_write, fs::perm_options::add, ec);
    }
    ASSERT_FALSE(ec) << ec.message();
    chmodded_.erase(std::find(chmodded_.begin(), chmodded_.end(), dir));
  }
  // A read-only bind mount of the folder on itself (a process with files
  // open in it keeps writing those).
  bool MountReadOnly(const std::string& dir, std::string* why) {
    if (mount(dir.c_str(), dir.c_str(), nullptr, MS_BIND, nullptr) != 0) {
      *why = std::strerror(errno);
      return false;
    }
    mounts_.push_back(dir);
    if (mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) != 0) {
      *why = std::strerror(errno);
      return false;
    }
    return true;
  }
  // Lazily: a vigild started on the read-only folder still has its files
  // open through it; it finds the writable folder when it opens them again.
  void Unmount(const std::string& dir) {
    ASSERT_EQ(umount2(dir.c_str(), MNT_DETACH), 0) << std::strerror(errno);
    mounts_.erase(std::find(mounts_.begin(), mounts_.end(), dir));
  }

  ScratchDir dir_;  // first: removed last
  std::string db_path_;
  std::vector<std::string> mounts_, chmodded_;
  std::unique_ptr<Process> server_;
  std::vector<std::unique_ptr<Process>> workers_;
  std::string server_log_, address_;
  int rest_port_ = 0;
  int server_starts_ = 0;
  std::map<std::string, Table> local_runs_;
};

// `n` random moments of a sweep, as numbers of trials done: one drawn
// uniformly in each of n equal slots of [lo, hi] x total, so they spread
// over the sweep and leave its end undisturbed.
std::vector<std::int64_t> Moments(std::mt19937& rng, int n, double lo, double hi, int total) {
  std::vector<std::int64_t> out;
  const double slot = (hi - lo) / n;
  for (int i = 0; i < n; ++i) {
    out.push_back(static_cast<std::int64_t>(
        std::uniform_real_distribution<double>(lo + i * slot, lo + (i + 1) * slot)(rng) * total));
  }
  return out;
}

// 1. Workers are killed with SIGKILL at random moments, five times during
// one sweep, each replaced by a new worker; the sweep completes, every
// trial once, with the undisturbed results.
TEST_F(FaultTest, WorkersKilledAtRandomMomentsSweepCompletesExactlyOnce) {
  // Five kills can land on the same trial by chance (a replacement worker
  // holds its first claim while it loads the map): the attempt cap is for
  // trials that kill their workers, which is not what this test is about.
  ASSERT_NO_FATAL_FAILURE(StartServer("127.0.0.1:0", {"--max-attempts", "100"}));
  const unsigned seed = Seed(20261214);
  std::mt19937 rng(seed);
  std::cout << "[ info ] seed " << seed << "\n";
  std::vector<Process*> live = {&StartWorker("w0", Chatty()), &StartWorker("w1", Chatty())};
  const int repeats = 16, total = SpecTrials(repeats);
  // 20,000 steps: a few seconds of sweep, so five kills with progress
  // between them fit in it on a fast machine too.
  const std::string spec = Spec("kills", repeats, 20000);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);

  // Each kill waits for its moment and for progress since the previous one
  // (so it does not only hit replacements still loading the map), then a
  // random few milliseconds more, and takes a random victim.
  const std::vector<std::int64_t> moments = Moments(rng, 5, 0.05, 0.75, total);
  std::int64_t last = 0;
  int kills = 0;
  for (std::size_t i = 0; i < moments.size(); ++i) {
    ASSERT_TRUE(WaitDoneAtLeast(id, std::max(moments[i], last + total / 50), 90)) << Status(id).dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 50)(rng)));
    const std::size_t v = std::uniform_int_distribution<std::size_t>(0, live.size() - 1)(rng);
    const auto before = Status(id);
    ASSERT_NE(before.value("state", ""), "done") << "the sweep ended before kill " << i + 1;
    live[v]->Kill(SIGKILL);
    ASSERT_EQ(live[v]->Wait(), 128 + SIGKILL);
    last = before.value("done", std::int64_t{0});
    std::cout << "[ info ] kill " << ++kills << " (moment " << moments[i] << "): worker " << v << " at " << last
              << "/" << total << " done, " << before.value("leased", 0) << " leased\n";
    live[v] = &StartWorker("r" + std::to_string(i), Chatty());
  }
  EXPECT_GE(kills, 4);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << ReadAll(server_log_);
  // The killed workers held leases; they ran out and their trials ran again.
  EXPECT_GT(Metric("vigil_expired_leases_total"), 0);
  std::cout << "[ info ] expired leases " << Metric("vigil_expired_leases_total") << ", duplicate reports "
            << Metric("vigil_duplicate_reports_total") << "\n";
  ExpectExactlyOnceAndSameAsLocalRun(id, spec, total);
}

// 2. vigild is killed with SIGKILL and restarted on the same database and
// address twice during one sweep; the same two workers ride it out and
// reconnect by themselves.
TEST_F(FaultTest, ServerKilledAndRestartedTwiceWorkersReconnect) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  const std::string address = address_;
  const unsigned seed = Seed(6);
  std::mt19937 rng(seed);
  std::cout << "[ info ] seed " << seed << "\n";
  Process& a = StartWorker("w0", Chatty());
  Process& b = StartWorker("w1", Chatty());
  const int repeats = 16, total = SpecTrials(repeats);
  // 20,000 steps (about 10 ms a trial here): with 2,000 the whole sweep ran
  // in half a second and ended between the two kills.
  const std::string spec = Spec("restarts", repeats, 20000);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  // Two moments, and each time a random time down, up to beyond the lease
  // (1.5 s), so that leases run out while vigild is away.
  const std::vector<std::int64_t> moments = Moments(rng, 2, 0.10, 0.70, total);
  std::int64_t last = 0;
  for (int i = 0; i < 2; ++i) {
    // The workers are back at work since the last restart.
    ASSERT_TRUE(WaitDoneAtLeast(id, std::max(moments[i], last + total / 20), 90)) << Status(id).dump();
    const auto before = Status(id);
    ASSERT_NE(before.value("state", ""), "done") << "the sweep ended before kill " << i + 1;
    ASSERT_NO_FATAL_FAILURE(KillServer());
    const int down_ms = std::uniform_int_distribution<int>(100, 2500)(rng);
    std::cout << "[ info ] vigild killed at " << before.value("done", 0) << "/" << total << " done, "
              << before.value("leased", 0) << " leased; down " << down_ms << " ms\n";
    std::this_thread::sleep_for(std::chrono::milliseconds(down_ms));
    ASSERT_NO_FATAL_FAILURE(StartServer(address));
    ASSERT_EQ(address_, address);
    // Nothing committed was lost.
    last = Done(id);
    EXPECT_GE(last, before.value("done", std::int64_t{0}));
  }
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << ReadAll(server_log_);
  EXPECT_TRUE(a.running()) << a.Log();
  EXPECT_TRUE(b.running()) << b.Log();
  // A retried call of w0's succeeded: it may still be backing off when the
  // sweep ends (w1 can finish it), so this waits for the line.
  EXPECT_TRUE(test_util::WaitFor([&] { return Contains(a.Log(), "succeeded after"); }, 60)) << a.Log();
  std::cout << "[ info ] after the last restart: expired leases " << Metric("vigil_expired_leases_total")
            << ", duplicate reports " << Metric("vigil_duplicate_reports_total") << "\n";
  ExpectExactlyOnceAndSameAsLocalRun(id, spec, total);
}

// 3. A worker frozen (SIGSTOP) while it holds trials, past its lease: its
// trials run elsewhere and the sweep completes. Woken (SIGCONT), it reports
// what it had: duplicates, counted as such, stored nowhere.
TEST_F(FaultTest, FrozenWorkersLateReportsAreDuplicatesNotCountedTwice) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  // Trials of about a second, so the frozen worker is surely in the middle
  // of one; 3 k x 2 algorithms x 2 repeats.
  const std::string spec = R"({"name": "frozen", "base_seed": 9, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": [1, 2, 3], "algorithm": ["pso", "ecoli"]}, "fixed": {"steps": 100000, "comm_range": 4}})";
  const int total = 12;
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  Process& frozen = StartWorker("frozen", {"--log-level", "debug"});
  // It is the only worker: trials leased are its own. It holds them until
  // reported, a batch of four at a time, each trial running about a second.
  ASSERT_TRUE(WaitFor([&] { return Status(id).value("leased", 0) > 0; }, 60)) << Status(id).dump() << frozen.Log();
  // Frozen once it has started the first of them (not frozen before, the
  // claim alone could be dropped unrun at SIGCONT, and there would be
  // nothing to report twice).
  ASSERT_TRUE(frozen.WaitForLog(" trial 0 started", 60)) << frozen.Log();
  frozen.Kill(SIGSTOP);
  const auto at_freeze = Status(id);
  std::cout << "[ info ] frozen with " << at_freeze.value("leased", 0) << " leased, " << at_freeze.value("done", 0)
            << " done\n";
  ASSERT_LT(at_freeze.value("done", 0), total);
  StartWorker("w1");
  StartWorker("w2");
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << ReadAll(server_log_);
  EXPECT_GT(Metric("vigil_expired_leases_total"), 0);
  // (Normally none yet; a heartbeat of w1 or w2 delayed past the lease on a
  // loaded machine could make one.)
  const long long duplicates_before = Metric("vigil_duplicate_reports_total");
  ASSERT_GE(duplicates_before, 0);
  const long long stored_before = Metric("vigil_results_stored_total");
  EXPECT_EQ(stored_before, total);

  frozen.Kill(SIGCONT);
  // It finishes the trial it was running and reports it, or reports the
  // results it had not sent yet: the store already has them.
  ASSERT_TRUE(WaitFor([&] { return Metric("vigil_duplicate_reports_total") > duplicates_before; }, 60))
      << frozen.Log() << ReadAll(server_log_);
  EXPECT_TRUE(Contains(ReadAll(server_log_), "duplicate result of sweep " + std::to_string(id)));
  EXPECT_EQ(Metric("vigil_results_stored_total"), stored_before) << "a late report was stored";
  EXPECT_TRUE(frozen.running()) << frozen.Log();
  ExpectExactlyOnceAndSameAsLocalRun(id, spec, total);
}

// 4a. The database's folder becomes read-only while a sweep runs, and
// vigild is even restarted on it: new sweeps are refused naming the
// database, reads go on, nothing is written meanwhile; once the folder is
// writable again the same vigild (no restart) takes the submission and the
// running sweep completes from the workers' retried reports.
TEST_F(FaultTest, ReadOnlyDatabaseFolderRefusesWritesKeepsReadsAndRecovers) {
  const std::string folder = fs::path(db_path_).parent_path().string();
  if (geteuid() == 0) {
    // Can we? (mounts allowed here)
    fs::create_directories(folder);
    std::string why;
    if (!MountReadOnly(folder, &why)) GTEST_SKIP() << "cannot bind-mount a folder read-only: " << why;
    ASSERT_NO_FATAL_FAILURE(Unmount(folder));
  }
  ASSERT_NO_FATAL_FAILURE(StartServer());
  const std::string address = address_;
  StartWorker("w0", Chatty());
  StartWorker("w1", Chatty());
  const std::string first = Spec("before", 2, 2000, 1), running = Spec("running", 16, 2000, 2),
                    later = Spec("later", 2, 2000, 3);
  const std::int64_t s1 = Submit(first);
  ASSERT_TRUE(WaitDone(s1)) << Status(s1).dump();
  const std::int64_t s2 = Submit(running);
  ASSERT_TRUE(WaitDoneAtLeast(s2, 20)) << Status(s2).dump();

  std::string why;
  ASSERT_TRUE(MakeReadOnly(folder, &why)) << why;
  auto refused = TrySubmit(later);
  EXPECT_EQ(refused.exit_code, 5) << refused.out;
  EXPECT_TRUE(Contains(refused.out, "read-only")) << refused.out;
  EXPECT_TRUE(Contains(refused.out, db_path_)) << refused.out;
  std::cout << "[ info ] refused: " << refused.out;
  // The workers are refused too, their reports included, and wait.
  ASSERT_TRUE(WaitFor([&] { return Contains(WorkerLogs(), "ReportResults: UNAVAILABLE: report: "); }, 30))
      << WorkerLogs();
  EXPECT_TRUE(Contains(WorkerLogs(), "read-only")) << WorkerLogs();
  const std::int64_t frozen_done = Done(s2);
  // Reads go on.
  EXPECT_EQ(CliStatus(s1).value("done", 0), SpecTrials(2));
  EXPECT_EQ(CliStatus(s2).value("done", std::int64_t{0}), frozen_done);
  ExpectExactlyOnceAndSameAsLocalRun(s1, first, SpecTrials(2));
  EXPECT_EQ(Cli("list --format json").exit_code, 0);
  EXPECT_EQ(Cli("results " + std::to_string(s1) + " --format json --bootstrap 200").exit_code, 0);
  // The counter of stored results holds what the two sweeps hold: the
  // refused reports added nothing to it.
  EXPECT_EQ(Metric("vigil_results_stored_total"), SpecTrials(2) + frozen_done);

  // vigild dies and is started again on the read-only folder: it serves
  // what it has and refuses writes.
  ASSERT_NO_FATAL_FAILURE(KillServer());
  ASSERT_NO_FATAL_FAILURE(StartServer(address));
  EXPECT_TRUE(Contains(ReadAll(server_log_), "read-only")) << ReadAll(server_log_);
  refused = TrySubmit(later);
  EXPECT_EQ(refused.exit_code, 5) << refused.out;
  EXPECT_TRUE(Contains(refused.out, "read-only")) << refused.out;
  EXPECT_TRUE(Contains(refused.out, db_path_)) << refused.out;
  EXPECT_EQ(CliStatus(s1).value("done", 0), SpecTrials(2));
  EXPECT_EQ(Done(s2), frozen_done) << "something was written to the read-only folder";
  EXPECT_NE(Status(s2).value("state", ""), "done");
  const int retried_before = Count(WorkerLogs(), "ReportResults: succeeded after");

  // Writable again: the same vigild takes the submission, the workers' reports
  // get through, both sweeps complete.
  ASSERT_NO_FATAL_FAILURE(MakeWritable(folder));
  const std::int64_t s3 = Submit(later);
  ASSERT_GT(s3, 0);
  ASSERT_TRUE(WaitDone(s2)) << Status(s2).dump() << ReadAll(server_log_);
  ASSERT_TRUE(WaitDone(s3)) << Status(s3).dump();
  // The refused reports were sent again and went through.
  EXPECT_GT(Count(WorkerLogs(), "ReportResults: succeeded after"), retried_before) << WorkerLogs();
  for (const auto& w : workers_) EXPECT_TRUE(w->running()) << w->Log();
  ExpectExactlyOnceAndSameAsLocalRun(s1, first, SpecTrials(2));
  ExpectExactlyOnceAndSameAsLocalRun(s2, running, SpecTrials(16));
  ExpectExactlyOnceAndSameAsLocalRun(s3, later, SpecTrials(2));
}

// 4b. The disk fills up while a sweep runs: new sweeps are refused naming
// the database and the disk, reads go on, results already stored stay;
// /healthz and the gRPC health service say NOT_SERVING with the failed
// write's error; once space returns, health is SERVING again, the
// submission succeeds and both sweeps complete. vigild logs the first
// failed write and the recovery once each.
TEST_F(FaultTest, FullDiskRefusesNewSweepsKeepsResultsAndRecovers) {
  const std::string mnt = dir_.str() + "/small";
  std::string why;
  if (!MountTmpfs(mnt, "size=16m", &why)) GTEST_SKIP() << "cannot mount a small tmpfs (needs root): " << why;
  db_path_ = mnt + "/vigil.db";
  ASSERT_NO_FATAL_FAILURE(StartServer());
  StartWorker("w0");
  StartWorker("w1");
  const std::string first = Spec("before", 2, 2000, 1), running = Spec("running", 16, 2000, 2),
                    later = Spec("later", 2, 2000, 3);
  const std::int64_t s1 = Submit(first);
  ASSERT_TRUE(WaitDone(s1)) << Status(s1).dump();
  const std::int64_t s2 = Submit(running);
  ASSERT_TRUE(WaitDoneAtLeast(s2, 20)) << Status(s2).dump();

  // Fill the disk to the last page.
  const std::string filler = mnt + "/filler";
  {
    std::FILE* f = std::fopen(filler.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::setvbuf(f, nullptr, _IONBF, 0);
    std::vector<char> block(1 << 16, 'x');
    for (std::size_t size = block.size(); size > 0; size /= 2) {
      while (std::fwrite(block.data(), 1, size, f) == size) {
      }
      std::clearerr(f);
    }
    std::fclose(f);
  }
  const auto refused = TrySubmit(later);
  EXPECT_EQ(refused.exit_code, 5) << refused.out;
  EXPECT_TRUE(Contains(refused.out, "disk is full")) << refused.out;
  EXPECT_TRUE(Contains(refused.out, db_path_)) << refused.out;
  std::cout << "[ info ] refused: " << refused.out;
  // Health says what the writes meet: not serving, and why; vigild logs
  // the first failed write, once.
  ASSERT_TRUE(WaitHealth(503, 2)) << Health().second.dump() << ReadAll(server_log_);
  {
    const nlohmann::json h = Health().second;
    EXPECT_EQ(h.value("status", ""), "NOT_SERVING") << h.dump();
    EXPECT_EQ(h.value("database", "").rfind("writes failing: ", 0), 0u) << h.dump();
    EXPECT_TRUE(Contains(h.value("database", ""), "disk is full")) << h.dump();
    std::cout << "[ info ] /healthz on the full disk: " << h.dump() << "\n";
  }
  EXPECT_EQ(Count(ReadAll(server_log_), "database writes failing: "), 1) << ReadAll(server_log_);
  // Reads go on, and what was stored stays.
  EXPECT_EQ(CliStatus(s1).value("done", 0), SpecTrials(2));
  ExpectExactlyOnceAndSameAsLocalRun(s1, first, SpecTrials(2));
  EXPECT_EQ(Cli("list --format json").exit_code, 0);
  EXPECT_EQ(Cli("results " + std::to_string(s1) + " --format json --bootstrap 200").exit_code, 0);
  EXPECT_GE(Metric("vigil_results_stored_total"), SpecTrials(2));
  EXPECT_GE(Done(s2), 20);

  // Space returns: health comes back (logged once), the submission
  // succeeds, both sweeps complete.
  fs::remove(filler);
  ASSERT_TRUE(WaitHealth(200, 1)) << Health().second.dump() << ReadAll(server_log_);
  EXPECT_EQ(Health().second, nlohmann::json({{"status", "SERVING"}, {"database", "ok"}}));
  EXPECT_EQ(Count(ReadAll(server_log_), "database writes succeed again"), 1) << ReadAll(server_log_);
  const std::int64_t s3 = Submit(later);
  ASSERT_GT(s3, 0);
  ASSERT_TRUE(WaitDone(s2)) << Status(s2).dump() << ReadAll(server_log_);
  ASSERT_TRUE(WaitDone(s3)) << Status(s3).dump();
  const std::string logs = WorkerLogs();
  std::cout << "[ info ] worker calls refused for the full disk: "
            << Count(logs, "disk is full") << "\n";
  for (const auto& w : workers_) EXPECT_TRUE(w->running()) << w->Log();
  ExpectExactlyOnceAndSameAsLocalRun(s1, first, SpecTrials(2));
  ExpectExactlyOnceAndSameAsLocalRun(s2, running, SpecTrials(16));
  ExpectExactlyOnceAndSameAsLocalRun(s3, later, SpecTrials(2));
  EXPECT_EQ(Count(ReadAll(server_log_), "database writes failing: "), 1) << ReadAll(server_log_);
  EXPECT_EQ(Count(ReadAll(server_log_), "database writes succeed again"), 1) << ReadAll(server_log_);
  EXPECT_EQ(Health().first, 200);
}


// A worker speaking gRPC that lies: a result for a trial leased to another
// worker, an outcome with 400,000 node_idleness values (the map has a few
// dozen nodes), an idleness of 1e308, search_steps of 2^31 - 1. Each is
// refused and none is stored; vigild keeps serving, and the sweep, finished
// by a real worker, exports exactly the one-process run (REST's
// results.csv too).
TEST_F(FaultTest, DishonestWorkersResultsAreRefusedAndTheExportIsTheOneProcessRun) {
  StartServer();
  const std::string spec = Spec("dishonest", 1);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  auto channel = grpc::CreateChannel(address_, grpc::InsecureChannelCredentials());
  auto workers = v1::WorkerService::NewStub(channel);
  auto maps = v1::MapService::NewStub(channel);
  auto trials = v1::TrialService::NewStub(channel);
  auto ctx = [] {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    return c;
  };
  int nodes = 0;
  {
    v1::ListMapsRequest req;
    v1::ListMapsResponse resp;
    ASSERT_TRUE(maps->ListMaps(ctx().get(), req, &resp).ok());
    for (const auto& m : resp.maps()) {
      if (m.name() == "cumberland") nodes = m.nodes();
    }
  }
  ASSERT_GT(nodes, 0);
  auto reg = [&](const std::string& name) {
    v1::RegisterWorkerRequest req;
    req.set_name(name);
    req.set_threads(1);
    req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
    v1::RegisterWorkerResponse resp;
    EXPECT_TRUE(workers->RegisterWorker(ctx().get(), req, &resp).ok());
    return resp.worker_id();
  };
  const std::int64_t holder = reg("holder"), stranger = reg("stranger");
  v1::ClaimTrialsRequest claim;
  claim.set_worker_id(holder);
  claim.set_max_trials(2);
  v1::ClaimTrialsResponse leases;
  ASSERT_TRUE(workers->ClaimTrials(ctx().get(), claim, &leases).ok());
  ASSERT_EQ(leases.ranges_size(), 1);
  const v1::TrialRange& range = leases.ranges(0);
  ASSERT_EQ(range.count(), 2);
  const std::string sha = leases.map_sha256().at("cumberland");
  // The first trial's parameters, as vigild serves them to clients.
  v1::GetTrialRequest get;
  get.set_sweep_id(id);
  get.set_index(range.first());
  v1::GetTrialResponse trial;
  ASSERT_TRUE(trials->GetTrial(ctx().get(), get, &trial).ok());
  const nlohmann::json params = nlohmann::json::parse(trial.params_json());
  auto number = [&](const char* key) {
    const nlohmann::json& v = params.at(key);
    return v.is_string() ? std::stoi(v.get<std::string>()) : v.get<int>();
  };
  const int steps = number("steps"), onset = number("onset_min"), robots = number("n");
  // A plausible outcome (not this trial's: nobody ran it).
  auto outcome = [&] {
    v1::TrialOutcomeValues o;
    o.set_idleness(50);
    o.set_max_idleness(300);
    for (int i = 0; i < nodes; ++i) o.add_node_idleness(50);
    for (int i = 0; i < robots; ++i) {  // no robot switched or searched
      o.add_robot_role_switches(0);
      o.add_robot_search_steps(0);
    }
    o.set_onset(onset);
    o.set_found(false);
    o.set_found_step(-1);
    o.set_ttf(steps - onset);
    return o;
  };
  auto report = [&](std::int64_t worker, const v1::TrialOutcomeValues& o) {
    v1::ReportResultsRequest req;
    req.set_worker_id(worker);
    v1::TrialResult* r = req.add_results();
    r->set_sweep_id(id);
    r->set_index(range.first());
    r->set_map_sha256(sha);
    *r->mutable_outcome() = o;
    v1::ReportResultsResponse resp;
    const grpc::Status s = workers->ReportResults(ctx().get(), req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(resp.stored(), 0);
    EXPECT_EQ(resp.refused(), 1);
  };
  report(stranger, outcome());  // the holder's trial
  v1::TrialOutcomeValues big = outcome();
  for (int i = 0; i < 400000; ++i) big.add_node_idleness(12.345678);
  report(holder, big);
  v1::TrialOutcomeValues huge = outcome();
  huge.set_idleness(1e308);
  huge.set_max_idleness(1e308);
  report(holder, huge);
  v1::TrialOutcomeValues searched = outcome();
  searched.set_search_steps(2147483647);
  report(holder, searched);
  EXPECT_EQ(Status(id).value("done", -1), 0);
  EXPECT_TRUE(Contains(ReadAll(server_log_), "refused: the trial was never leased to it"));
  // The holder gives its trials back; a real worker runs the sweep.
  v1::ReleaseTrialsRequest release;
  release.set_worker_id(holder);
  for (std::int64_t i = range.first(); i < range.first() + range.count(); ++i) {
    v1::TrialRef* r = release.add_trials();
    r->set_sweep_id(range.sweep_id());
    r->set_index(i);
    r->set_attempt(range.attempt());
  }
  v1::ReleaseTrialsResponse released;
  ASSERT_TRUE(workers->ReleaseTrials(ctx().get(), release, &released).ok());
  StartWorker("honest");
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump();
  ExpectExactlyOnceAndSameAsLocalRun(id, spec, SpecTrials(1));
  EXPECT_TRUE(RestCsv(id) == ReadAll(dir_.str() + "/export-" + std::to_string(id) + ".csv"));
}

// A result row larger than a gRPC message (a database may hold one from a
// vigild that did not check results against the map: 400,000
// node_idleness values, 4.4 MB) does not
// break the export: `vigil export` streams it in pieces and writes it whole,
// the same bytes as REST's results.csv.
TEST_F(FaultTest, AResultRowLargerThanAGrpcMessageIsExportedWhole) {
  StartServer();
  const std::string spec = Spec("big-row", 1);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  StartWorker("w");
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump();
  for (auto& w : workers_) w.reset();
  KillServer();
  std::string big;
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT csv_line FROM trials WHERE sweep_id = ? AND idx = 3", -1, &st, nullptr),
              SQLITE_OK);
    sqlite3_bind_int64(st, 1, id);
    ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
    std::string line = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    // node_idleness is the last field but one (map_sha256): replaced.
    while (!line.empty() && line.back() == '\n') line.pop_back();
    const std::size_t sha_at = line.rfind(','), nodes_at = line.rfind(',', sha_at - 1);
    std::string nodes;
    for (int i = 0; i < 400000; ++i) {
      if (i > 0) nodes += ';';
      nodes += "123.456789";
    }
    big = line.substr(0, nodes_at + 1) + nodes + line.substr(sha_at) + "\n";
    ASSERT_GT(big.size(), 4u << 20);
    ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE trials SET csv_line = ? WHERE sweep_id = ? AND idx = 3", -1, &st, nullptr),
              SQLITE_OK);
    sqlite3_bind_text(st, 1, big.data(), static_cast<int>(big.size()), SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, id);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
    sqlite3_finalize(st);
    sqlite3_close(db);
  }
  StartServer();
  const std::string file = dir_.str() + "/export.csv";
  const auto r = Cli("export " + std::to_string(id) + " --out " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string exported = ReadAll(file);
  EXPECT_EQ(std::count(exported.begin(), exported.end(), '\n'), SpecTrials(1) + 1);
  EXPECT_TRUE(Contains(exported, big)) << "the long row is not in the export whole";
  const std::string rest = RestCsv(id);
  EXPECT_TRUE(exported == rest) << exported.size() << " bytes exported, " << rest.size() << " from REST";
  // And again: nothing about the sweep broke for good.
  EXPECT_EQ(Cli("export " + std::to_string(id) + " --out " + file).exit_code, 0);
}

// `vigil workers` after workers go: one stopped with SIGTERM (as a
// container is removed) says so in its last call and is listed as left at
// once, not as connected; one killed with SIGKILL is listed as silent once
// three heartbeat intervals pass without a word from it. (A worker that
// never held a lease is forgotten as it leaves: it is not listed at all.)
TEST_F(FaultTest, StoppedWorkersAreListedAsLeftAndKilledOnesAsSilent) {
  StartServer();
  Process& idle = StartWorker("idle");
  Process& stopped = StartWorker("stopped");
  ASSERT_TRUE(stopped.WaitForLog("registered with")) << stopped.Log();
  ASSERT_TRUE(idle.WaitForLog("registered with")) << idle.Log();
  idle.Kill(SIGTERM);
  ASSERT_EQ(idle.Wait(), 0) << idle.Log();
  const std::int64_t id = Submit(Spec("workers", 1));
  ASSERT_TRUE(WaitDoneAtLeast(id, 1)) << Status(id).dump();  // "stopped" has held leases
  Process& killed = StartWorker("killed");
  auto row = [&](const std::string& name) {
    const std::string out = Cli("workers").out;
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
      if (Contains(line, " " + name + " ")) return line;
    }
    return std::string();
  };
  ASSERT_TRUE(WaitFor([&] { return Contains(row("stopped"), " ok") && Contains(row("killed"), " ok"); }, 60))
      << Cli("workers").out;
  EXPECT_EQ(row("idle"), "") << Cli("workers").out;
  stopped.Kill(SIGTERM);
  ASSERT_EQ(stopped.Wait(), 0) << stopped.Log();
  EXPECT_TRUE(Contains(row("stopped"), "left")) << Cli("workers").out;
  EXPECT_TRUE(Contains(row("stopped"), "*")) << Cli("workers").out;
  killed.Kill(SIGKILL);
  ASSERT_EQ(killed.Wait(), 128 + SIGKILL);
  EXPECT_TRUE(WaitFor([&] { return Contains(row("killed"), "silent"); }, 30)) << Cli("workers").out;
  EXPECT_TRUE(Contains(row("stopped"), "left")) << Cli("workers").out;
}

}  // namespace
}  // namespace vigil
