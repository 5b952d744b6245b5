// ServerState: what vigild's four services share — the experiment store,
// the map catalog, each sweep's expansion plan, the cache of aggregated
// results, and the hub that carries live telemetry from workers to
// watchers. One per process; every method is thread-safe.
#pragma once

#include <grpcpp/grpcpp.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <semaphore>
#include <set>
#include <tuple>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/map_catalog.h"
#include "core/status.h"
#include "core/sweep_spec.h"
#include "core/world_cache.h"
#include "db/experiment_store.h"
#include "server/analysis_pool.h"
#include "server/metrics.h"
#include "server/report_cache.h"
#include "server/trial_table_view.h"
#include "server/worker_activity.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil::server {

struct ServerOptions {
  std::string db_path = "./var/vigil.db";
  std::string listen = "127.0.0.1:50051";
  std::vector<std::string> map_dirs;
  std::int64_t lease_ms = 30000;      // a claim is held this long without a heartbeat
  std::int64_t heartbeat_ms = 5000;   // workers heartbeat this often
  int max_attempts = 3;               // a trial that fails this often is failed
  WorkerErrorPolicy worker_errors;    // when a worker that keeps failing gets no trials
  std::uint64_t max_trials_per_sweep = 10'000'000;
  int max_trial_steps = 1'000'000;    // a new sweep's longest trial (the paper's run 2,000)
  int default_bootstrap = 10000;
  std::string token;                      // "" : no authentication
  std::string tls_cert, tls_key;          // PEM files; both or neither
  std::string http_listen = "127.0.0.1:8080";  // REST/JSON API; "" : off
  std::int64_t max_request_bytes = 4 << 20;    // a gRPC message or REST body
  int http_threads = 256;                      // REST connections served at once
  std::int64_t http_header_timeout_ms = 10000; // a REST request's headers must be in by then
  std::string web_root;                        // the page's files; "" : no page
  // Memory and threads (docs/ARCHITECTURE.md, "Memory bounds").
  int max_streams = 128;                       // live streams open at once, per front door
  std::int64_t watch_buffer_bytes = 8 << 20;   // telemetry frames one watcher may fall behind
  std::int64_t report_cache_bytes = 32 << 20;  // computed analyses kept
  int analysis_threads = 2;                    // analyses run at once, one thread each
  int max_bootstrap = 20000;                   // resamples one results request may ask for
};

// Frames of one watched trial, from SendTelemetry to WatchTrial. Each
// watcher's queue is held to a budget of bytes (--watch-buffer-bytes): a
// watcher that falls further behind (a client that does not read) loses
// its queue and is told so (`overflowed`); its stream then ends with
// RESOURCE_EXHAUSTED rather than going on with a silent gap. Frames are
// counted by their encoded size.
class TelemetryHub {
 public:
  struct Subscription {
    std::mutex mu;
    std::condition_variable cv;
    std::deque<v1::TelemetryFrame> frames;
    std::size_t bytes = 0;     // of `frames`
    bool closed = false;       // the trial's last frame is in
    bool overflowed = false;   // fell more than the budget behind; frames were lost
    bool cancelled = false;    // its sweep was cancelled
  };
  using Key = std::pair<std::int64_t, std::int64_t>;  // (sweep, index)

  TelemetryHub(std::size_t budget_bytes, Metrics& metrics) : budget_(budget_bytes), metrics_(metrics) {}

  std::shared_ptr<Subscription> Subscribe(Key key);
  void Unsubscribe(Key key, const std::shared_ptr<Subscription>& s);
  void Publish(const v1::TelemetryFrame& frame);
  bool Watched(Key key) const;
  // Wakes every watcher of the sweep's trials with `cancelled` set.
  void CancelSweep(std::int64_t sweep_id);
  std::size_t budget() const { return budget_; }

 private:
  void Erase(Key key, const std::shared_ptr<Subscription>& s);  // mu_ held

  const std::size_t budget_;
  Metrics& metrics_;
  mutable std::mutex mu_;
  std::map<Key, std::vector<std::shared_ptr<Subscription>>> subs_;
};

