// The conversions between vigil's own types and the API's messages that
// the server's services share: a Status as a grpc::Status of the same
// meaning (docs/API.md lists the codes), a stored sweep as the API's
// Sweep, and a trial's parameters as the JSON the API carries. Pure
// functions.
#pragma once

#include <grpcpp/grpcpp.h>

#include <string>

#include "core/status.h"
#include "core/trial_params.h"
#include "db/experiment_store.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil::server {

// Status -> grpc::Status with the same meaning.
grpc::Status ToGrpc(const Status& s);
// SweepInfo -> the API's Sweep.
void ToProto(const SweepInfo& s, v1::Sweep* out);
// Every parameter of a trial as a JSON object of name -> text, plus the
// trial's "repeat" within its sweep when repeat >= 0.
std::string ParamsJson(const TrialParams& p, int repeat = -1);

}  // namespace vigil::server
