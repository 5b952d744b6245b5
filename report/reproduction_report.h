// BuildReproduction: the reproduction report of `vigil report` — one
// self-contained HTML page (inline SVG figures, inline CSS, no script, no
// network) that sets every number the paper states in section 3 beside
// vigil's value under each unit of analysis, and a JSON twin of its table.
//
// The report runs Analyze (core/analysis.h) itself, once per unit (trial;
// configuration by median; configuration by mean), so its numbers are
// exactly those `vigil analyze` prints for the same table and options. Its
// figures are the paper's: the Pareto plot per PM with the front and the
// knee, PSO's success rate by communication range, and the trade-off by k;
// and a section on where the idleness maxima (which set the min-max
// normalisation) come from. It is a pure function of its inputs: the same
// rows and options give the same bytes.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "core/analysis.h"
#include "core/trial_table.h"
#include "report/paper_claims.h"

namespace vigil {

struct ReproductionOptions {
  int bootstrap = 10000;  // as the paper; 0 leaves the bootstrap rates n/a
  std::uint64_t seed = 1;
  int threads = 0;
  std::string source;  // what the rows are, for the page's header ("paper.csv", "sweep 3 on HOST")
};

struct Reproduction {
  std::string html;  // the page
  std::string json;  // {"units": [...], "knees": {...}, "claims": [...]} — the table for programs
  int agrees = 0, differs = 0, not_available = 0;  // over every (claim, unit)
};

// Needs at least one row.
Reproduction BuildReproduction(std::span<const TrialRow> rows, const PaperNumbers& paper,
                               const ReproductionOptions& options);

}  // namespace vigil
