// REST routes of sweeps and presets (docs/API.md, "REST routes").
#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <mutex>

#include "core/analysis.h"
#include "core/trial_table.h"
#include "proto/api_json.h"
#include "server/memory_release.h"
#include "server/rest_routes.h"
#include "server/rest_util.h"

namespace vigil::server {
namespace {

using http::Request;
using http::Response;
using M = RestRoute::Method;

// The spec text of a create or expand request: the body, or ?preset=NAME;
// false (after a 400) when it is neither or both.
bool SpecOfRequest(const Request& q, Response& res, std::string& text, bool& is_preset) {
  is_preset = q.has_param("preset");
  if (is_preset && !q.body.empty()) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "preset: give a spec as the body or ?preset=NAME, not both");
    return false;
  }
  if (!is_preset && q.body.empty()) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "body: empty; send a sweep spec (JSON) or use ?preset=NAME");
    return false;
  }
  text = is_preset ? q.get_param_value("preset") : q.body;
  return true;
}

// Stored JSON text as a value to embed: null for empty or unparsable text.
// nlohmann's non-throwing parse gives a "discarded" value there, which
// dumps as `<discarded>`: never valid JSON in an answer.
Json JsonOrNull(const std::string& text) {
  Json j = Json::parse(text, nullptr, false);
  return j.is_discarded() ? Json(nullptr) : j;
}

Json ConfigurationToJson(const ConfigurationPoint& p) {
  return {{"pm", p.pm},
          {"algorithm", p.algorithm},
          {"distribution", DistributionName(p.distribution)},
          {"map", p.map},
          {"n", p.n},
          {"k", p.k},
          {"comm_range", p.comm_range},
          {"source", p.source},
          {"trials", p.trials},
          {"idleness", p.median_idleness},
          {"ttf", p.median_ttf}};
}

// The configurations' answer per sweep, kept while no result arrives (a
// finished paper sweep's takes a second to compute and 1 MB to hold).
// Keyed by sweep and unit/aggregate ("", "configuration/median", ...).
class ConfigurationCache {
 public:
  using Key = std::pair<std::int64_t, std::string>;
  std::shared_ptr<const std::string> Find(const Key& key, std::int64_t done) {
    std::lock_guard lock(mu_);
    auto it = bodies_.find(key);
    return it != bodies_.end() && it->second.first == done ? it->second.second : nullptr;
  }
  void Put(const Key& key, std::int64_t done, std::shared_ptr<const std::string> body) {
    std::lock_guard lock(mu_);
    if (bodies_.size() >= 4 && !bodies_.count(key)) bodies_.erase(bodies_.begin());
    bodies_[key] = {done, std::move(body)};
  }

 private:
  std::mutex mu_;
  std::map<Key, std::pair<std::int64_t, std::shared_ptr<const std::string>>> bodies_;
};

// ?unit= and ?aggregate= as GetSweepResults takes them (same errors).
bool ParseUnit(const Request& q, AnalysisUnit& unit, Aggregate& aggregate, Response& res) {
  const std::string u = q.has_param("unit") ? q.get_param_value("unit") : "";
  const std::string a = q.has_param("aggregate") ? q.get_param_value("aggregate") : "";
  if (u != "" && u != "trial" && u != "configuration") {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "unit: must be trial or configuration, got '" + u + "'");
    return false;
  }
  if (a != "" && a != "median" && a != "mean") {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "aggregate: must be median or mean, got '" + a + "'");
    return false;
  }
  unit = u == "configuration" ? AnalysisUnit::kConfiguration : AnalysisUnit::kTrial;
  if (!a.empty() && unit != AnalysisUnit::kConfiguration) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "aggregate: only with unit configuration");
    return false;
  }
  aggregate = a == "mean" ? Aggregate::kMean : Aggregate::kMedian;
  return true;
}

// The sweep routes' handlers, over the shared state and the sweep
// service; one member per route. Shared by the table's routes, which
// hold it.
class SweepHandlers {
 public:
  explicit SweepHandlers(RestContext& c) : s_(c.state), sweeps_(c.sweeps) {}

  // The built-in specs, for the page's "start from a preset".
  void Presets(const Request&, Response& res) {
    Json list = Json::array();
    for (const std::string& name : PresetNames()) {
      const std::string text = PresetSpecJson(name).value_or("{}");
      Json p = {{"name", name}, {"spec", JsonOrNull(text)}};
      if (auto spec = s_.ValidateNewSpec(text); spec.ok()) {
        p["trials"] = SweepPlan(spec.value()).size();
      } else {
        p["error"] = spec.status().message();  // a map this server lacks
      }
      list.push_back(std::move(p));
    }
    SendJson(res, {{"presets", list}});
  }

