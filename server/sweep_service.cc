// SweepService: experiments as a whole.
#include <spdlog/spdlog.h>

#include <thread>

#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "server/services.h"

namespace vigil::server {
namespace {

// A stored CSV line as the API's TrialResult.
bool FillResult(std::int64_t sweep_id, const std::string& line, v1::TrialResult* r) {
  const std::vector<std::string> f = SplitCsvRecord(line);
  if (f.size() < 13) return false;
  r->set_sweep_id(sweep_id);
  r->set_index(std::stoll(f[12]));  // the "index" column follows the twelve analysis columns
  std::string l = line;
  while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
  r->set_csv_line(l);
  r->set_map(f[0]);
  r->set_n(std::stoi(f[1]));
  r->set_k(std::stoi(f[2]));
  r->set_algorithm(f[3]);
  r->set_comm_range(f[4]);
  r->set_pm(f[5] == "true");
  r->set_source(f[6]);
  r->set_repeat(std::stoi(f[7]));
  r->set_seed(std::stoull(f[8]));
  r->set_idleness(std::stod(f[9]));
  r->set_ttf(std::stoi(f[10]));
  r->set_found(f[11] == "true");
  return true;
}

bool Finished(const SweepInfo& s) {
  return s.state == SweepState::kDone || s.state == SweepState::kCancelled || s.state == SweepState::kFailed;
}

}  // namespace

grpc::Status SweepServiceImpl::CreateSweep(grpc::ServerContext* ctx, const v1::CreateSweepRequest* req,
                                           v1::CreateSweepResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  std::string text;
  if (req->has_preset() || req->spec_case() == v1::CreateSweepRequest::kPreset) {
    auto p = PresetSpecJson(req->preset());
    if (!p) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "preset: unknown preset '" + req->preset().substr(0, 64) + "' (known: demo, paper)");
    }
    text = *p;
  } else if (req->spec_case() == v1::CreateSweepRequest::kSpecJson) {
    text = req->spec_json();
  } else {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "spec: give spec_json or preset");
  }
  auto spec = s_.ValidateSpec(text);
  if (!spec.ok()) return ToGrpc(spec.status());
  const SweepPlan plan(spec.value());
  auto id = s_.store().CreateSweep(spec->name, text, static_cast<std::int64_t>(plan.size()), req->record_telemetry(),
                                   ServerState::NowMs());
  if (!id.ok()) return ToGrpc(id.status());
  spdlog::info("sweep {} '{}' accepted: {} trials", id.value(), spec->name, plan.size());
  auto info = s_.store().GetSweep(id.value());
  if (!info.ok()) return ToGrpc(info.status());
  ToProto(info.value(), resp->mutable_sweep());
  return grpc::Status::OK;
}

grpc::Status SweepServiceImpl::GetSweep(grpc::ServerContext* ctx, const v1::GetSweepRequest* req,
                                        v1::GetSweepResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  auto info = s_.store().GetSweep(req->id());
  if (!info.ok()) return ToGrpc(info.status());
  ToProto(info.value(), resp->mutable_sweep());
  resp->set_csv_header(TrialCsvHeader());
  return grpc::Status::OK;
}

grpc::Status SweepServiceImpl::ListSweeps(grpc::ServerContext* ctx, const v1::ListSweepsRequest* req,
                                          v1::ListSweepsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  auto all = s_.store().ListSweeps();
  if (!all.ok()) return ToGrpc(all.status());
  const int page = req->page_size() > 0 ? std::min(req->page_size(), 1000) : 100;
  std::int64_t before = INT64_MAX;  // newest first; the token is the last id sent
  if (!req->page_token().empty()) {
    try {
      before = std::stoll(req->page_token());
    } catch (const std::exception&) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "page_token: not a token this server issued");
    }
  }
  int sent = 0;
  for (auto it = all->rbegin(); it != all->rend(); ++it) {
    if (it->id >= before) continue;
    if (sent == page) {
      resp->set_next_page_token(std::to_string(resp->sweeps(sent - 1).id()));
      break;
    }
    ToProto(*it, resp->add_sweeps());
    ++sent;
  }
  return grpc::Status::OK;
}

