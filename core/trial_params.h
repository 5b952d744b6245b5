// TrialParams: everything that defines one trial. A trial is a pure function
// of these values (and of the map bundle they name): same parameters, same
// seed, the same outcome and telemetry bit for bit.
//
// Every model constant is here with the paper's value as its default; where
// the paper gives none, the default is vigil's choice, explained in
// docs/MODEL.md. Field names are the CSV column names and, with '_' as '-',
// the `vigil sim` flag names.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/signal_map.h"
#include "core/status.h"

namespace vigil {

struct TrialParams {
  static constexpr double kGlobal = std::numeric_limits<double>::infinity();

  // --- the experiment's factors (paper Table 1) ---
  std::string map = "cumberland";
  std::string source;      // empty: the map's first source
  int n = 12;              // team size
  int k = 6;               // searchers among them
  std::string algorithm = "pso";  // a registered search algorithm: pso, ecoli, hcpso
  double comm_range = 4.0;        // metres; kGlobal for unlimited
  bool pm = true;                 // patrollers can measure the signal
  std::uint64_t seed = 1;
  int steps = 2000;               // 1 s each

  // --- patrol: SEBS (Portugal & Rocha 2013; patrolling_sim's defaults) ---
  std::string patrol = "sebs";    // a registered patrol strategy
  double g1 = 0.1;
  double g2 = 100.0;
  double edge_min = 1.0;          // in the graph file's cost units (pixels)
  bool sebs_global = true;        // arrival/intention messages reach everyone
  // HCR and HPCC: the weight of the distance term against the idleness term
  // (both normalised to [0, 1]; patrolling_sim weighs them 1 : 1).
  double hcr_distance_weight = 1.0;
  double hpcc_distance_weight = 1.0;

  // --- search: PSO (Charged PSO, Blackwell & Bentley 2002) ---
  double c1 = 1.0;                // cognitive (paper)
  double c2 = 2.5;                // social (paper)
  double inertia = 0.7;           // choice
  double repulsion_strength = 1.0;  // m per update at zero distance (choice)
  double repulsion_radius = 2.0;    // m (choice)
  double repulsion_cutoff = -30.0;  // dBm: no repulsion once the robot has sensed this much
  double max_velocity = 2.0;        // m per update (choice: one update's travel)
  double pso_min_attraction = 0.01; // m per update: a weaker pull counts as none (stand-still rule)
  int pso_period = 5;               // steps between goal updates (choice)
  // When a robot stands still instead of following repulsion (docs/MODEL.md):
  // "alone" (choice): only when the swarm exerts no pull (|v| < pso_min_attraction);
  // "outweighs": whenever repulsion is stronger than the pull; "never": repulsion always adds.
  std::string stand_still = "alone";

  // --- search: E. coli chemotaxis ---
  double ecoli_step = 2.0;        // m ahead per run (choice)
  int ecoli_period = 5;           // steps between tumbles (choice)
  // ECOLI's first heading: "estimate" (choice): towards the estimate that
  // started the search (else the PSO velocity, else random); "random": uniformly random.
  std::string ecoli_first_heading = "estimate";

  // --- return ---
  // The node a searcher returns to once the source is found: "straight"
  // (choice): nearest in straight-line distance; "path": nearest by grid path length.
  std::string return_target = "straight";

  // --- sensing, signal and time ---
  double sensing_floor = -90.0;   // dBm: nothing weaker is sensed
  double found_threshold = -20.0; // dBm: paper (about 1 m in free space)
  double visit_radius = 0.5;      // m: a node is visited within this distance
  int onset_min = 400;            // anomaly onset, uniform integer step in
  int onset_max = 600;            //   [onset_min, onset_max] (paper)
  int idleness_from = 250;        // idleness is averaged over steps idleness_from..steps
  double speed = 0.4;             // m per step (paper)
  double tx_power = 20.0;         // dBm (paper)
  double frequency = 2.4e9;       // Hz (paper)
  double wall_loss = 4.0;         // dB per occupied cell (paper)

  // --- measurement only (no effect on the trial) ---
  // Two robots this close count as interfering (patrolling_sim's
  // INTERFERENCE_DISTANCE is 2): metres, in [0, 1000]; 0, the default,
  // measures no interference (it costs a fifth of a patrol trial).
  double interference_distance = 0.0;

