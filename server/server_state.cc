#include "server/server_state.h"

#include "core/params_json.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/trial_table.h"
#include "proto/rpc_credentials.h"

namespace vigil::server {

std::int64_t ServerState::NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace {
thread_local bool t_in_process_admitted = false;
}  // namespace

ServerState::InProcessAdmission::InProcessAdmission() : outer_(t_in_process_admitted) {
  t_in_process_admitted = true;
}
ServerState::InProcessAdmission::~InProcessAdmission() { t_in_process_admitted = outer_; }

grpc::Status ServerState::Admit(const grpc::ServerContext* ctx) const {
  if (ctx == nullptr) {
    return t_in_process_admitted ? grpc::Status::OK
                                 : grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
  }
  if (options_.token.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  if (it != md.end() && BearerMatches(std::string_view(it->second.data(), it->second.size()), options_.token)) {
    return grpc::Status::OK;
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
}

ServerState::Health ServerState::CheckHealth() {
  std::lock_guard lock(health_mu_);
  const std::int64_t now = NowMs();
  if (health_checked_ms_ >= 0 && now - health_checked_ms_ < 500) return health_;
  const bool first = health_checked_ms_ < 0;
  health_checked_ms_ = now;
  Health h;
  if (auto settings = store_->Settings(); !settings.ok()) {
    h.database = "unreadable: " + settings.status().message();
  } else {
    h.serving = true;
    h.database = "ok";
    // The check ExperimentStore makes before each write (faccessat with the
    // effective ids: root may write a folder without write bits, nobody a
    // read-only file system), so that health says what a write would meet.
    const std::filesystem::path db = options_.db_path;
    const std::string folder = db.parent_path().empty() ? "." : db.parent_path().string();
    for (const std::string& p : {folder, db.string()}) {
      if (faccessat(AT_FDCWD, p.c_str(), W_OK, AT_EACCESS) != 0 && errno != ENOENT) {
        h.serving = false;
        h.database = "read-only: " + p + ": " + std::strerror(errno);
        break;
      }
    }
  }
  if (h.serving != health_.serving && !first) {
    if (h.serving) {
      spdlog::info("health: serving again (database {})", h.database);
    } else {
      spdlog::warn("health: not serving (database {})", h.database);
    }
  }
  health_ = h;
  return h;
}

grpc::Status ToGrpc(const Status& s) {
  switch (s.code()) {
    case Status::Code::kOk:
      return grpc::Status::OK;
    case Status::Code::kInvalidArgument:
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, s.message());
    case Status::Code::kNotFound:
      return grpc::Status(grpc::StatusCode::NOT_FOUND, s.message());
    case Status::Code::kIoError:
      return grpc::Status(grpc::StatusCode::UNAVAILABLE, s.message());
    case Status::Code::kCancelled:
      return grpc::Status(grpc::StatusCode::CANCELLED, s.message());
  }
  return grpc::Status(grpc::StatusCode::INTERNAL, s.message());
}

void ToProto(const SweepInfo& s, v1::Sweep* out) {
  out->set_id(s.id);
  out->set_name(s.name);
  switch (s.state) {
    case SweepState::kQueued:
      out->set_state(v1::SWEEP_STATE_QUEUED);
      break;
    case SweepState::kRunning:
      out->set_state(v1::SWEEP_STATE_RUNNING);
      break;
    case SweepState::kDone:
      out->set_state(v1::SWEEP_STATE_DONE);
      break;
    case SweepState::kCancelled:
      out->set_state(v1::SWEEP_STATE_CANCELLED);
      break;
    case SweepState::kFailed:
      out->set_state(v1::SWEEP_STATE_FAILED);
      break;
  }
  out->set_total(s.total);
  out->set_queued(s.queued);
  out->set_leased(s.leased);
  out->set_done(s.done);
  out->set_failed(s.failed);
  out->set_created_unix_ms(s.created_ms);
  out->set_finished_unix_ms(s.finished_ms);
  out->set_record_telemetry(s.record_telemetry);
  out->set_spec_json(s.spec_json);
}

std::string ParamsJson(const TrialParams& p, int repeat) { return TrialParamsJson(p, repeat); }

// --- TelemetryHub ------------------------------------------------------------

std::shared_ptr<TelemetryHub::Subscription> TelemetryHub::Subscribe(Key key) {
  auto s = std::make_shared<Subscription>();
  std::lock_guard lock(mu_);
  subs_[key].push_back(s);
  metrics_.AddWatchers(1);
  return s;
}

void TelemetryHub::Erase(Key key, const std::shared_ptr<Subscription>& s) {
  auto it = subs_.find(key);
  if (it == subs_.end()) return;
  auto& v = it->second;
  const auto before = v.size();
  v.erase(std::remove(v.begin(), v.end(), s), v.end());
  metrics_.AddWatchers(-static_cast<int>(before - v.size()));
  if (v.empty()) subs_.erase(it);
}

void TelemetryHub::Unsubscribe(Key key, const std::shared_ptr<Subscription>& s) {
  std::lock_guard lock(mu_);
  Erase(key, s);
}

void TelemetryHub::Publish(const v1::TelemetryFrame& frame) {
  const Key key{frame.sweep_id(), frame.index()};
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard lock(mu_);
    auto it = subs_.find(key);
    if (it == subs_.end()) return;
    targets = it->second;
  }
  const std::size_t size = frame.ByteSizeLong();
  for (auto& s : targets) {
    bool overflowed = false;
    {
      std::lock_guard lock(s->mu);
      if (s->overflowed) continue;
      if (s->bytes + size > budget_) {
        // A watcher this far behind is not reading: its queue goes now, and
        // its stream ends saying so, instead of holding the frames for ever.
        s->overflowed = overflowed = true;
        std::deque<v1::TelemetryFrame>().swap(s->frames);
        s->bytes = 0;
      } else {
        s->frames.push_back(frame);
        s->bytes += size;
      }
      if (frame.last()) s->closed = true;
      s->cv.notify_all();
    }
    if (overflowed) {
      // No longer a watcher: if it was the only one, the worker stops
      // sending at its next heartbeat.
      std::lock_guard lock(mu_);
      Erase(key, s);
    }
  }
}

bool TelemetryHub::Watched(Key key) const {
  std::lock_guard lock(mu_);
  return subs_.count(key) > 0;
}

void TelemetryHub::CancelSweep(std::int64_t sweep_id) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard lock(mu_);
    for (auto it = subs_.lower_bound({sweep_id, INT64_MIN}); it != subs_.end() && it->first.first == sweep_id; ++it) {
      targets.insert(targets.end(), it->second.begin(), it->second.end());
    }
  }
  for (auto& s : targets) {
    std::lock_guard lock(s->mu);
    s->cancelled = true;
    s->cv.notify_all();
  }
}