grpc::Status SweepServiceImpl::CancelSweep(grpc::ServerContext* ctx, const v1::CancelSweepRequest* req,
                                           v1::CancelSweepResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  auto done = s_.store().Cancel(req->id(), ServerState::NowMs());
  if (!done.ok()) return ToGrpc(done.status());
  auto info = s_.store().GetSweep(req->id());
  if (!info.ok()) return ToGrpc(info.status());
  spdlog::info("sweep {} cancelled with {} of {} trials done", req->id(), done.value(), info->total);
  ToProto(info.value(), resp->mutable_sweep());
  resp->set_done_before_cancel(done.value());
  return grpc::Status::OK;
}

grpc::Status FollowSweep(ServerState& s, std::int64_t id, const std::function<bool(const v1::SweepProgress&)>& write) {
  std::int64_t last_done = -1, last_failed = -1;
  int last_state = -1;
  for (int quiet = 0;; ++quiet) {
    auto info = s.store().GetSweep(id);
    if (!info.ok()) return ToGrpc(info.status());
    const double rate = s.Rate(info.value());
    if (info->done != last_done || info->failed != last_failed || static_cast<int>(info->state) != last_state ||
        quiet >= 8) {
      v1::SweepProgress p;
      ToProto(info.value(), p.mutable_sweep());
      p.set_trials_per_second(rate);
      const std::int64_t left = info->total - info->done - info->failed;
      p.set_eta_seconds(rate > 0 ? left / rate : -1);
      if (!write(p)) return grpc::Status::OK;  // the client went away
      last_done = info->done;
      last_failed = info->failed;
      last_state = static_cast<int>(info->state);
      quiet = 0;
    }
    if (Finished(info.value())) return grpc::Status::OK;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
}

grpc::Status SweepServiceImpl::WatchSweep(grpc::ServerContext* ctx, const v1::WatchSweepRequest* req,
                                          grpc::ServerWriter<v1::SweepProgress>* out) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  return FollowSweep(s_, req->id(), [&](const v1::SweepProgress& p) { return !ctx->IsCancelled() && out->Write(p); });
}

grpc::Status SweepServiceImpl::GetSweepResults(grpc::ServerContext* ctx, const v1::GetSweepResultsRequest* req,
                                               v1::GetSweepResultsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (req->bootstrap() < 0 || req->bootstrap() > 1000000) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "bootstrap: must be between 0 and 1000000");
  }
  const int bootstrap = req->bootstrap() > 0 ? req->bootstrap() : s_.options().default_bootstrap;
  const std::uint64_t seed = req->seed() > 0 ? req->seed() : 1;
  auto r = s_.Results(req->id(), bootstrap, seed);
  if (!r.ok()) return ToGrpc(r.status());
  resp->set_trials(r->trials);
  resp->set_report_json(r->json);
  resp->set_report_table(r->table);
  return grpc::Status::OK;
}

grpc::Status SweepServiceImpl::StreamTrialResults(grpc::ServerContext* ctx, const v1::StreamTrialResultsRequest* req,
                                                  grpc::ServerWriter<v1::TrialResult>* out) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  auto info = s_.store().GetSweep(req->sweep_id());
  if (!info.ok()) return ToGrpc(info.status());
  // Each result once: stored ones in index order, then (follow) new ones as
  // they are stored, whatever their index.
  std::vector<char> sent(static_cast<std::size_t>(std::max<std::int64_t>(info->total, 0)), 0);
  for (;;) {
    bool client_gone = false;
    Status s = s_.store().ForEachCsvLine(req->sweep_id(), [&](const std::string& line) {
      v1::TrialResult r;
      if (!FillResult(req->sweep_id(), line, &r) || r.index() < 0 ||
          r.index() >= static_cast<std::int64_t>(sent.size()) || sent[r.index()]) {
        return true;
      }
      if (!out->Write(r)) {
        client_gone = true;
        return false;
      }
      sent[r.index()] = 1;
      return !ctx->IsCancelled();
    });
    if (!s.ok()) return ToGrpc(s);
    if (client_gone || !req->follow() || ctx->IsCancelled()) return grpc::Status::OK;
    auto now = s_.store().GetSweep(req->sweep_id());
    if (!now.ok()) return ToGrpc(now.status());
    if (Finished(now.value())) return grpc::Status::OK;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

}  // namespace vigil::server
