#include "server/trial_replay.h"

#include <spdlog/spdlog.h>

#include "core/trial.h"
#include "core/trial_table.h"
#include "proto/telemetry_proto.h"

namespace vigil::server {
namespace {

// Sends each step's frame until the caller goes; after that the trial runs
// on without frames (it must finish for the outcome, and takes milliseconds).
class FrameSender : public TelemetrySink {
 public:
  FrameSender(std::int64_t sweep_id, std::int64_t index, const std::function<bool(const v1::TelemetryFrame&)>& send)
      : send_(send) {
    frame_.set_sweep_id(sweep_id);
    frame_.set_index(index);
  }
  bool active() const override { return !gone_; }
  void OnStep(const StepFrame& f) override {
    const std::int64_t sweep = frame_.sweep_id(), index = frame_.index();
    ToProto(f, frame_);
    frame_.set_sweep_id(sweep);
    frame_.set_index(index);
    frame_.set_last(f.step == last_step_);
    if (!send_(frame_)) gone_ = true;
  }
  void set_last_step(int step) { last_step_ = step; }
  bool gone() const { return gone_; }

 private:
  const std::function<bool(const v1::TelemetryFrame&)>& send_;
  v1::TelemetryFrame frame_;
  int last_step_ = -1;
  bool gone_ = false;
};

std::string WithoutNewline(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace

void FillTrialResult(std::int64_t sweep_id, std::int64_t index, const TrialRow& row, const std::string& csv_line,
                     v1::TrialResult* r) {
  r->set_sweep_id(sweep_id);
  r->set_index(index);
  r->set_csv_line(WithoutNewline(csv_line));
  r->set_map(row.map);
  r->set_n(row.n);
  r->set_k(row.k);
  r->set_algorithm(row.algorithm);
  r->set_comm_range(row.comm_range);
  r->set_pm(row.pm);
  r->set_source(row.source);
  r->set_repeat(row.repeat);
  r->set_seed(row.seed);
  r->set_map_sha256(row.map_sha256);
  r->set_idleness(row.idleness);
  r->set_ttf(static_cast<int>(row.ttf));
  r->set_found(row.found);
}

grpc::Status ReplayTrial(ServerState& s, std::int64_t sweep_id, std::int64_t index,
                         const std::function<bool(const v1::TelemetryFrame&)>& frame, v1::ReplayOutcome* outcome) {
  auto plan = s.Plan(sweep_id);
  if (!plan.ok()) return ToGrpc(plan.status());
  if (index < 0 || static_cast<std::uint64_t>(index) >= plan.value()->size()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "index: sweep " + std::to_string(sweep_id) + " has trials 0.." +
                                                         std::to_string(plan.value()->size() - 1));
  }
  auto stored = s.store().GetTrial(sweep_id, index);
  if (!stored.ok()) return ToGrpc(stored.status());
  if (stored->state != TrialPhase::kDone || !stored->row) {
    static const char* kWords[] = {"queued", "running", "done", "failed"};
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        "index: trial " + std::to_string(index) + " is " + kWords[static_cast<int>(stored->state)] +
                            "; only a done trial can be replayed (follow a running one live)");
  }
  const SweepTrial trial = plan.value()->Trial(static_cast<std::uint64_t>(index));
  auto world = s.worlds().Get(trial.params);
  if (!world.ok()) return ToGrpc(world.status());

  ServerState::ReplaySlot slot(s);
  if (!slot.held()) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        "replay: " + std::to_string(ServerState::kReplaySlots) +
                            " replays are running already; try again in a moment");
  }
  FrameSender sender(sweep_id, index, frame);
  sender.set_last_step(trial.params.steps);
  const Result<TrialResult> r = RunTrial(*world.value(), trial.params, &sender);
  if (!r.ok()) return ToGrpc(r.status());
  const std::string line = TrialCsvLine(static_cast<std::uint64_t>(index), trial.params, trial.repeat, r.value(),
                                        world.value()->bundle().sha256());
  TrialRow row = MakeTrialRow(trial.params, trial.repeat, r.value());
  row.map_sha256 = world.value()->bundle().sha256();
  FillTrialResult(sweep_id, index, *stored->row, stored->csv_line, outcome->mutable_stored());
  FillTrialResult(sweep_id, index, row, line, outcome->mutable_replayed());
  outcome->set_match(WithoutNewline(line) == WithoutNewline(stored->csv_line));
  if (!outcome->match()) {
    spdlog::error("replay of sweep {} trial {} differs from its stored result: stored '{}', replayed '{}'",
                  sweep_id, index, WithoutNewline(stored->csv_line).substr(0, 300), WithoutNewline(line).substr(0, 300));
  }
  return grpc::Status::OK;
}

}  // namespace vigil::server