class ServerState {
 public:
  ServerState(ServerOptions options, std::unique_ptr<ExperimentStore> store);

  const ServerOptions& options() const { return options_; }
  ExperimentStore& store() { return *store_; }
  const MapCatalog& catalog() const { return catalog_; }
  TelemetryHub& hub() { return hub_; }
  Metrics& metrics() { return metrics_; }
  TrialTableCache& tables() { return tables_; }
  WorkerActivity& activity() { return activity_; }

  // A map by name from the catalog, loaded once (failures are not kept, so
  // a map fixed on disk loads at the next call).
  Result<std::shared_ptr<const MapBundle>> Map(const std::string& name);
  // The bytes that map was built from, kept with it: what GetMapBundle
  // sends, so a worker's copy is the very one vigild runs and hashes.
  Result<std::shared_ptr<const MapFileSet>> BundleFiles(const std::string& name);
  // Its content hash; "" when the map does not load.
  std::string MapSha256(const std::string& name);
  // Worlds (map + source + signal model) for replays, built once each.
  WorldCache& worlds() { return worlds_; }
  // Builds the worlds of these done trials of the sweep on a thread of its
  // own, so that the first replay of one of them does not wait for its
  // world (~0.1 s of a core for Cumberland's signal map, several times that
  // on a loaded machine): the trial table calls it for the rows it serves.
  // At most kWarmPerCall new worlds a call, each asked for once, built at
  // the lowest CPU priority; returns at once. Queued builds that have not started when the server stops
  // are dropped.
  static constexpr int kWarmPerCall = 4;
  void WarmReplayWorlds(std::int64_t sweep_id, const std::vector<std::int64_t>& indices);

  // Replays run at once at most; a ReplaySlot holds one while it lives.
  static constexpr int kReplaySlots = 2;
  class ReplaySlot {
   public:
    explicit ReplaySlot(ServerState& s) : s_(s), held_(s.replay_slots_.try_acquire()) {}
    ~ReplaySlot() {
      if (held_) s_.replay_slots_.release();
    }
    ReplaySlot(const ReplaySlot&) = delete;
    ReplaySlot& operator=(const ReplaySlot&) = delete;
    bool held() const { return held_; }

   private:
    ServerState& s_;
    bool held_;
  };

  // A live stream (a progress or telemetry watch, a following results
  // stream) holds a StreamSlot of its front door while it is open. At most
  // --max-streams are open on gRPC, and on REST at most that or half of
  // --http-threads, whichever is fewer, so that streams never hold every
  // REST thread; a stream beyond it is refused (RESOURCE_EXHAUSTED, 503).
  class StreamSlot {
   public:
    StreamSlot(ServerState& s, Api api);
    ~StreamSlot();
    StreamSlot(const StreamSlot&) = delete;
    StreamSlot& operator=(const StreamSlot&) = delete;
    bool held() const { return held_; }
    // What a refused stream is told.
    std::string Refusal() const;

   private:
    ServerState& s_;
    Api api_;
    bool held_;
  };
  int StreamLimit(Api api) const;

  // OK when the call may proceed: no token is configured, or the call's
  // metadata carries it. A null context is an in-process call: admitted
  // only inside an InProcessAdmission on the calling thread (the REST API
  // holds one once it has checked the request's own header), so that a
  // path that forgot its check is refused rather than waved through.
  // Refusals are UNAUTHENTICATED and say nothing more.
  grpc::Status Admit(const grpc::ServerContext* ctx) const;
  // While one lives, Admit(nullptr) on this thread is OK.
  class InProcessAdmission {
   public:
    InProcessAdmission();
    ~InProcessAdmission();
    InProcessAdmission(const InProcessAdmission&) = delete;
    InProcessAdmission& operator=(const InProcessAdmission&) = delete;

   private:
    bool outer_;
  };

