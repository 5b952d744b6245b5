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

}  // namespace vigil
