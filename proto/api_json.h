// The API's messages as JSON, one mapping for every place that shows them:
// the REST API, the CLI's --format json and its NDJSON telemetry. Plain
// numbers (not the proto3 JSON mapping's quoted int64s), lower-case state
// names, and null for a reading of -inf (nothing sensed), so that a browser,
// jq and pandas read them as they are.
#pragma once

#include <grpcpp/grpcpp.h>

#include <nlohmann/json.hpp>

#include "vigil/v1/vigil.pb.h"

namespace vigil {

// "INVALID_ARGUMENT", ...: the gRPC code's canonical name ("UNKNOWN" for a
// value outside the 17 codes), as REST errors, /metrics and logs show it.
const char* StatusCodeName(grpc::StatusCode code);

// "queued", "running", "done", "cancelled", "failed" ("unknown" otherwise).
const char* SweepStateName(v1::SweepState s);
// "queued", "leased", "done", "failed".
const char* TrialStateName(v1::TrialState s);

nlohmann::json SweepToJson(const v1::Sweep& s);  // without spec_json
nlohmann::json ProgressToJson(const v1::SweepProgress& p);
nlohmann::json TrialToJson(const v1::GetTrialResponse& t);
nlohmann::json FrameToJson(const v1::TelemetryFrame& f);
nlohmann::json MapToJson(const v1::MapInfo& m);
nlohmann::json WorkerToJson(const v1::WorkerInfo& w);  // REST /api/v1/workers and `vigil workers`

}  // namespace vigil