// --- Stream slots ------------------------------------------------------------

int ServerState::StreamLimit(Api api) const {
  if (api == Api::kGrpc) return options_.max_streams;
  return std::max(1, std::min(options_.max_streams, options_.http_threads / 2));
}

ServerState::StreamSlot::StreamSlot(ServerState& s, Api api) : s_(s), api_(api) {
  std::atomic<int>& open = s_.streams_[static_cast<int>(api)];
  const int limit = s_.StreamLimit(api);
  int now = open.load();
  held_ = false;
  while (now < limit) {
    if (open.compare_exchange_weak(now, now + 1)) {
      held_ = true;
      s_.metrics_.AddOpenStreams(api, 1);
      break;
    }
  }
}

ServerState::StreamSlot::~StreamSlot() {
  if (!held_) return;
  --s_.streams_[static_cast<int>(api_)];
  s_.metrics_.AddOpenStreams(api_, -1);
}

std::string ServerState::StreamSlot::Refusal() const {
  const int limit = s_.StreamLimit(api_);
  return api_ == Api::kGrpc
             ? "streams: " + std::to_string(limit) + " live streams are open on gRPC, the most vigild serves at once "
               "(--max-streams); retry when one has closed"
             : "streams: " + std::to_string(limit) + " live streams are open on REST, the most vigild serves at "
               "once (--max-streams, at most half of --http-threads); retry when one has closed";
}

// --- ServerState -------------------------------------------------------------

ServerState::ServerState(ServerOptions options, std::unique_ptr<ExperimentStore> store)
    : options_(std::move(options)),
      store_(std::move(store)),
      catalog_(MapCatalog::StandardSearchPath(options_.map_dirs)),
      hub_(static_cast<std::size_t>(options_.watch_buffer_bytes), metrics_),
      worlds_([this](const std::string& name) { return Map(name); }),
      reports_(static_cast<std::size_t>(options_.report_cache_bytes)),
      // Four waiting per thread: enough for a page's burst of calls, few
      // enough that a flood of distinct requests is refused at once.
      analysis_(options_.analysis_threads, 4 * static_cast<std::size_t>(std::max(1, options_.analysis_threads))) {}

