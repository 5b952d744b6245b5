#include "worker/telemetry_stream.h"

namespace vigil::worker {

TelemetryStream::TelemetryStream(v1::WorkerService::StubInterface& stub, std::int64_t sweep_id, std::int64_t index,
                                 std::chrono::milliseconds timeout, const std::string& token) {
  ctx_.set_deadline(std::chrono::system_clock::now() + timeout);
  if (!token.empty()) ctx_.AddMetadata("authorization", "Bearer " + token);
  writer_ = stub.SendTelemetry(&ctx_, &response_);
  pending_.set_sweep_id(sweep_id);
  pending_.set_index(index);
}

TelemetryStream::~TelemetryStream() { Finish(); }

bool TelemetryStream::Write(bool last) {
  if (broken_) return false;
  pending_.set_last(last);
  // The last frame also half-closes the stream (WriteLast, which returns
  // nothing in this gRPC).
  const bool ok = writer_->Write(pending_, last ? grpc::WriteOptions().set_last_message() : grpc::WriteOptions());
  if (ok) {
    ++sent_;
  } else {
    broken_ = true;  // the stream is gone; Finish() will say why
  }
  return ok;
}

void TelemetryStream::OnStep(const StepFrame& frame) {
  if (broken_) return;
  if (has_pending_ && !Write(false)) return;
  const std::int64_t sweep_id = pending_.sweep_id(), index = pending_.index();
  ToProto(frame, pending_);
  pending_.set_sweep_id(sweep_id);
  pending_.set_index(index);
  has_pending_ = true;
}

grpc::Status TelemetryStream::Finish() {
  if (finished_) return status_;
  finished_ = true;
  // With no frame at all (the trial failed before its first step) the last
  // frame carries only the trial's identity.
  // A failed write means the call is over; Finish() then returns at once
  // with the server's (or the transport's) status.
  Write(true);
  status_ = writer_->Finish();
  return status_;
}

LateTelemetry::LateTelemetry(v1::WorkerService::StubInterface& stub, std::int64_t sweep_id, std::int64_t index,
                             std::chrono::milliseconds timeout, std::string token,
                             std::shared_ptr<const std::atomic<bool>> watched, int first_step)
    : first_step_(first_step),
      stub_(stub),
      sweep_id_(sweep_id),
      index_(index),
      timeout_(timeout),
      token_(std::move(token)),
      watched_(std::move(watched)) {}

void LateTelemetry::OnStep(const StepFrame& frame) {
  if (frame.step < first_step_) return;  // before the watcher joined
  if (!stream_) stream_.emplace(stub_, sweep_id_, index_, timeout_, token_);
  stream_->OnStep(frame);
}

grpc::Status LateTelemetry::Finish() { return stream_ ? stream_->Finish() : grpc::Status::OK; }

}  // namespace vigil::worker
