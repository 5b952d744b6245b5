// `vigil trial SWEEP INDEX`: one trial's state and outcome (GetTrial), or
// with --follow its live telemetry while it runs (WatchTrial), or with
// --replay vigild's re-run of a done trial, frame by frame, then its
// outcome beside the stored one (ReplayTrial). Frames print as NDJSON.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "client/cli_common.h"
#include "client/remote.h"
#include "proto/api_json.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {
namespace {

struct TrialOptions {
  Remote remote;
  std::string id;
  std::int64_t index = 0;
  bool follow = false;
  bool replay = false;
};

// Every frame, then {"match", "stored", "replayed"}; exit 1 unless they match.
int Replay(v1::TrialService::Stub& stub, const TrialOptions& o, std::int64_t id) {
  auto ctx = o.remote.Ctx(0);
  v1::ReplayTrialRequest req;
  req.set_sweep_id(id);
  req.set_index(o.index);
  auto reader = stub.ReplayTrial(ctx.get(), req);
  v1::ReplayEvent e;
  bool match = false, outcome = false;
  while (reader->Read(&e)) {
    if (e.has_frame()) {
      std::printf("%s\n", FrameToJson(e.frame()).dump().c_str());
    } else if (e.has_outcome()) {
      outcome = true;
      match = e.outcome().match();
      nlohmann::json j = {{"match", match},
                          {"stored", e.outcome().stored().csv_line()},
                          {"replayed", e.outcome().replayed().csv_line()}};
      std::printf("%s\n", j.dump().c_str());
    }
  }
  grpc::Status st = reader->Finish();
  if (!st.ok()) return RpcFail(st);
  if (outcome && !match) std::fprintf(stderr, "vigil: the replay's outcome differs from the stored one\n");
  return outcome && match ? kExitOk : kExitFailure;
}

// The live frames until the trial's last; exit 1 if there were none.
int Follow(v1::TrialService::Stub& stub, const TrialOptions& o, std::int64_t id) {
  auto ctx = o.remote.Ctx(0);
  v1::WatchTrialRequest req;
  req.set_sweep_id(id);
  req.set_index(o.index);
  auto reader = stub.WatchTrial(ctx.get(), req);
  v1::TelemetryFrame f;
  long long frames = 0;
  while (reader->Read(&f)) {
    std::printf("%s\n", FrameToJson(f).dump().c_str());
    std::fflush(stdout);
    ++frames;
  }
  grpc::Status st = reader->Finish();
  if (!st.ok()) return RpcFail(st);
  return frames > 0 ? kExitOk : kExitFailure;
}

int RunTrial(TrialOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::TrialService>(code);
  if (!stub) return code;
  if (o.replay) return Replay(*stub, o, id);
  if (o.follow) return Follow(*stub, o, id);
  v1::GetTrialRequest req;
  req.set_sweep_id(id);
  req.set_index(o.index);
  v1::GetTrialResponse resp;
  code = CallRemote(o.remote, 30, [&](grpc::ClientContext* ctx) { return stub->GetTrial(ctx, req, &resp); });
  if (code != kExitOk) return code;
  nlohmann::json j = {{"state", v1::TrialState_Name(resp.state())},
                      {"attempts", resp.attempts()},
                      {"params", nlohmann::json::parse(resp.params_json(), nullptr, false)}};
  if (!resp.last_error().empty()) j["last_error"] = resp.last_error();
  if (resp.has_result()) {
    j["idleness"] = resp.result().idleness();
    j["ttf"] = resp.result().ttf();
    j["found"] = resp.result().found();
  }
  std::printf("%s\n", j.dump(2).c_str());
  return kExitOk;
}

}  // namespace

void RegisterTrialCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<TrialOptions>();
  CLI::App* c = AddRemoteCommand(
      app, exit_code, "trial",
      "One trial's state and outcome; --follow streams its live telemetry, --replay re-runs a done one", o, RunTrial);
  AddSweepIdArgument(*c, o->id, "sweep");
  c->add_option("index", o->index, "Trial index in the sweep")->required();
  c->add_flag("--follow", o->follow, "Print telemetry frames (NDJSON) while the trial runs");
  c->add_flag("--replay", o->replay,
              "Have vigild re-run the done trial: every frame (NDJSON), then the outcome beside the stored one; "
              "exit 1 if they differ")
      ->excludes("--follow");
}

}  // namespace vigil::cli
