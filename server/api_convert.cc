// One place for each conversion between the store's and core's types and
// the API's, so that gRPC and REST (which calls the services in-process)
// can never disagree on a code or a field.
#include "server/api_convert.h"

#include "core/params_json.h"

#include <nlohmann/json.hpp>
#include <string>

namespace vigil::server {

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
    case Status::Code::kResourceExhausted:
      return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, s.message());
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

}  // namespace vigil::server