Result<ServerState::LoadedMap> ServerState::Load(const std::string& name) {
  {
    std::lock_guard lock(maps_mu_);
    if (auto it = maps_.find(name); it != maps_.end()) return it->second;
  }
  // Outside the lock: a big map takes a while. The bundle is built from the
  // bytes kept, so what is hashed, run and sent is one and the same.
  MapFiles where;
  auto files = catalog_.ReadFiles(name, &where);
  if (!files.ok()) return files.status();
  auto bundle = BuildMapBundle(files.value(), std::move(where));
  if (!bundle.ok()) return bundle.status();
  LoadedMap loaded{std::make_shared<const MapFileSet>(std::move(files).value()), bundle.value()};
  std::lock_guard lock(maps_mu_);
  return maps_.try_emplace(name, std::move(loaded)).first->second;
}

Result<std::shared_ptr<const MapBundle>> ServerState::Map(const std::string& name) {
  auto m = Load(name);
  if (!m.ok()) return m.status();
  return m->bundle;
}

Result<std::shared_ptr<const MapFileSet>> ServerState::BundleFiles(const std::string& name) {
  auto m = Load(name);
  if (!m.ok()) return m.status();
  return m->files;
}

std::string ServerState::MapSha256(const std::string& name) {
  auto m = Load(name);
  return m.ok() ? m->bundle->sha256() : std::string();
}

Result<SweepSpec> ServerState::ValidateSpec(const std::string& spec_json) const {
  MapSourcesLookup lookup = [this](const std::string& map) -> std::optional<std::vector<std::string>> {
    auto b = catalog_.Load(map);
    if (!b.ok()) return std::nullopt;
    std::vector<std::string> names;
    for (const SignalSource& s : b.value()->sources()) names.push_back(s.name);
    return names;
  };
  SweepLimits limits;
  limits.max_trials = options_.max_trials_per_sweep;
  return ParseSweepSpec(spec_json, lookup, limits);
}

Result<std::shared_ptr<const SweepPlan>> ServerState::Plan(std::int64_t sweep_id) {
  {
    std::lock_guard lock(mu_);
    if (auto it = plans_.find(sweep_id); it != plans_.end()) return it->second;
  }
  auto info = store_->GetSweep(sweep_id, SweepView::kWithSpec);
  if (!info.ok()) return info.status();
  auto spec = ValidateSpec(info->spec_json);
  if (!spec.ok()) return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": stored spec no longer valid: " + spec.status().message());
  auto plan = std::make_shared<const SweepPlan>(std::move(spec).value());
  std::lock_guard lock(mu_);
  plans_.emplace(sweep_id, plan);
  return plan;
}

void ServerState::WarmReplayWorlds(std::int64_t sweep_id, const std::vector<std::int64_t>& indices) {
  if (indices.empty()) return;
  auto plan = Plan(sweep_id);
  if (!plan.ok()) return;
  std::vector<std::pair<std::string, TrialParams>> todo;
  {
    std::lock_guard lock(warm_mu_);
    for (std::int64_t index : indices) {
      if (index < 0 || static_cast<std::uint64_t>(index) >= plan.value()->size()) continue;
      TrialParams p = plan.value()->Trial(static_cast<std::uint64_t>(index)).params;
      // What tells one world from another (WorldCache's key, by map name).
      char model[128];
      std::snprintf(model, sizeof model, "%.17g|%.17g|%.17g|%.17g", p.tx_power, p.frequency, p.wall_loss,
                    p.visit_radius);
      std::string key = p.map + "\n" + p.source + "\n" + model;
      if (!warm_asked_.insert(key).second) continue;
      todo.emplace_back(std::move(key), std::move(p));
      if (todo.size() >= static_cast<std::size_t>(kWarmPerCall)) break;
    }
  }
  for (auto& [key, p] : todo) {
    const bool queued = warmer_.Submit([this, p = std::move(p)] {
      // At the lowest priority (Linux: per thread): a build ahead must not
      // slow the requests being served now, trial-table pages included.
      static thread_local const bool lowered =
          setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19) == 0;
      (void)lowered;
      auto world = worlds_.Get(p);
      if (!world.ok()) spdlog::debug("replay world of map '{}' not built ahead: {}", p.map, world.status().message());
    });
    if (!queued) {  // a full queue: asked again by a later page
      std::lock_guard lock(warm_mu_);
      warm_asked_.erase(key);
    }
  }
}

