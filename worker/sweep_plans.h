// SweepPlans: the plans of the sweeps a worker runs, made here as vigild
// makes them, and a claim's ranges decoded by them. A claim names trials
// by index; their parameters come from the sweep's plan, so a claim of
// thousands of trials is a few ranges and, once per sweep, its spec.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/sweep_spec.h"
#include "vigil/v1/vigil.pb.h"
#include "worker/lease_book.h"

namespace vigil::worker {

// A sweep planned as vigild plans it, from a claim's SweepPlanSource: its
// stored spec parsed against the maps' source names vigild sent; an error
// names the sweep and says why (the spec does not parse here, or it plans
// another count of trials than vigild's `total`).
Result<std::shared_ptr<const SweepPlan>> PlanSweep(std::int64_t sweep_id, const v1::SweepPlanSource& source);

// SweepPlans keeps the plans of the latest sweeps (16, the oldest sweep id
// dropped first; a queued trial holds its own plan) and tells vigild which
// it has, so that a claim carries a sweep's spec only once. A range is
// decoded into trials only if its sweep is planned here, all its trials are
// in the plan and the plan gives its first trial the seed vigild gave it;
// otherwise this worker's plan disagrees with vigild's (a vigil of another
// version), and the range's trials are to be given back as the worker's
// own error, with the reason.
//
// Not thread-safe: the worker calls Decode with its mutex held. Parse needs
// no lock (it is the costly part: specs are parsed there).
class SweepPlans {
 public:
  using Fresh = std::map<std::int64_t, Result<std::shared_ptr<const SweepPlan>>>;
  struct Decoded {
    std::vector<QueuedTrial> trials;  // in the claim's order
    std::vector<Lease> unplannable;   // to give back, for `why`
    std::string why;
  };

  // The plans a claim's answer carries, planned here.
  static Fresh Parse(const v1::ClaimTrialsResponse& resp);
  // Keeps the fresh plans and decodes the claim's ranges.
  Decoded Decode(const v1::ClaimTrialsResponse& resp, const Fresh& fresh);
  // The sweeps planned here, for the next claim's planned_sweeps.
  std::vector<std::int64_t> planned() const;

 private:
  std::map<std::int64_t, std::shared_ptr<const SweepPlan>> plans_;
};

}  // namespace vigil::worker
