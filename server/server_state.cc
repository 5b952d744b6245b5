#include "server/server_state.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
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

std::string ParamsJson(const TrialParams& p, int repeat) {
  nlohmann::json j = nlohmann::json::object();
  for (const ParamInfo& info : TrialParamInfo()) j[info.name] = FormatTrialParam(p, info.name);
  if (repeat >= 0) j["repeat"] = std::to_string(repeat);
  return j.dump();
}

// --- TelemetryHub ------------------------------------------------------------

std::shared_ptr<TelemetryHub::Subscription> TelemetryHub::Subscribe(Key key) {
  auto s = std::make_shared<Subscription>();
  std::lock_guard lock(mu_);
  subs_[key].push_back(s);
  return s;
}

void TelemetryHub::Unsubscribe(Key key, const std::shared_ptr<Subscription>& s) {
  std::lock_guard lock(mu_);
  auto it = subs_.find(key);
  if (it == subs_.end()) return;
  auto& v = it->second;
  v.erase(std::remove(v.begin(), v.end(), s), v.end());
  if (v.empty()) subs_.erase(it);
}

void TelemetryHub::Publish(const v1::TelemetryFrame& frame) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard lock(mu_);
    auto it = subs_.find({frame.sweep_id(), frame.index()});
    if (it == subs_.end()) return;
    targets = it->second;
  }
  for (auto& s : targets) {
    std::lock_guard lock(s->mu);
    if (s->frames.size() < 10000) s->frames.push_back(frame);  // a slow watcher loses frames, not memory
    if (frame.last()) s->closed = true;
    s->cv.notify_all();
  }
}

bool TelemetryHub::Watched(Key key) const {
  std::lock_guard lock(mu_);
  return subs_.count(key) > 0;
}

// --- ServerState -------------------------------------------------------------

ServerState::ServerState(ServerOptions options, std::unique_ptr<ExperimentStore> store)
    : options_(std::move(options)),
      store_(std::move(store)),
      catalog_(MapCatalog::StandardSearchPath(options_.map_dirs)),
      worlds_([this](const std::string& name) { return Map(name); }) {}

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

Result<ServerState::Report> ServerState::Results(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                                                 AnalysisUnit unit, Aggregate aggregate) {
  auto info = store_->GetSweep(sweep_id);
  if (!info.ok()) return info.status();
  // The aggregate changes nothing under the trial unit: one cache entry.
  if (unit == AnalysisUnit::kTrial) aggregate = Aggregate::kMedian;
  const auto key = std::make_tuple(sweep_id, bootstrap, seed, unit, aggregate);
  const std::int64_t now = NowMs();
  const bool finished = info->state == SweepState::kDone || info->state == SweepState::kCancelled ||
                        info->state == SweepState::kFailed;
  // Fresh enough: nothing new, or (while running) computed in the last 5 s.
  auto fresh = [&](const CachedReport& c) {
    return c.done == info->done || (!finished && c.done >= 0 && now - c.computed_ms < 5000);
  };
  {
    std::lock_guard lock(cache_mu_);
    const CachedReport& c = reports_[key];
    // While another caller refreshes a running sweep's report, the last one
    // (at most one analysis old) is served rather than waited for. A
    // finished sweep's report is always its final one.
    if (fresh(c) || (!finished && c.done >= 0 && c.refreshing)) return c.report;
  }
  std::lock_guard one(report_mu_);  // one analysis at a time: each uses every core
  {
    std::lock_guard lock(cache_mu_);
    CachedReport& c = reports_[key];
    if (fresh(c)) return c.report;  // someone refreshed it while we waited
    c.refreshing = true;
  }
  auto done_refreshing = [&] {
    std::lock_guard lock(cache_mu_);
    reports_[key].refreshing = false;
  };
  // Analyse what `vigil export` would write, so the two always agree.
  std::string csv = TrialCsvHeader();
  Status s = store_->ForEachCsvLine(sweep_id, [&csv](const std::string& line) {
    csv += line;
    return true;
  });
  if (!s.ok()) {
    done_refreshing();
    return s;
  }
  auto rows = ParseTrialCsv(csv, "sweep " + std::to_string(sweep_id));
  if (!rows.ok()) {
    done_refreshing();
    return rows.status();
  }
  Report r;
  r.trials = static_cast<std::int64_t>(rows->size());
  if (!rows->empty()) {
    AnalysisOptions o;
    o.bootstrap = bootstrap;
    o.seed = seed;
    o.unit = unit;
    o.aggregate = aggregate;
    const AnalysisReport a = Analyze(rows.value(), o);
    r.json = ReportJson(a);
    r.table = ReportTable(a);
  }
  std::lock_guard lock(cache_mu_);
  CachedReport& c = reports_[key];
  c.done = info->done;
  c.computed_ms = now;
  c.report = r;
  c.refreshing = false;
  return r;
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