  // What /healthz and the gRPC health service report. Serving means the
  // database answers a query and can be written (new sweeps, claims and
  // results can be stored); a read-only database still serves reads, but
  // is not serving in this sense, because the queue cannot move.
  struct Health {
    bool serving = false;
    std::string database;  // "ok", or what is wrong ("read-only: ...", "unreadable: ...")
  };
  // Checked at most every 500 ms, whoever asks (it is open to callers
  // without the token).
  Health CheckHealth();

  // Parses and validates a spec against the server's maps and limits.
  Result<SweepSpec> ValidateSpec(const std::string& spec_json) const;
  // The sweep's plan, parsed once from its stored spec.
  Result<std::shared_ptr<const SweepPlan>> Plan(std::int64_t sweep_id);

  // The analysis of a sweep's stored results, exactly as `vigil analyze`
  // of its exported CSV computes it; recomputed only when results arrived
  // since, and at most every 5 s while the sweep runs; while one caller
  // recomputes a running sweep's report, the others get the previous one.
  // Analyses run on the AnalysisPool (--analysis-threads), never on the
  // caller's thread; callers of one key share one analysis. When the
  // pool's queue is full the answer is an IoError (UNAVAILABLE: retry)
  // naming --analysis-threads. Reports are kept in a ReportCache of
  // --report-cache-bytes. `abandoned`, polled while waiting, lets a caller
  // that has gone stop waiting (the analysis still completes and is kept).
  using Report = AnalysisReportText;
  Result<Report> Results(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                         AnalysisUnit unit = AnalysisUnit::kTrial, Aggregate aggregate = Aggregate::kMedian,
                         const std::function<bool()>& abandoned = {});
  // The bytes the report cache holds now.
  std::size_t ReportCacheBytes();

  // Trials per second over the last ~10 s of a sweep (from GetSweep calls).
  double Rate(const SweepInfo& s);

  static std::int64_t NowMs();

 private:
  ServerOptions options_;
  std::unique_ptr<ExperimentStore> store_;
  MapCatalog catalog_;
  Metrics metrics_;
  TelemetryHub hub_;
  TrialTableCache tables_;
  WorkerActivity activity_;
  struct LoadedMap {
    std::shared_ptr<const MapFileSet> files;
    std::shared_ptr<const MapBundle> bundle;
  };
  Result<LoadedMap> Load(const std::string& name);
  std::mutex maps_mu_;
  std::map<std::string, LoadedMap> maps_;
  WorldCache worlds_;
  std::counting_semaphore<kReplaySlots> replay_slots_{kReplaySlots};
  std::mutex mu_;
  std::map<std::int64_t, std::shared_ptr<const SweepPlan>> plans_;
  Result<Report> Analyse(std::int64_t sweep_id, int bootstrap, std::uint64_t seed, AnalysisUnit unit,
                         Aggregate aggregate);
  std::mutex cache_mu_;  // guards reports_ and analysing_
  ReportCache reports_;
  std::map<ReportCache::Key, std::shared_future<Result<Report>>> analysing_;  // queued or running
  std::array<std::atomic<int>, 2> streams_{};  // open, by Api
  std::map<std::int64_t, std::deque<std::pair<std::int64_t, std::int64_t>>> samples_;
  std::mutex health_mu_;
  Health health_;
  std::int64_t health_checked_ms_ = -1;
  std::mutex warm_mu_;
  std::set<std::string> warm_asked_;  // world keys WarmReplayWorlds has queued
  // Last: their threads run analyses and world builds that use everything
  // above, so they are destroyed (and joined) first.
  AnalysisPool analysis_;
  AnalysisPool warmer_{1, 2 * kWarmPerCall};  // WarmReplayWorlds's one thread
};

// Status -> grpc::Status with the same meaning.
grpc::Status ToGrpc(const Status& s);
// SweepInfo -> the API's Sweep.
void ToProto(const SweepInfo& s, v1::Sweep* out);
// Every parameter of a trial as a JSON object of name -> text, plus the
// trial's "repeat" within its sweep when repeat >= 0.
std::string ParamsJson(const TrialParams& p, int repeat = -1);

}  // namespace vigil::server
