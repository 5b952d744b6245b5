// A trial as the API's TrialResult: its row and CSV line, the one
// conversion behind the stored results vigild serves and those it replays,
// so the two agree field for field; and its outcome as numbers, the form in
// which a worker reports it.
#pragma once

#include <cstdint>
#include <string>

#include "core/trial.h"
#include "core/trial_table.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil {

// Fills every field of `out` from `row` (map_sha256 included) and
// `csv_line`, which is stored without its trailing newline.
void FillTrialResult(std::int64_t sweep_id, std::int64_t index, const TrialRow& row, std::string csv_line,
                     v1::TrialResult* out);

// A worker's report of trial `index` as numbers (TrialResult.outcome):
// sweep_id, index, map_sha256 and the outcome, nothing else.
void FillTrialOutcome(std::int64_t sweep_id, std::int64_t index, const TrialResult& r, const std::string& map_sha256,
                      v1::TrialResult* out);
// The outcome reported that way, as the core's TrialResult (no searchers).
TrialResult OutcomeOf(const v1::TrialOutcomeValues& o);

}  // namespace vigil
