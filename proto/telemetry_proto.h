// A core telemetry frame as the API's message: the one conversion behind the
// frames a worker streams of a live trial and the frames vigild streams of a
// replayed one, so the two are the same message for the same step.
#pragma once

#include "core/telemetry.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil {

// Copies a core frame into a protocol frame (clears `out` first).
void ToProto(const StepFrame& frame, v1::TelemetryFrame& out);

}  // namespace vigil
