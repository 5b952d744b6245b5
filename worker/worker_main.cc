// vigil-worker: claims trials from vigild, runs them, reports the results.
// This file only reads the command line and turns signals into
// Worker::Stop(); worker.h has the behaviour.
//
// Exit codes: 0 done (also after SIGTERM/SIGINT), 1 fatal error, 2 bad
// command line.
#include <fcntl.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "catalog/map_catalog.h"
#include "proto/rpc_credentials.h"
#include "worker/worker.h"

namespace {

constexpr int kExitOk = 0, kExitFatal = 1, kExitUsage = 2;

// The self-pipe: the handler only writes the signal number to it; a thread
// reads it and does the work. A 0 byte tells that thread to end.
int g_signal_pipe[2] = {-1, -1};

void OnSignal(int signo) {
  const int saved = errno;
  const char byte = static_cast<char>(signo);
  [[maybe_unused]] ssize_t n = write(g_signal_pipe[1], &byte, 1);
  errno = saved;
}

bool InstallSignalHandlers() {
  if (pipe2(g_signal_pipe, O_CLOEXEC) != 0) return false;
  // The handler must never block; the reader may.
  fcntl(g_signal_pipe[1], F_SETFL, fcntl(g_signal_pipe[1], F_GETFL) | O_NONBLOCK);
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  return sigaction(SIGTERM, &sa, nullptr) == 0 && sigaction(SIGINT, &sa, nullptr) == 0;
}

// First signal: stop claiming and finish; second: stop at once.
void WatchSignals(vigil::worker::Worker& worker) {
  int seen = 0;
  for (;;) {
    char byte = 0;
    const ssize_t n = read(g_signal_pipe[0], &byte, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0 || byte == 0) return;
    const char* name = byte == SIGINT ? "SIGINT" : "SIGTERM";
    if (++seen == 1) {
      spdlog::info("{}: finishing the running trials (again to stop at once)", name);
      worker.Stop();
    } else {
      spdlog::warn("{}: stopping at once", name);
      worker.Stop(/*now=*/true);
    }
  }
}

std::string HostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "localhost";
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  // First, so that a signal that comes early is not fatal: it waits in the
  // pipe and stops the worker as soon as it runs.
  if (!InstallSignalHandlers()) {
    std::perror("vigil-worker: cannot install signal handlers");
    return kExitFatal;
  }
  vigil::worker::WorkerOptions o;
  const char* env_server = std::getenv("VIGIL_SERVER");
  o.server = env_server && *env_server ? env_server : "127.0.0.1:50051";
  o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.host = HostName();
  o.name = o.host + "-" + std::to_string(getpid());
  int batch = 0;
  std::vector<std::string> map_dirs;
  std::string log_level = "info";

  CLI::App app{"vigil-worker — runs vigil trials for a vigild server"};
  app.set_version_flag("--version", "vigil-worker 0.1.0");
  app.add_option("--server", o.server, "vigild address HOST:PORT (default: $VIGIL_SERVER, else 127.0.0.1:50051)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "Trials run at once (default: the machine's cores)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--map-path", map_dirs,
                 "Folder of local maps, used instead of vigild's copy when the content hashes agree (repeatable; "
                 "then VIGIL_MAP_PATH and the built-in maps/). Without it and VIGIL_MAP_PATH every map comes "
                 "from vigild")
      ->check(CLI::ExistingDirectory)
      ->take_all();
  app.add_option("--cache-dir", o.cache_dir,
                 "Keep maps fetched from vigild in this folder, so a restarted worker need not fetch them again "
                 "(re-checked against vigild's hash at every start)");
  app.add_option("--max-map-bytes", o.max_map_bytes, "The largest map (all its files) accepted from vigild")
      ->check(CLI::Range(std::int64_t{1024}, std::int64_t{2000} << 20))
      ->capture_default_str();
  app.add_option("--name", o.name, "Name shown by the server (default: HOSTNAME-PID)")->capture_default_str();
  app.add_option("--batch", batch, "Trials per claim, at least (default: 4 x threads)")->check(CLI::Range(1, 10000));
  int queue_ahead_ms = 500;
  app.add_option("--queue-ahead-ms", queue_ahead_ms,
                 "Size claims to this worker's speed: keep about this much work queued, claiming again when half "
                 "is left (0: a claim of --batch whenever fewer than --threads trials wait)")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  app.add_option("--max-trials", o.max_trials, "Claim at most N trials in all, run them and exit (default: no limit)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62));
  app.add_flag("--once", o.once, "Exit when a claim returns nothing (after finishing the trials held)");
  std::string token_file, tls_ca;
  app.add_option("--token-file", token_file, "File holding vigild's token (else $VIGIL_TOKEN_FILE, $VIGIL_TOKEN)");
  app.add_option("--tls-ca", tls_ca, "PEM CA certificate: talk TLS to vigild (else $VIGIL_TLS_CA)");
  app.add_option("--log-level", log_level, "Log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  o.batch = batch > 0 ? batch : std::min(10000, 4 * o.threads);
  o.queue_ahead = std::chrono::milliseconds(queue_ahead_ms);
  auto token = vigil::LoadToken(token_file);
  auto creds = vigil::ClientChannelCredentials(tls_ca);
  if (!token.ok() || !creds.ok()) {
    std::fprintf(stderr, "vigil-worker: %s\n", (!token.ok() ? token.status() : creds.status()).message().c_str());
    return kExitUsage;
  }
  o.token = token.value();
  o.credentials = creds.value();
  // Local maps only when asked for: vigild's copies are the reference, and
  // a worker needs nothing but the server (docs/MAPS.md).
  const char* env_maps = std::getenv("VIGIL_MAP_PATH");
  if (!map_dirs.empty() || (env_maps != nullptr && *env_maps != '\0')) {
    o.map_path = vigil::MapCatalog::StandardSearchPath(map_dirs);
  }

  spdlog::set_default_logger(spdlog::stderr_color_mt("vigil-worker"));
  spdlog::set_level(spdlog::level::from_str(log_level));

  int code = kExitOk;
  {
    vigil::worker::Worker worker(o);
    std::thread watcher([&worker] { WatchSignals(worker); });
    const vigil::Status s = worker.Run();
    if (!s.ok()) {
      spdlog::critical("{}", s.message());
      code = kExitFatal;
    }
    const char quit = 0;
    [[maybe_unused]] ssize_t n = write(g_signal_pipe[1], &quit, 1);
    watcher.join();
    if (worker.busy()) {
      // Stopped at once: abandoned trials are still running and the
      // Worker's destructor would wait for them.
      spdlog::shutdown();
      std::fflush(nullptr);
      std::_Exit(code);
    }
  }
  spdlog::shutdown();
  return code;
}
