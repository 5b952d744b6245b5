#include "proto/trial_result_proto.h"

#include <utility>

namespace vigil {

void FillTrialResult(std::int64_t sweep_id, std::int64_t index, const TrialRow& row, std::string csv_line,
                     v1::TrialResult* out) {
  while (!csv_line.empty() && (csv_line.back() == '\n' || csv_line.back() == '\r')) csv_line.pop_back();
  out->set_sweep_id(sweep_id);
  out->set_index(index);
  out->set_csv_line(std::move(csv_line));
  out->set_map(row.map);
  out->set_n(row.n);
  out->set_k(row.k);
  out->set_algorithm(row.algorithm);
  out->set_comm_range(row.comm_range);
  out->set_pm(row.pm);
  out->set_source(row.source);
  out->set_repeat(row.repeat);
  out->set_seed(row.seed);
  out->set_map_sha256(row.map_sha256);
  out->set_idleness(row.idleness);
  out->set_ttf(static_cast<int>(row.ttf));
  out->set_found(row.found);
}

void FillTrialOutcome(std::int64_t sweep_id, std::int64_t index, const TrialResult& r, const std::string& map_sha256,
                      v1::TrialResult* out) {
  out->set_sweep_id(sweep_id);
  out->set_index(index);
  out->set_map_sha256(map_sha256);
  v1::TrialOutcomeValues* o = out->mutable_outcome();
  o->set_idleness(r.idleness);
  o->set_max_idleness(r.max_idleness);
  o->mutable_node_idleness()->Assign(r.node_idleness.begin(), r.node_idleness.end());
  o->set_onset(r.onset);
  o->set_found(r.found);
  o->set_found_step(r.found_step);
  o->set_ttf(r.ttf);
  o->set_found_by(r.found_by);
  o->set_search_steps(r.search_steps);
  o->set_visit_idleness(r.visit_idleness);
  o->set_visit_idleness_worst(r.visit_idleness_worst);
  o->set_visit_idleness_sd(r.visit_idleness_sd);
  o->set_visit_idleness_max(r.visit_idleness_max);
  o->set_interference(r.interference);
  o->set_role_switches(r.role_switches);
  o->mutable_robot_role_switches()->Assign(r.robot_role_switches.begin(), r.robot_role_switches.end());
  o->mutable_robot_search_steps()->Assign(r.robot_search_steps.begin(), r.robot_search_steps.end());
}

TrialResult OutcomeOf(const v1::TrialOutcomeValues& o) {
  TrialResult r;
  r.idleness = o.idleness();
  r.max_idleness = o.max_idleness();
  r.node_idleness.assign(o.node_idleness().begin(), o.node_idleness().end());
  r.onset = o.onset();
  r.found = o.found();
  r.found_step = o.found_step();
  r.ttf = o.ttf();
  r.found_by = o.found_by();
  r.search_steps = o.search_steps();
  r.visit_idleness = o.visit_idleness();
  r.visit_idleness_worst = o.visit_idleness_worst();
  r.visit_idleness_sd = o.visit_idleness_sd();
  r.visit_idleness_max = o.visit_idleness_max();
  r.interference = o.interference();
  r.role_switches = o.role_switches();
  r.robot_role_switches.assign(o.robot_role_switches().begin(), o.robot_role_switches().end());
  r.robot_search_steps.assign(o.robot_search_steps().begin(), o.robot_search_steps().end());
  return r;
}

}  // namespace vigil
