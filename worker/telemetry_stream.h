// TelemetryStream: a TelemetrySink that sends a running trial's frames to
// vigild over one WorkerService.SendTelemetry client stream.
//
// The stream opens when the object is made and is finished by Finish(),
// which sends the trial's last frame with last = true. Each frame is held
// back until the next one arrives, so the final frame can be marked without
// knowing the trial's length in advance.
//
// Telemetry is best effort: when the stream breaks (the server went away),
// later frames are dropped and the trial carries on; Finish() reports what
// happened. Writes block while gRPC's flow control says the server is behind,
// so a watched trial runs at the speed its watcher can take. Not
// thread-safe: one trial, one thread.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/telemetry.h"
#include "proto/telemetry_proto.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::worker {

class TelemetryStream : public TelemetrySink {
 public:
  // `timeout` bounds the whole stream, the trial included; `token`, when
  // not empty, is sent as the bearer token.
  TelemetryStream(v1::WorkerService::StubInterface& stub, std::int64_t sweep_id, std::int64_t index,
                  std::chrono::milliseconds timeout, const std::string& token = "");
  ~TelemetryStream() override;  // Finish()es if nobody did
  TelemetryStream(const TelemetryStream&) = delete;
  TelemetryStream& operator=(const TelemetryStream&) = delete;

  void OnStep(const StepFrame& frame) override;

  // Sends the held-back frame with last = true (a bare last frame if the
  // trial produced none), closes the stream and returns its status.
  // Idempotent: later calls return the first result.
  grpc::Status Finish();

  std::int64_t frames_sent() const { return sent_; }

 private:
  bool Write(bool last);

  grpc::ClientContext ctx_;
  v1::SendTelemetryResponse response_;
  std::unique_ptr<grpc::ClientWriterInterface<v1::TelemetryFrame>> writer_;
  v1::TelemetryFrame pending_;  // the latest frame, not yet sent
  bool has_pending_ = false;
  bool broken_ = false;  // a write failed; drop the rest
  bool finished_ = false;
  grpc::Status status_;
  std::int64_t sent_ = 0;
};

// LateTelemetry: the sink of a trial a worker runs for someone who may
// watch it. It is inactive — the trial fills no frames, one flag read per
// step — until `watched` turns true, and from then on streams every frame
// from `first_step` on through a TelemetryStream it opens on first use (a
// trial run again for a watcher who joined at step first_step: worker.cc).
class LateTelemetry : public TelemetrySink {
 public:
  LateTelemetry(v1::WorkerService::StubInterface& stub, std::int64_t sweep_id, std::int64_t index,
                std::chrono::milliseconds timeout, std::string token,
                std::shared_ptr<const std::atomic<bool>> watched, int first_step = 1);

  bool active() const override { return stream_.has_value() || watched_->load(std::memory_order_relaxed); }
  void OnStep(const StepFrame& frame) override;

  bool opened() const { return stream_.has_value(); }
  // The stream's Finish(); OK when no stream was opened.
  grpc::Status Finish();

 private:
  int first_step_;
  v1::WorkerService::StubInterface& stub_;
  std::int64_t sweep_id_, index_;
  std::chrono::milliseconds timeout_;
  std::string token_;
  std::shared_ptr<const std::atomic<bool>> watched_;
  std::optional<TelemetryStream> stream_;
};

}  // namespace vigil::worker
