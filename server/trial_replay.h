// ReplayTrial: a finished trial run again inside vigild, from its stored
// parameters and seed, with every step's frame streamed to the caller.
//
// A trial is a pure function of its parameters and seed, so the re-run must
// reproduce the stored outcome bit for bit: the replay compares the trial
// table line it produces with the stored one, byte for byte, and reports a
// difference as a mismatch (never hides it). That is what lets the page show
// any of a sweep's trials step by step without vigil ever storing telemetry.
//
// A replay takes a core for as long as the trial runs (milliseconds to
// minutes for a long trial) plus the time its caller takes to read the
// frames, and no longer than its caller stays: at most ServerState's
// replay slots run at once and a caller beyond them gets RESOURCE_EXHAUSTED.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <functional>

#include "server/server_state.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil::server {

// The steps whose frames a replay sends: from..to, both counted from 1;
// to = 0 means the trial's last step.
struct ReplayRange {
  int from = 1;
  int to = 0;
};

// `frame` gets each step's frame in `range`; false once the caller has gone,
// and `gone` (optional, asked every few steps) says whether it has. A
// caller that goes stops the trial before its next step, and the replay
// ends with CANCELLED (logged, and counted on /metrics). A range that reaches the last step runs the whole
// trial, and on OK `outcome` holds the comparison and `*whole` is true. One
// that ends earlier stops the trial after its last frame: there is no
// outcome and `*whole` is false (a page asks for the first frames alone so
// that it can draw them before the rest arrives). `steps` (optional) gets
// the trial's length.
grpc::Status ReplayTrial(ServerState& s, std::int64_t sweep_id, std::int64_t index,
                         const std::function<bool(const v1::TelemetryFrame&)>& frame, v1::ReplayOutcome* outcome,
                         ReplayRange range = {}, bool* whole = nullptr, int* steps = nullptr,
                         const std::function<bool()>& gone = {});

}  // namespace vigil::server