  void List(const Request& q, Response& res) {
    v1::ListSweepsRequest req;
    std::int64_t size = 100;
    if (q.has_param("page_size") && !ParseInt(q.get_param_value("page_size"), "page_size", 1, 1000, size, res)) {
      return;
    }
    req.set_page_size(static_cast<int>(size));
    req.set_page_token(q.get_param_value("page_token"));
    v1::ListSweepsResponse resp;
    if (grpc::Status st = sweeps_.ListSweeps(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    Json list = Json::array();
    for (const v1::Sweep& sw : resp.sweeps()) list.push_back(SweepToJson(sw));
    SendJson(res, {{"sweeps", list}, {"next_page_token", resp.next_page_token()}});
  }

  // The body is the sweep spec itself (docs/SWEEPS.md), validated by the
  // same code as gRPC's CreateSweep; ?preset=NAME instead of a body.
  void Create(const Request& q, Response& res) {
    std::string text;
    bool is_preset = false;
    if (!SpecOfRequest(q, res, text, is_preset)) return;
    v1::CreateSweepRequest req;
    if (is_preset) {
      req.set_preset(text);
    } else {
      req.set_spec_json(text);
    }
    bool record = false;
    if (q.has_param("record_telemetry") &&
        !ParseBool(q.get_param_value("record_telemetry"), "record_telemetry", record, res)) {
      return;
    }
    req.set_record_telemetry(record);
    v1::CreateSweepResponse resp;
    if (grpc::Status st = sweeps_.CreateSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    res.set_header("Location", "/api/v1/sweeps/" + std::to_string(resp.sweep().id()));
    SendJson(res, {{"sweep", SweepToJson(resp.sweep())}}, 201);
  }

  // What a spec would queue, per (map, N), validated by create's own check
  // (ServerState::ValidateNewSpec); nothing is stored.
  void Expand(const Request& q, Response& res) {
    std::string text;
    bool is_preset = false;
    if (!SpecOfRequest(q, res, text, is_preset)) return;
    if (is_preset) {
      auto p = PresetSpecJson(text);
      if (!p) {
        return SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
                         "preset: unknown preset '" + text.substr(0, 64) + "' (known: demo, paper)");
      }
      text = *p;
    }
    auto spec = s_.ValidateNewSpec(text);
    if (!spec.ok()) return SendError(res, ToGrpc(spec.status()));
    const SweepPlan plan(spec.value());
    Json groups = Json::array();
    for (const SweepPlan::Block& b : plan.blocks()) {
      groups.push_back({{"map", b.map}, {"n", b.n}, {"trials", b.count}});
    }
    Json out = {{"name", spec->name}, {"total", plan.size()}, {"groups", groups}};
    if (!spec->variants.empty()) {
      Json variants = Json::array();
      for (std::size_t v = 0; v < spec->variants.size(); ++v) {
        variants.push_back({{"label", VariantLabel(spec->variants[v])}, {"trials", plan.VariantSize(v)}});
      }
      out["variants"] = variants;
    }
    SendJson(res, out);
  }

  void Get(const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    v1::GetSweepRequest req;
    req.set_id(id);
    v1::GetSweepResponse resp;
    if (grpc::Status st = sweeps_.GetSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    Json j = SweepToJson(resp.sweep());
    j["spec"] = JsonOrNull(resp.sweep().spec_json());
    SendJson(res, {{"sweep", j}});
  }

  void Cancel(const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    v1::CancelSweepRequest req;
    req.set_id(id);
    v1::CancelSweepResponse resp;
    if (grpc::Status st = sweeps_.CancelSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    SendJson(res, {{"sweep", SweepToJson(resp.sweep())}, {"done_before_cancel", resp.done_before_cancel()}});
  }

  void Results(const Request& q, Response& res) {
    std::int64_t id = 0, bootstrap = 0;
    std::uint64_t seed = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    if (q.has_param("bootstrap") &&
        !ParseInt(q.get_param_value("bootstrap"), "bootstrap", 0, INT32_MAX, bootstrap, res)) {
      return;
    }
    if (q.has_param("seed") && !ParseUint(q.get_param_value("seed"), "seed", seed, res)) return;
    v1::GetSweepResultsRequest req;
    req.set_id(id);
    req.set_bootstrap(static_cast<int>(bootstrap));
    req.set_seed(seed);
    // Checked, with errors naming the field (and --max-bootstrap), by
    // GetSweepResults.
    if (q.has_param("unit")) req.set_unit(q.get_param_value("unit"));
    if (q.has_param("aggregate")) req.set_aggregate(q.get_param_value("aggregate"));
    v1::GetSweepResultsResponse resp;
    if (grpc::Status st = sweeps_.GetSweepResults(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    // No report until a trial is done (GetSweepResults sends no text
    // then): null, never a discarded parse.
    SendJson(res, {{"trials", resp.trials()}, {"report", JsonOrNull(resp.report_json())}});
  }

  // Every configuration's medians, for the faint points of the Pareto plot.
  void Configurations(const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    AnalysisUnit unit = AnalysisUnit::kTrial;
    Aggregate aggregate = Aggregate::kMedian;
    if (!ParseUnit(q, unit, aggregate, res)) return;
    auto info = s_.store().GetSweep(id);
    if (!info.ok()) return SendSweepError(res, id, info.status());
    const ConfigurationCache::Key key{id, unit == AnalysisUnit::kTrial ? "" : std::string(AggregateName(aggregate))};
    auto body = configurations_.Find(key, info->done);
    if (!body) {
      auto rows = s_.store().Results(id);
      if (!rows.ok()) return SendSweepError(res, id, rows.status());
      Json list = Json::array();
      for (const ConfigurationPoint& p : ConfigurationPoints(rows.value(), unit, aggregate)) {
        list.push_back(ConfigurationToJson(p));
      }
      // Keyed by the count read before the rows: a result stored in
      // between only makes the next call compute again.
      body = std::make_shared<const std::string>(Dump({{"trials", rows->size()}, {"configurations", list}}));
      configurations_.Put(key, info->done, body);
      ReleaseFreedMemory();  // every stored row was read: server/memory_release.h
    }
    res.set_content(*body, kJsonType);
  }

  // The trial table, as `vigil export` writes it; streamed from the store.
  void Csv(const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    auto info = s_.store().GetSweep(id);
    if (!info.ok()) return SendSweepError(res, id, info.status());
    res.set_header("Content-Disposition", "attachment; filename=\"sweep-" + std::to_string(id) + ".csv\"");
    res.set_chunked_content_provider("text/csv", [this, id](std::size_t, http::DataSink& sink) {
      return WriteCsv(id, sink);
    });
  }

  // Progress as Server-Sent Events ("progress"), until the sweep finishes.
  void Events(const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    if (auto info = s_.store().GetSweep(id); !info.ok()) return SendSweepError(res, id, info.status());
    StreamEvents(s_, res, [this, id](const EventSender& send, const ClientGone& gone) {
      return FollowSweep(
          s_, id, [&](const v1::SweepProgress& p) { return send(Event("progress", ProgressToJson(p))); }, gone);
    });
  }

 private:
  // The CSV's header and lines to `sink`, 64 KiB at a time.
  bool WriteCsv(std::int64_t id, http::DataSink& sink) {
    const std::string header = TrialCsvHeader();
    bool ok = sink.write(header.data(), header.size());
    if (ok) {
      std::string chunk;
      Status st = s_.store().ForEachCsvLine(id, [&](const std::string& line) {
        chunk += line;
        if (chunk.size() >= (64 << 10)) {
          ok = sink.write(chunk.data(), chunk.size());
          chunk.clear();
        }
        return ok;
      });
      if (ok && !chunk.empty()) ok = sink.write(chunk.data(), chunk.size());
      if (!st.ok()) {
        // The 200 and part of the table are out already. Ending the stream
        // normally would hand the client a truncated CSV as if it were
        // whole; returning false aborts it (no last chunk: every HTTP
        // client reports an error).
        spdlog::error("REST export of sweep {}: {}; the response is aborted", id, st.message());
        return false;
      }
    }
    if (ok) sink.done();
    return ok;
  }

  ServerState& s_;
  SweepServiceImpl& sweeps_;
  ConfigurationCache configurations_;
};

}  // namespace

RouteTable SweepRoutes(RestContext& c) {
  auto h = std::make_shared<SweepHandlers>(c);
  return {
      {M::kGet, "/api/v1/presets", Handle(h, &SweepHandlers::Presets)},
      {M::kGet, "/api/v1/sweeps", Handle(h, &SweepHandlers::List)},
      {M::kPost, "/api/v1/sweeps", Handle(h, &SweepHandlers::Create)},
      {M::kPost, "/api/v1/sweeps:expand", Handle(h, &SweepHandlers::Expand)},
      {M::kGet, R"(/api/v1/sweeps/([^/:]+))", Handle(h, &SweepHandlers::Get)},
      {M::kPost, R"(/api/v1/sweeps/([^/:]+):cancel)", Handle(h, &SweepHandlers::Cancel)},
      {M::kPost, R"(/api/v1/sweeps/([^/:]+)/cancel)", Handle(h, &SweepHandlers::Cancel)},
      {M::kGet, R"(/api/v1/sweeps/([^/:]+)/results)", Handle(h, &SweepHandlers::Results)},
      {M::kGet, R"(/api/v1/sweeps/([^/:]+)/configurations)", Handle(h, &SweepHandlers::Configurations)},
      {M::kGet, R"(/api/v1/sweeps/([^/:]+)/results\.csv)", Handle(h, &SweepHandlers::Csv)},
      {M::kGet, R"(/api/v1/sweeps/([^/:]+)/events)", Handle(h, &SweepHandlers::Events)},
  };
}

}  // namespace vigil::server