  // --- roles (docs/ADAPTIVE.md): k is the initial split ---
  // A registered role policy: "static" (roles fixed for the trial), or one
  // that moves robots between patrol and search on what each can know.
  std::string roles = "static";
  // give-up: a searching robot whose known estimate has not improved for
  // this many steps goes back to patrol, and searches again once it knows a
  // better estimate than the one it gave up on.
  int give_up_after = 300;
  // recruit: a patroller that knows an estimate of at least recruit_rssi
  // (sensed, with pm, or heard) starts searching, while it hears fewer than
  // recruit_cap searching robots.
  double recruit_rssi = -50.0;
  int recruit_cap = 4;
  // threshold, threshold-learn (response thresholds, Bonabeau et al. 1996):
  // every role_period steps a robot takes the other task with probability
  // T(s_other) (1 - T(s_own)), T_theta(s) = s^2 / (s^2 + theta^2), where the
  // search stimulus is its known estimate's dB above stimulus_rssi_from and
  // the patrol stimulus its believed mean idleness's steps above
  // stimulus_idleness_from.
  double threshold_signal = 30.0;      // theta of search, dB
  double threshold_idleness = 300.0;   // theta of patrol, steps
  double stimulus_rssi_from = -90.0;   // dBm
  double stimulus_idleness_from = 0.0; // steps
  // threshold-learn (Theraulaz et al. 1998): at each decision the theta of
  // the task a robot does shrinks by this fraction and the other's grows by
  // it, within [theta / 10, 10 theta] of the starting values.
  double threshold_learning = 0.1;
  int role_period = 10;                // steps between threshold decisions

  SignalParams signal() const {
    SignalParams s;
    s.tx_power_dbm = tx_power;
    s.frequency_hz = frequency;
    s.wall_loss_db = wall_loss;
    return s;
  }
  bool global_comm() const { return comm_range == kGlobal; }

  // Checks every field on its own and against the others (not against a
  // map); the message names the field: "k: 13 exceeds n = 12".
  Status Validate() const;
  // Only the checks of each field on its own (ranges, known names): the
  // rules between fields are TrialParamRules(). Validate() is this, then
  // the rules in order.
  Status ValidateEach() const;
};

// A rule between two numeric parameters: `lower` must not exceed `upper`
// (or stay below it, where the rule says so). Every rule that relates
// fields is one of these, and each is monotone: it fails for some pair of
// values iff it fails for the largest `lower` with the smallest `upper`.
// That is what lets a sweep check a grid of any size against them without
// enumerating it (core/sweep_spec.cc). A new rule between fields must be
// of this form, or the sweep check must learn it.
struct ParamRule {
  const char* lower;
  const char* upper;
  Status (*check)(const TrialParams&);  // Validate's message when it fails
};
const std::vector<ParamRule>& TrialParamRules();

// The parameters by name, for everything that reads or writes them as text
// (command-line flags, JSON files, CSV columns): one table, so a new
// parameter appears everywhere at once.
struct ParamInfo {
  const char* name;  // field name = CSV column; the flag is --name with '_' as '-'
  const char* help;
};
const std::vector<ParamInfo>& TrialParamInfo();

// Parameters added after the trial CSV layout and the sweep seed scheme were
// fixed (stand_still, ecoli_first_heading, return_target, and the patrol
// strategies' own: hcr_distance_weight, hpcc_distance_weight, and the role
// policies': roles, give_up_after, ... role_period): they are not
// columns of the trial table (so every stored and committed CSV line keeps
// its bytes, and lines stored without these parameters fit the header), and
// they enter a trial's seed only when they differ from their default.
bool IsLateTrialParam(std::string_view name);

// Sets one parameter from text ("4", "global", "true", "0x2a" is refused);
// the error names the parameter. Range checks are Validate()'s.
Status SetTrialParam(TrialParams& p, std::string_view name, std::string_view value);
// The parameter as text, the form SetTrialParam reads back exactly
// (doubles with 17 significant digits where needed, "global", "true").
std::string FormatTrialParam(const TrialParams& p, std::string_view name);

}  // namespace vigil