Result<ServerState::Report> ServerState::Results(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                                                 AnalysisUnit unit, Aggregate aggregate,
                                                 const std::function<bool()>& abandoned) {
  auto info = store_->GetSweep(sweep_id);
  if (!info.ok()) return info.status();
  // The aggregate changes nothing under the trial unit: one cache entry.
  if (unit == AnalysisUnit::kTrial) aggregate = Aggregate::kMedian;
  const ReportCache::Key key{sweep_id, bootstrap, seed, unit, aggregate};
  const std::int64_t now = NowMs();
  const bool finished = info->state == SweepState::kDone || info->state == SweepState::kCancelled ||
                        info->state == SweepState::kFailed;
  // Fresh enough: nothing new, or (while running) computed in the last 5 s.
  auto fresh = [&](const ReportCache::Entry& c) {
    return c.done == info->done || (!finished && now - c.computed_ms < 5000);
  };
  std::shared_future<Result<Report>> pending;
  {
    std::lock_guard lock(cache_mu_);
    const ReportCache::Entry* c = reports_.Find(key);
    if (c && fresh(*c)) return c->report;
    // While a running sweep's report is recomputed, the last one (at most
    // one analysis old) is served rather than waited for. A finished
    // sweep's report is always its final one.
    const bool serve_last = c && !finished;
    if (auto it = analysing_.find(key); it != analysing_.end()) {
      if (serve_last) return c->report;
      pending = it->second;
    } else {
      auto promise = std::make_shared<std::promise<Result<Report>>>();
      pending = promise->get_future().share();
      analysing_.emplace(key, pending);
      const std::int64_t done = info->done;
      const bool queued = analysis_.Submit([this, key, done, now, promise] {
        Result<Report> r = Analyse(std::get<0>(key), std::get<1>(key), std::get<2>(key), std::get<3>(key),
                                   std::get<4>(key));
        {
          std::lock_guard lock(cache_mu_);
          if (r.ok()) {
            reports_.Put(key, ReportCache::Entry{done, now, r.value()});
            metrics_.SetReportCacheBytes(static_cast<std::int64_t>(reports_.bytes()));
          }
          analysing_.erase(key);
        }
        promise->set_value(std::move(r));
      });
      if (!queued) {
        analysing_.erase(key);
        if (serve_last) return c->report;
        return Status::IoError("results: " + std::to_string(analysis_.queue_limit()) + " analyses are already " +
                               "waiting for the " + std::to_string(analysis_.threads()) +
                               " analysis threads (--analysis-threads); retry shortly");
      }
      if (serve_last) return c->report;
    }
  }
  while (pending.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
    if (abandoned && abandoned()) return Status::IoError("results: the caller went away");
  }
  try {
    return pending.get();
  } catch (const std::future_error&) {
    return Status::IoError("results: vigild is stopping");
  }
}

// On a pool thread: one analysis, on this thread alone (the pool's size
// is what bounds the cores analyses take; the counts do not depend on it).
Result<ServerState::Report> ServerState::Analyse(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                                                 AnalysisUnit unit, Aggregate aggregate) {
  // Analyse what `vigil export` would write, so the two always agree.
  std::string csv = TrialCsvHeader();
  Status s = store_->ForEachCsvLine(sweep_id, [&csv](const std::string& line) {
    csv += line;
    return true;
  });
  if (!s.ok()) return s;
  auto rows = ParseTrialCsv(csv, "sweep " + std::to_string(sweep_id));
  if (!rows.ok()) return rows.status();
  Report r;
  r.trials = static_cast<std::int64_t>(rows->size());
  if (!rows->empty()) {
    AnalysisOptions o;
    o.bootstrap = bootstrap;
    o.seed = seed;
    o.unit = unit;
    o.aggregate = aggregate;
    o.threads = 1;
    const AnalysisReport a = Analyze(rows.value(), o);
    r.json = ReportJson(a);
    r.table = ReportTable(a);
  }
  return r;
}

std::size_t ServerState::ReportCacheBytes() {
  std::lock_guard lock(cache_mu_);
  return reports_.bytes();
}

double ServerState::Rate(const SweepInfo& s) {
  const std::int64_t now = NowMs();
  std::lock_guard lock(mu_);
  auto& q = samples_[s.id];
  q.emplace_back(now, s.done);
  while (q.size() > 2 && now - q.front().first > 10000) q.pop_front();
  const auto& [t0, d0] = q.front();
  return now > t0 ? 1000.0 * (s.done - d0) / (now - t0) : 0.0;
}

}  // namespace vigil::server
