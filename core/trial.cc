// The trial loop. Robots are plain structs in one vector (no heap storage of
// their own: SEBS beliefs are rows of the trial's tables, search paths live
// in per-robot buffers of the trial), and each phase of a step is a loop
// over them (see trial.h for the phase order). Everything that does not
// change during a trial (routes, signal, visit cells) is in the TrialWorld;
// everything here is the trial's own state.
//
// Most steps of most robots are patrol moves along precomputed routes, so
// the per-step work is kept to what can change the outcome: a
// robot on a route replays positions (and visits) the world walked once,
// nothing is exchanged while no robot knows anything worth sending, once
// nothing can change, or (without telemetry) once no searcher is left to
// read it, a reading is skipped where the route's signal cannot tell the
// robot anything, SEBS's beliefs are filled at the neighbours only, and
// true idleness is integrated per node between visits instead of summed
// per node per step. Each of these leaves every value an outcome or the
// telemetry reads as the plain per-step loop computed it, bit for bit (a
// skipped value is one nothing reads); tests/trial_golden_test.cc holds
// outcomes and telemetry to that.
#include "core/trial.h"
#include "core/thread_planner.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>

#include "core/goal_rule.h"
#include "core/grid_line.h"
#include "core/path_walk.h"
#include "core/path_planner.h"
#include "core/patrol_strategy.h"
#include "core/random.h"
#include "core/role_policy.h"
#include "core/search_algorithm.h"

namespace vigil {

const char* RoleName(Role r) { return r == Role::kSearcher ? "searcher" : "patroller"; }
const char* ModeName(Mode m) {
  switch (m) {
    case Mode::kPatrol:
      return "patrol";
    case Mode::kSearch:
      return "search";
    case Mode::kReturn:
      return "return";
  }
  return "?";
}

namespace {

// The A* planner's buffers are the size of the map (about 7 MB on
// Cumberland); allocating and clearing them per trial would cost more than
// the trial. Each thread keeps one planner and reuses it while it runs
// trials on the same map bundle. The slot holds the bundle weakly: a
// bundle freed and another allocated at the same address (a benchmark that
// builds its world again, a worker that reloads a map) must get a new
// planner, not one that points into the freed bundle's jump table. Keyed
// on addresses, it did: trial_bench crashed in PathPlanner::Search.
struct PlannerSlot {
  std::weak_ptr<const MapBundle> bundle;
  std::unique_ptr<PathPlanner> planner;
};
thread_local PlannerSlot planner_slot;

PathPlanner& ThreadPlanner(const std::shared_ptr<const MapBundle>& b) {
  PlannerSlot& slot = planner_slot;
  if (!slot.planner || slot.bundle.lock() != b) {
    slot.planner.reset();
    slot.planner = std::make_unique<PathPlanner>(b->grid(), &b->free_space(), &b->jump_table());
    slot.bundle = b;
  }
  return *slot.planner;
}

struct Robot {
  int id = 0;
  Role role = Role::kPatroller;
  Mode mode = Mode::kPatrol;
  Point pos;
  Cell cell;

  // Where it is going: a route of the world, or the robot's own path (the
  // trial's own_paths_[id]), walked by WalkStep.
  PathWalk walk;
  // On a route it entered from the start node's cell centre: the route's
  // precomputed positions and cells (TrialWorld::Route::walk), replayed
  // instead of walked; replay_k is the next step's entry.
  const TrialWorld::Route* replay = nullptr;
  int replay_k = 0;
  int replay_n = 0;  // replay->walk.size()
  // The strongest signal the robot can sense on the cells of its replay
  // (the route's max_rssi), +infinity when it is not replaying one.
  double sense_bound = std::numeric_limits<double>::infinity();
  // Whether Sense takes a reading: it can measure (a searcher, or PM), and
  // while on a replay, the reading could change something (SensingIsMoot,
  // evaluated on arrival: what it tests only moves towards moot).
  bool senses = false;
  bool cell_stale = false;  // moved this step; Move computes cell for all such robots at once
  bool visit_counted = false;  // this step's visit is counted (Move, on a replay)
  int target_node = -1;  // patrol/return: the node the path ends at
  bool has_goal = false;
  Point goal;

  // What it senses and knows.
  double reading = kNoReading;
  Estimate own_best, known_best;
  bool knows_found = false;
  int improved_at = 0;  // the last step known_best got better

  // Search.
  SearchMemory memory;
  int search_since = 0;
  int search_steps = 0;   // robot-steps in search mode
  int role_switches = 0;  // role changes by the role policy

  bool arrived() const { return replay ? replay_k >= static_cast<int>(replay->walk.size()) : walk.done(); }
};

class Trial final : private RoleSenses {
 public:
  Trial(const TrialWorld& world, const TrialParams& p, TelemetrySink* sink, TrialControl* control)
      : w_(world),
        grid_(world.bundle().grid()),
        graph_(world.bundle().graph()),
        p_(p),
        sink_(sink),
        control_(control),
        search_(FindSearchAlgorithm(p.algorithm)),
        patrol_(FindPatrolStrategy(p.patrol)),
        whole_graph_(patrol_->reads() == PatrolReads::kWholeGraph),
        patrol_rng_(DeriveSeed(p.seed, kPatrolStream)),
        search_rng_(DeriveSeed(p.seed, kSearchStream)),
        role_rng_(DeriveSeed(p.seed, kRoleStream)),
        planner_(ThreadPlanner(world.bundle_ptr())),
        range2_(p.global_comm() ? std::numeric_limits<double>::infinity()
                                : p.comm_range * p.comm_range),
        period_(search_->period(p)),
        window_from_(std::max(p.idleness_from, 1)) {}

  // Empty when the control stopped the trial before its last step.
  std::optional<TrialResult> Run();

 private:
  void Setup();
  void Sense(int t);
  void Communicate(int t);
  void DecideRoles(int t);
  void DecideModes(int t);
  void Move(int t);
  void Visit(int node, int t);
  void CountVisit(int visit, int t);
  void Settle(int node, int until);
  void Accumulate(int t);
  void CountInterference(int t);
  void EmitTelemetry(int t);

  void LearnFound(Robot& r) {
    if (r.knows_found) return;
    r.knows_found = true;
    if (r.id < 64) found_mask_ |= std::uint64_t{1} << r.id;
    if (roles_ || r.role == Role::kSearcher) --unaware_searchers_;
  }
  // RoleSenses, at step now_.
  double BelievedIdleness(int id) const override;
  int SearchersHeard(int id) const override;
  bool SensingIsMoot(const Robot& r) const;
  bool CanSense(const Robot& r) const { return r.role == Role::kSearcher || p_.pm; }
  void Arrive(Robot& r, int node, int t);
  void Broadcast(const Robot& from, int node_visited, int next, int t);
  void Tell(const Robot& from, PatrolMessage m, int t);
  void StartSearch(Robot& r, int t);
  void StartReturn(Robot& r);
  void UpdateSearchGoal(Robot& r);
  void PlanTo(Robot& r, Cell goal);
  void Advance(Robot& r);
  bool InRange(Point a, Point b) const {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy <= range2_;
  }
  // SEBS beliefs of robot i. With global SEBS messages every robot hears
  // every message, its own included, so all robots hold the same beliefs
  // and share one row.
  int* heard_visit(int i) { return &heard_visit_[p_.sebs_global ? 0 : static_cast<std::size_t>(i) * graph_.size()]; }
  int* intention(int i) { return &intention_[p_.sebs_global ? 0 : static_cast<std::size_t>(i) * p_.n]; }
  // How many robots row i's intentions send to each node (intention(i)'s
  // values counted, kept by SetIntention).
  int* intention_count(int i) {
    return &intention_count_[p_.sebs_global ? 0 : static_cast<std::size_t>(i) * graph_.size()];
  }
  void SetIntention(int row, int robot, int node) {
    int& slot = intention(row)[robot];
    int* count = intention_count(row);
    if (slot >= 0) --count[slot];
    slot = node;
    if (node >= 0) ++count[node];
  }

  const TrialWorld& w_;
  const OccupancyGrid& grid_;
  const PatrolGraph& graph_;
  const TrialParams& p_;
  TelemetrySink* sink_;
  TrialControl* control_;  // null: run to the end
  const SearchAlgorithm* search_;
  const PatrolStrategy* patrol_;
  // A strategy's own state for this trial; null for a stateless one
  // (SEBS), whose choices are patrol_->ChooseNext.
  std::unique_ptr<PatrolTeam> team_;
  bool whole_graph_;  // the strategy reads beliefs at every node, not only at neighbours
  Rng patrol_rng_, search_rng_, role_rng_;
  // The role policy's state for this trial; null under static, and then
  // roles are those of the initial split for the whole trial.
  std::unique_ptr<RoleTeam> roles_;
  std::array<bool, 2> asks_{};  // the policy asks about patrollers, searchers (RoleTeam::Asks)
  int now_ = 0;  // the step being run (for RoleSenses)
  PathPlanner& planner_;
  GridPath plan_;  // the planner's last answer, its buffer reused query to query
  double range2_;
  int period_;
  int window_from_;  // the first step of the idleness window (step 0 is set-up)

  std::vector<Robot> robots_;
  std::vector<int> searcher_ids_;  // the initial split's searchers, in id order
  std::vector<std::vector<Point>> own_paths_;  // per robot: its search or return path
  int onset_ = 0;
  bool found_ = false;
  int found_step_ = -1;
  std::string found_by_;
  // Some robot knows an estimate or that the anomaly is found. Until then an
  // exchange cannot change anything a robot knows, and nobody searches, so
  // nobody needs the heard positions: Communicate does nothing.
  bool anyone_knows_ = false;
  bool settled_ = false;  // nothing can change by exchange any more (see Communicate)
  bool readings_live_ = false;  // some robot may hold a reading (Sense)
  // Robots that may search and do not know the anomaly is found: the
  // searchers, or with a role policy every robot (any may become one).
  int unaware_searchers_ = 0;
  std::uint64_t found_mask_ = 0;  // bit i: robot i (of the first 64) knows the anomaly is found
  int role_switches_ = 0;

  // Communication: the state each robot had at the start of the phase.
  std::vector<Estimate> snap_best_;
  std::vector<Point> snap_pos_;
  std::vector<int> by_best_;    // robot ids, best estimate first (see Communicate)
  std::vector<int> found_ids_;  // robots that knew "found" at the start of the phase
  std::vector<int> by_x_;       // robot ids by x at the start of the phase
  std::vector<std::uint64_t> hears_;  // bit j of hears_[i]: i and j are in range (when masks_valid_)
  bool masks_valid_ = false;
  std::vector<Point> neighbour_pos_;

  // SEBS: beliefs (see heard_visit()/intention()) and scratch.
  std::vector<int> heard_visit_;
  std::vector<int> intention_;
  std::vector<int> intention_count_;
  std::vector<double> belief_;
  std::vector<int> intended_;

  // True idleness. A node's idleness t - last_visit_ grows by one per step
  // between visits, so its sum over the window is an arithmetic series per
  // gap, added when the gap closes (Settle); the mean over nodes at step t
  // is (m t - sum of last_visit_) / m, kept by last_sum_. Every term is a
  // whole number below 2^53, so the sums are exact and equal the per-step
  // double sums they replace.
  std::vector<int> last_visit_;
  std::vector<std::int64_t> node_sum_;
  std::int64_t last_sum_ = 0;
  double idle_sum_ = 0;
  int idle_max_ = 0;
  int window_steps_ = 0;
  int search_steps_ = 0;

  // patrolling_sim's metrics (trial.h). Per node, the idleness at its
  // visits in the window, summed and counted; the largest one.
  std::vector<std::int64_t> visit_sum_;
  std::vector<int> visit_count_;
  int visit_max_ = 0;
  // Interference (see CountInterference): the robot pairs, each waiting in
  // one slot of the wheel (a list per slot: its first pair, then each
  // pair's next, -1 ending it), or for larger teams the robots by x; the
  // last step each robot was counted; no robot moves more than max_move_ a
  // step.
  static constexpr int kWheel = 64;
  static constexpr int kWheelRobots = 64;
  std::vector<std::uint8_t> pair_i_, pair_j_;  // pair p is robots pair_i_[p] < pair_j_[p]
  std::array<int, kWheel> wheel_head_;
  std::vector<int> wheel_next_;
  std::vector<int> close_by_x_;
  std::vector<int> interfered_at_;
  std::int64_t interference_ = 0;
  double max_move_ = 0;

  // Telemetry scratch (only used with a sink).
  std::vector<RobotFrame> frames_;
  std::vector<double> node_idle_;
};

void Trial::Setup() {
  const int m = graph_.size();
  Rng setup(DeriveSeed(p_.seed, kSetupStream));
  // The onset, then the searchers: k distinct robots, uniformly (a partial
  // Fisher-Yates shuffle of the ids).
  onset_ = p_.onset_min + static_cast<int>(setup.Below(p_.onset_max - p_.onset_min + 1));
  std::vector<int> ids(p_.n);
  for (int i = 0; i < p_.n; ++i) ids[i] = i;
  for (int i = 0; i < p_.k; ++i) {
    const int j = i + static_cast<int>(setup.Below(p_.n - i));
    std::swap(ids[i], ids[j]);
  }
  robots_.resize(p_.n);
  own_paths_.resize(p_.n);
  const int rows = p_.sebs_global ? 1 : p_.n;
  heard_visit_.assign(static_cast<std::size_t>(rows) * m, 0);
  intention_.assign(static_cast<std::size_t>(rows) * p_.n, -1);
  intention_count_.assign(static_cast<std::size_t>(rows) * m, 0);
  // Evenly spread: robot i starts on node floor(i * m / n), unless the
  // strategy's team set-up places it elsewhere.
  std::vector<int> start(p_.n);
  for (int i = 0; i < p_.n; ++i) start[i] = static_cast<int>(static_cast<long long>(i) * m / p_.n);
  const PatrolSetup plan{&graph_, &w_.graph_paths(), p_.n, &p_, &w_.patrol_plans(), start};
  team_ = patrol_->Start(plan, patrol_rng_);
  for (int i = 0; i < p_.n; ++i) {
    Robot& r = robots_[i];
    r.id = i;
    const int node = start[i];
    r.pos = graph_.nodes[node].position;
    r.cell = graph_.nodes[node].cell;
    r.target_node = node;
  }
  for (int i = 0; i < p_.k; ++i) robots_[ids[i]].role = Role::kSearcher;
  for (const Robot& r : robots_) {
    if (r.role == Role::kSearcher) searcher_ids_.push_back(r.id);
  }
  roles_ = FindRolePolicy(p_.roles)->Start(p_);
  if (roles_) asks_ = {roles_->Asks(Role::kPatroller), roles_->Asks(Role::kSearcher)};
  unaware_searchers_ = roles_ ? p_.n : p_.k;

  last_visit_.assign(m, 0);
  node_sum_.assign(m, 0);
  visit_sum_.assign(m, 0);
  visit_count_.assign(m, 0);
  close_by_x_.resize(p_.n);
  for (int i = 0; i < p_.n; ++i) close_by_x_[i] = i;
  interfered_at_.assign(p_.n, -1);
  wheel_head_.fill(-1);
  if (p_.n <= kWheelRobots) {  // every pair, measured first at the window's first step
    for (int i = 0; i < p_.n; ++i) {
      for (int j = i + 1; j < p_.n; ++j) {
        pair_i_.push_back(static_cast<std::uint8_t>(i));
        pair_j_.push_back(static_cast<std::uint8_t>(j));
      }
    }
    wheel_next_.resize(pair_i_.size());
    int& head = wheel_head_[window_from_ & (kWheel - 1)];
    for (int pair = 0; pair < static_cast<int>(pair_i_.size()); ++pair) {
      wheel_next_[pair] = head;
      head = pair;
    }
  }
  // A step moves a robot at most `speed` along its path, and a return's
  // arrival moves it on from its path's end, the node's cell centre, to the
  // node; the margin covers rounding.
  double off_centre = 0;
  for (const PatrolNode& node : graph_.nodes) {
    const Point c = grid_.cell_center(node.cell);
    off_centre = std::max(off_centre, std::hypot(node.position.x - c.x, node.position.y - c.y));
  }
  max_move_ = (p_.speed + off_centre) * (1 + 1e-9) + 1e-9;
  belief_.resize(m);
  intended_.resize(m);
  snap_best_.resize(p_.n);
  snap_pos_.resize(p_.n);
  by_best_.resize(p_.n);
  for (int i = 0; i < p_.n; ++i) by_best_[i] = i;
  found_ids_.reserve(p_.n);
  by_x_ = by_best_;
  hears_.resize(p_.n);
  if (sink_) {
    frames_.resize(p_.n);
    node_idle_.resize(m);
  }
  // Step 0: every robot "arrives" at its start node, in id order, so each
  // sees the intentions of those before it.
  for (Robot& r : robots_) Arrive(r, r.target_node, 0);
}

void Trial::Broadcast(const Robot& from, int node_visited, int next, int t) {
  if (p_.sebs_global) {  // everyone hears it: the one shared row
    if (node_visited >= 0) heard_visit(0)[node_visited] = t;
    SetIntention(0, from.id, next);
    return;
  }
  for (const Robot& o : robots_) {
    if (&o != &from && !InRange(from.pos, o.pos)) continue;
    if (node_visited >= 0) heard_visit(o.id)[node_visited] = t;
    SetIntention(o.id, from.id, next);
  }
}

void Trial::Arrive(Robot& r, int node, int t) {
  r.mode = Mode::kPatrol;
  // At the node's neighbours, the only entries a strategy reads (see
  // PatrolView): believed idleness, steps since the last visit it heard of
  // (none at the node it stands on: heard visits are never later than t),
  // and how many other robots it believes are heading there.
  const int* heard = heard_visit(r.id);
  const int* counts = intention_count(r.id);
  const int own = intention(r.id)[r.id];
  const auto& edges = graph_.nodes[node].edges;
  if (whole_graph_) {
    for (int n = 0; n < graph_.size(); ++n) {
      belief_[n] = t - heard[n];
      intended_[n] = counts[n] - (own == n);
    }
  } else {
    for (const PatrolEdge& e : edges) {
      belief_[e.to] = t - heard[e.to];
      intended_[e.to] = counts[e.to] - (own == e.to);
    }
  }
  belief_[node] = 0;
  PatrolView view{&graph_, &w_.graph_paths(), r.id, node, t, belief_, intended_, p_.n, &p_};
  PatrolMessage message;
  const int next = team_ ? team_->ChooseNext(view, patrol_rng_, &message) : patrol_->ChooseNext(view, patrol_rng_);
  int e = 0;
  const int degree = static_cast<int>(edges.size());
  while (e < degree && edges[e].to != next) ++e;
  // A strategy returns a neighbour of the node; anything else is a bug in
  // it, and no outcome computed past it could be trusted.
  if (e == degree) std::abort();
  const TrialWorld::Route& route = w_.route(node, e);
  r.walk.path = route.points.data();
  r.walk.steps = route.steps.empty() ? nullptr : route.steps.data();
  r.walk.n = static_cast<int>(route.points.size());
  r.walk.i = 0;
  r.walk.at_point = false;  // the first leg starts wherever the robot stands
  // Robots that came along a route stand on the node's cell centre, where
  // the route's replay starts (bit for bit: then the walk is the same).
  const bool replay = r.pos == route.start && p_.speed == w_.walk_speed() && !route.walk.empty();
  r.replay = replay ? &route : nullptr;
  r.replay_k = 0;
  // It stands on the route's first cell (its position is that cell's
  // centre), so every cell it senses on the replay is one of the route's.
  r.sense_bound = replay && r.cell == route.start_cell ? static_cast<double>(route.max_rssi)
                                                        : std::numeric_limits<double>::infinity();
  r.replay_n = replay ? static_cast<int>(route.walk.size()) : 0;
  r.senses = CanSense(r) && !SensingIsMoot(r);
  r.target_node = next;
  r.has_goal = true;
  r.goal = graph_.nodes[next].position;
  Broadcast(r, node, next, t);
  if (message.kind != 0) Tell(r, message, t);
}

// A strategy's own message, to every robot that hears the sender's SEBS
// messages (all of them with sebs_global, else those in range).
void Trial::Tell(const Robot& from, PatrolMessage m, int t) {
  m.from = from.id;
  for (const Robot& o : robots_) {
    if (&o == &from || !(p_.sebs_global || InRange(from.pos, o.pos))) continue;
    team_->Hear(o.id, m, t);
  }
}

// Whether r's reading this step can change nothing that anything reads.
// It stands on a cell of its route's replay (sense_bound, the route's
// max_rssi, bounds what it can sense there), and either the route has no
// signal above the floor (the
// reading is none whatever the cell: exact, telemetry included), or, with
// no telemetry and nothing on the route reaching found_threshold, no one
// reads what it would learn: no searcher is left that does not know the
// anomaly is found (estimates feed only those), or the robot is a
// patroller whose known estimate is already at least as strong (then a
// patroller's reading and own best are read by telemetry only, and its
// known estimate cannot change). With a role policy a patroller may become
// a searcher, whose own best the search reads, so it is its own best that
// must be at least as strong; and the reading of the step it becomes one
// is read too (DecideRoles takes it then).
bool Trial::SensingIsMoot(const Robot& r) const {
  const double top = r.sense_bound;  // +infinity off a replay: never moot
  if (top < p_.sensing_floor) return true;
  if (sink_ || top >= p_.found_threshold) return false;
  return unaware_searchers_ == 0 ||
         (r.role == Role::kPatroller && top <= (roles_ ? r.own_best.rssi : r.known_best.rssi));
}

void Trial::Sense(int t) {
  if (!(t >= onset_ && !found_)) {
    // Nothing to sense: before onset every reading is still none; on the
    // step after the anomaly is found they are cleared once.
    if (readings_live_) {
      for (Robot& r : robots_) r.reading = kNoReading;
      readings_live_ = false;
    }
    return;
  }
  readings_live_ = true;
  for (Robot& r : robots_) {
    r.reading = kNoReading;
    if (!r.senses) continue;
    const double v = w_.signal().rssi(r.cell);
    if (!(v >= p_.sensing_floor)) continue;
    r.reading = v;
    anyone_knows_ = true;
    if (v > r.own_best.rssi) r.own_best = {r.pos, v};
    if (v > r.known_best.rssi) {
      r.known_best = {r.pos, v};
      r.improved_at = t;
    }
    if (v >= p_.found_threshold) {
      LearnFound(r);
      if (!found_) {  // robots are visited in id order: the lowest id wins a tie
        found_ = true;
        found_step_ = t;
        found_by_ = RoleName(r.role);
      }
    }
  }
}

void Trial::Communicate(int t) {
  if (!anyone_knows_ || settled_) return;
  // What an exchange changes (known_best, knows_found, and the neighbours a
  // searcher hears) is read only by searchers that do not yet know the
  // anomaly is found (DecideModes, UpdateSearchGoal) and by telemetry. A
  // searcher that knows it stays so and never searches again; so without a
  // sink, once no such searcher is left (from the start when k = 0), no
  // exchange can change the outcome.
  if (!sink_ && unaware_searchers_ == 0) return;
  const int n = p_.n;
  for (int i = 0; i < n; ++i) {
    snap_best_[i] = robots_[i].known_best;
    snap_pos_[i] = robots_[i].pos;
  }
  // Who hears whom, as a bit mask per robot (teams of up to 64, with a
  // range): a sweep over the robots in order of x, which tests only pairs
  // closer than the range along x. A pair is skipped only when dx*dx alone
  // exceeds range2_, and then dx*dx + dy*dy does too, so the masks hold
  // exactly the pairs InRange accepts.
  const bool masks = !p_.global_comm() && n <= 64;
  masks_valid_ = masks;
  if (masks) {
    const std::uint64_t found_mask = found_mask_;  // as at the start of the phase
    for (int a = 1; a < n; ++a) {
      const int id = by_x_[a];
      int b = a;
      for (; b > 0 && snap_pos_[id].x < snap_pos_[by_x_[b - 1]].x; --b) by_x_[b] = by_x_[b - 1];
      by_x_[b] = id;
    }
    std::fill(hears_.begin(), hears_.end(), 0);
    for (int a = 0; a < n; ++a) {
      const int i = by_x_[a];
      const Point pi = snap_pos_[i];
      for (int b = a + 1; b < n; ++b) {
        const int j = by_x_[b];
        const double dx = snap_pos_[j].x - pi.x;
        if (dx * dx > range2_) break;  // and so is every robot further along x
        if (InRange(pi, snap_pos_[j])) {
          hears_[i] |= std::uint64_t{1} << j;
          hears_[j] |= std::uint64_t{1} << i;
        }
      }
    }
    // Merging every heard estimate in id order, a better one replacing the
    // best so far, leaves the best heard one, the lowest id among equals:
    // over the robot's neighbours in id order, the first strictly better
    // than all before it and than its own. Most robots hear nobody.
    for (int i = 0; i < n; ++i) {
      const std::uint64_t heard = hears_[i];
      if (heard == 0) continue;
      Robot& r = robots_[i];
      int best = -1;
      double best_rssi = snap_best_[i].rssi;
      for (std::uint64_t rest = heard; rest != 0; rest &= rest - 1) {
        const int j = std::countr_zero(rest);
        if (snap_best_[j].rssi > best_rssi) {
          best_rssi = snap_best_[j].rssi;
          best = j;
        }
      }
      if (best >= 0) {
        r.known_best = snap_best_[best];
        r.improved_at = t;
      }
      if (!r.knows_found && (heard & found_mask) != 0) LearnFound(r);
    }
  } else {
    found_ids_.clear();
    for (int i = 0; i < n; ++i) {
      if (robots_[i].knows_found) found_ids_.push_back(i);
    }
    // by_best_: the robots by the estimate they hold, best first, equal RSSI
    // by id. Insertion sort from the previous step's order, which is nearly
    // always still right.
    auto before = [this](int a, int b) {
      return snap_best_[a].rssi > snap_best_[b].rssi || (snap_best_[a].rssi == snap_best_[b].rssi && a < b);
    };
    for (int a = 1; a < n; ++a) {
      const int id = by_best_[a];
      int b = a;
      for (; b > 0 && before(id, by_best_[b - 1]); --b) by_best_[b] = by_best_[b - 1];
      by_best_[b] = id;
    }
    // The best heard estimate, the lowest id among equals, is the first
    // robot in range in by_best_ order, if its estimate beats the robot's
    // own. So the scan stops at the first robot in range, or at the first
    // estimate that is no better.
    for (int i = 0; i < n; ++i) {
      Robot& r = robots_[i];
      const double own = snap_best_[i].rssi;
      for (int j : by_best_) {
        if (!(snap_best_[j].rssi > own)) break;
        if (j != i && InRange(snap_pos_[i], snap_pos_[j])) {
          r.known_best = snap_best_[j];
          r.improved_at = t;
          break;
        }
      }
      if (r.knows_found) continue;
      for (int j : found_ids_) {
        if (j != i && InRange(snap_pos_[i], snap_pos_[j])) {
          LearnFound(r);
          break;
        }
      }
    }
  }
  // Once the anomaly is found nobody senses any more, so estimates change
  // only by exchange; when every robot knows it is found and all hold
  // estimates of the same RSSI, no exchange can change anything again (a
  // robot takes only a strictly better one), and nobody searches.
  if (found_) {
    bool same = true;
    for (int i = 0; i < n && same; ++i) {
      same = robots_[i].knows_found && robots_[i].known_best.rssi == robots_[0].known_best.rssi;
    }
    settled_ = same;
  }
}

// The role policy's changes, robot by robot in id order. Nothing is
// decided before anyone knows an estimate (no stimulus, no search) or once
// every robot knows the anomaly is found (nobody searches again); a robot
// is asked while it patrols as a patroller or searches as a searcher.
void Trial::DecideRoles(int t) {
  if (!roles_ || !anyone_knows_ || unaware_searchers_ == 0) return;
  now_ = t;
  for (Robot& r : robots_) {
    if (r.knows_found) continue;
    const bool patroller = r.role == Role::kPatroller;
    if (r.mode != (patroller ? Mode::kPatrol : Mode::kSearch) || !asks_[patroller ? 0 : 1]) continue;
    const RoleView view{r.id, t, r.role, r.mode, r.known_best, r.improved_at, r.search_since, this, &p_};
    const RoleChange change = roles_->Decide(view, role_rng_);
    if (change == RoleChange::kKeep) continue;
    // A policy changes the role only of the robots it is asked about, and
    // sends to search only robots that know an estimate; anything else is
    // a bug in it.
    if (change == RoleChange::kToSearch ? r.role != Role::kPatroller || !r.known_best.valid()
                                        : r.role != Role::kSearcher) {
      std::abort();
    }
    ++r.role_switches;
    ++role_switches_;
    if (change == RoleChange::kToSearch) {
      // Its search reads this step's reading, which Sense skipped if
      // sensing was moot for the patroller (a reading no stronger than its
      // own best, so only the reading itself is missing).
      if (readings_live_ && p_.pm && !r.senses) {
        const double v = w_.signal().rssi(r.cell);
        r.reading = v >= p_.sensing_floor ? v : kNoReading;
      }
      r.role = Role::kSearcher;  // DecideModes starts its search this step
      r.senses = CanSense(r) && !SensingIsMoot(r);
    } else {
      r.role = Role::kPatroller;
      StartReturn(r);
    }
  }
}

double Trial::BelievedIdleness(int id) const {
  const int m = graph_.size();
  const int* heard = &heard_visit_[p_.sebs_global ? 0 : static_cast<std::size_t>(id) * m];
  std::int64_t sum = 0;
  for (int n = 0; n < m; ++n) sum += now_ - heard[n];
  return static_cast<double>(sum) / m;
}

int Trial::SearchersHeard(int id) const {
  int count = 0;
  for (int j = 0; j < p_.n; ++j) {
    if (j == id || robots_[j].mode != Mode::kSearch) continue;
    const bool heard = masks_valid_ ? (hears_[id] >> j & 1) != 0 : InRange(snap_pos_[id], snap_pos_[j]);
    count += heard;
  }
  return count;
}

void Trial::DecideModes(int t) {
  auto decide = [&](Robot& r) {
    if (r.mode == Mode::kPatrol && r.known_best.valid() && !r.knows_found) {
      StartSearch(r, t);
    } else if (r.mode == Mode::kSearch && r.knows_found) {
      StartReturn(r);
    }
  };
  if (!roles_) {
    for (int id : searcher_ids_) decide(robots_[id]);
    return;
  }
  for (Robot& r : robots_) {
    if (r.role == Role::kSearcher) decide(r);
  }
}

void Trial::StartSearch(Robot& r, int t) {
  r.mode = Mode::kSearch;
  r.search_since = t;
  r.memory = SearchMemory{};
  r.walk.path = nullptr;
  r.replay = nullptr;
  r.sense_bound = std::numeric_limits<double>::infinity();
  r.senses = CanSense(r);
  r.has_goal = false;
  r.target_node = -1;
  Broadcast(r, -1, -1, t);  // "I am no longer heading anywhere on the graph"
  if (team_) team_->Leave(r.id, t);
}

void Trial::StartReturn(Robot& r) {
  // The nearest node by straight-line distance (return_target = straight)
  // or by grid path length (path: one A* per node, once per return); A*
  // takes it there.
  const bool by_path = p_.return_target == "path";
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (const PatrolNode& n : graph_.nodes) {
    double d = std::hypot(n.position.x - r.pos.x, n.position.y - r.pos.y);
    if (by_path) {
      planner_.Plan(r.cell, n.cell, plan_);
      d = plan_.found() ? plan_.length_cells : std::numeric_limits<double>::infinity();
    }
    if (d < best_d) {
      best_d = d;
      best = n.id;
    }
  }
  r.mode = Mode::kReturn;
  r.target_node = best;
  r.has_goal = true;
  r.goal = graph_.nodes[best].position;
  PlanTo(r, graph_.nodes[best].cell);
}

// A path of cell centres to `goal`: the straight grid line when it is free
// and cuts no corner (it is then a shortest path: max(|dx|,|dy|) steps, of
// which min(|dx|,|dy|) diagonal), else A*.
void Trial::PlanTo(Robot& r, Cell goal) {
  std::vector<Point>& own = own_paths_[r.id];
  own.clear();
  bool clear = grid_.contains(r.cell) && grid_.contains(goal);
  // Every cell the line and its corner tests look at lies in the box of
  // its two end cells, inside the grid: the occupancy is read directly.
  const std::uint8_t* occ = grid_.occupancy().data();
  const int w = grid_.width();
  Cell prev = r.cell;
  if (clear) {
    ForEachLineCell(r.cell, goal, [&](int x, int y) {
      if (occ[y * w + x] != 0 || (x != prev.x && y != prev.y && (occ[prev.y * w + x] | occ[y * w + prev.x]) != 0)) {
        clear = false;
        return false;
      }
      if (!(x == r.cell.x && y == r.cell.y)) own.push_back(grid_.cell_center({x, y}));
      prev = {x, y};
      return true;
    });
  }
  if (!clear) {
    own.clear();
    planner_.Plan(r.cell, goal, plan_);
    for (std::size_t i = 1; i < plan_.cells.size(); ++i) own.push_back(grid_.cell_center(plan_.cells[i]));
  }
  r.walk.path = own.data();
  r.walk.steps = nullptr;  // measured as the robot goes: most of a search path is replanned before it is walked
  r.walk.n = static_cast<int>(own.size());
  r.walk.i = 0;
  r.walk.at_point = false;
  r.replay = nullptr;
  r.sense_bound = std::numeric_limits<double>::infinity();
  r.senses = CanSense(r);
}

void Trial::UpdateSearchGoal(Robot& r) {
  // The robots it heard this step (in range at the start of the phase), at
  // their positions now, as the exchange would have told it.
  neighbour_pos_.clear();
  for (int j = 0; j < p_.n; ++j) {
    const bool heard = masks_valid_ ? (hears_[r.id] >> j & 1) != 0 : InRange(snap_pos_[r.id], snap_pos_[j]);
    if (j != r.id && heard) neighbour_pos_.push_back(robots_[j].pos);
  }
  SearchView view{r.pos, r.reading, r.own_best, r.known_best, neighbour_pos_, &p_};
  const Proposal prop = search_->Propose(view, r.memory, search_rng_);
  r.memory.last_reading = r.reading;
  if (prop.stay) {
    r.walk.path = nullptr;
    r.has_goal = false;
    return;
  }
  const Cell goal = ResolveGoal(grid_, w_.bundle().free_space(), r.pos, r.cell, prop.goal);
  r.has_goal = true;
  r.goal = grid_.cell_center(goal);
  PlanTo(r, goal);
}

// Moves the robot one step along its path (see path_walk.h); its cell is
// left to Move.
void Trial::Advance(Robot& r) {
  if (r.arrived()) return;
  if (r.replay) {
    const int k = r.replay_k++;
    r.pos = r.replay->walk[k];
    r.cell = r.replay->walk_cells[k];
    return;
  }
  r.pos = WalkStep(r.walk, r.pos, p_.speed);
  r.cell_stale = true;
}

void Trial::Move(int t) {
  for (Robot& r : robots_) {
    switch (r.mode) {
      case Mode::kPatrol:
        if (r.replay) {
          // Most robot-steps: the replay's next entry (a patrolling robot
          // never stands at its replay's end: it arrives on reaching it).
          // Its visit is counted here too: visits are independent of each
          // other and of everything else in this loop.
          const TrialWorld::Route& route = *r.replay;
          const int k = r.replay_k++;
          r.pos = route.walk[k];
          r.cell = route.walk_cells[k];
          r.visit_counted = true;
          if (const int v = route.walk_visit[k]; v != -1) CountVisit(v, t);
          if (r.replay_k == r.replay_n) Arrive(r, r.target_node, t);
          break;
        }
        Advance(r);
        if (r.arrived()) Arrive(r, r.target_node, t);
        break;
      case Mode::kSearch:
        ++search_steps_;
        ++r.search_steps;
        if ((t - r.search_since) % period_ == 0) UpdateSearchGoal(r);
        Advance(r);
        break;
      case Mode::kReturn:
        Advance(r);
        if (r.arrived()) {
          r.pos = graph_.nodes[r.target_node].position;
          r.cell = graph_.nodes[r.target_node].cell;
          r.cell_stale = false;
          Arrive(r, r.target_node, t);
        }
        break;
    }
  }
  // Then, robot by robot: the cell of a robot that walked (nothing in the
  // loop above reads a robot's cell after it moved, and here the divisions
  // of different robots overlap instead of waiting for each robot's move),
  // the visit it makes, unless counted above, and the signal the next
  // step's sensing reads. The signal map is 4 bytes a cell (1.4 MB on
  // Cumberland): asked for now, the misses overlap each other instead of
  // stalling the sensing one robot at a time.
  const bool sense_next = t + 1 >= onset_ && !found_;
  const float* signal = w_.signal().values().data();
  for (Robot& r : robots_) {
    if (r.cell_stale) {
      r.cell = grid_.cell_of(r.pos);
      r.cell_stale = false;
    }
    const int index = grid_.index(r.cell);
    if (sense_next && r.senses) __builtin_prefetch(signal + index);
    if (r.visit_counted) {
      r.visit_counted = false;
    } else if (const int v = w_.visit_node(index); v != -1) {
      CountVisit(v, t);
    }
  }
}

// A visit_node value other than -1: one node, or a group of nodes close
// together.
void Trial::CountVisit(int visit, int t) {
  if (visit >= 0) {
    Visit(visit, t);
  } else {
    for (int n : w_.visit_group(visit)) Visit(n, t);
  }
}

// Adds node's idleness over the steps from its last visit up to `until`
// (exclusive) that lie in the window: t - last for t = last .. until - 1.
void Trial::Settle(int node, int until) {
  const int last = last_visit_[node];
  const int lo = std::max(last, window_from_), hi = until - 1;
  if (lo > hi) return;
  const std::int64_t a = lo - last, b = hi - last;
  node_sum_[node] += (a + b) * (b - a + 1) / 2;
  idle_max_ = std::max(idle_max_, hi - last);
}

void Trial::Visit(int node, int t) {
  const int last = last_visit_[node];
  if (last == t) return;
  Settle(node, t);
  last_sum_ += t - last;
  last_visit_[node] = t;
  // A visit after a gap (not the node's first, not the same visit going on)
  // in the window: its idleness counts.
  if (last > 0 && t - last > 1 && t >= window_from_) {
    visit_sum_[node] += t - last;
    ++visit_count_[node];
    visit_max_ = std::max(visit_max_, t - last);
  }
}

void Trial::Accumulate(int t) {
  if (t < window_from_) return;
  const int m = graph_.size();
  idle_sum_ += static_cast<double>(static_cast<std::int64_t>(m) * t - last_sum_) / m;
  ++window_steps_;
  if (p_.interference_distance > 0) CountInterference(t);
}

// Robots within interference_distance d of a lower-id robot, at the end of
// step t. Two robots `gap` apart cannot come within d in fewer than
// (gap - d) / (2 max_move_) steps, so each pair of robots is measured again
// only then: pairs wait on a wheel of kWheel slots, one per step (teams of
// up to kWheelRobots; most pairs are far apart and wait long). Larger teams
// are swept every step in order of x, which tests only pairs closer than d
// along x. Either way the count is the plain per-step count: a pair not
// measured at a step is not within d then.
void Trial::CountInterference(int t) {
  const int n = p_.n;
  const double d = p_.interference_distance;
  const double d2 = d * d;
  auto interferes = [&](int i, int j) {
    const int later = std::max(i, j);  // counts once per step, however many lower ids are near
    if (interfered_at_[later] != t) {
      interfered_at_[later] = t;
      ++interference_;
    }
  };
  if (n <= kWheelRobots) {
    int at = wheel_head_[t & (kWheel - 1)];
    wheel_head_[t & (kWheel - 1)] = -1;
    const double per_step = 1 / (2 * max_move_);
    while (at >= 0) {
      const int pair = at;
      at = wheel_next_[pair];
      const int i = pair_i_[pair], j = pair_j_[pair];
      const double dx = robots_[i].pos.x - robots_[j].pos.x, dy = robots_[i].pos.y - robots_[j].pos.y;
      const double dist2 = dx * dx + dy * dy;
      int wait = 1;
      if (dist2 <= d2) {
        interferes(i, j);
      } else {
        // Truncated (at most the exact bound): a pair may be measured early,
        // never late.
        wait = std::clamp(static_cast<int>((std::sqrt(dist2) - d) * per_step), 1, kWheel - 1);
      }
      int& head = wheel_head_[(t + wait) & (kWheel - 1)];
      wheel_next_[pair] = head;
      head = pair;
    }
    return;
  }
  for (int a = 1; a < n; ++a) {
    const int id = close_by_x_[a];
    int b = a;
    for (; b > 0 && robots_[id].pos.x < robots_[close_by_x_[b - 1]].pos.x; --b) close_by_x_[b] = close_by_x_[b - 1];
    close_by_x_[b] = id;
  }
  for (int a = 0; a < n; ++a) {
    const int i = close_by_x_[a];
    const Point pi = robots_[i].pos;
    for (int b = a + 1; b < n; ++b) {
      const int j = close_by_x_[b];
      const double dx = robots_[j].pos.x - pi.x;
      if (dx * dx > d2) break;  // and so is every robot further along x
      const double dy = robots_[j].pos.y - pi.y;
      if (dx * dx + dy * dy <= d2) interferes(i, j);
    }
  }
}

void Trial::EmitTelemetry(int t) {
  for (const Robot& r : robots_) {
    RobotFrame& f = frames_[r.id];
    f.id = r.id;
    f.role = r.role;
    f.mode = r.mode;
    f.position = r.pos;
    f.has_goal = r.has_goal;
    f.goal = r.goal;
    f.rssi = r.reading;
    f.has_estimate = r.known_best.valid();
    f.best_position = r.known_best.position;
    f.best_rssi = r.known_best.rssi;
    f.knows_found = r.knows_found;
  }
  for (int n = 0; n < graph_.size(); ++n) node_idle_[n] = t - last_visit_[n];
  StepFrame frame{t, t >= onset_ && !found_, found_, frames_, node_idle_};
  sink_->OnStep(frame);
}

std::optional<TrialResult> Trial::Run() {
  Setup();
  for (int t = 1; t <= p_.steps; ++t) {
    if (control_ && control_->stop.load(std::memory_order_relaxed)) return std::nullopt;
    Sense(t);
    Communicate(t);
    DecideRoles(t);
    DecideModes(t);
    Move(t);  // and count the visits
    Accumulate(t);
    if (sink_ && sink_->active()) EmitTelemetry(t);
    if (control_) control_->steps_done.store(t, std::memory_order_relaxed);
  }
  const int m = graph_.size();
  for (int n = 0; n < m; ++n) Settle(n, p_.steps + 1);
  TrialResult out;
  out.idleness = window_steps_ ? idle_sum_ / window_steps_ : 0;
  out.max_idleness = idle_max_;
  out.node_idleness.resize(m);
  for (int n = 0; n < m; ++n) {
    out.node_idleness[n] = window_steps_ ? static_cast<double>(node_sum_[n]) / window_steps_ : 0;
  }
  out.onset = onset_;
  out.found = found_;
  out.found_step = found_step_;
  out.ttf = found_ ? found_step_ - onset_ : p_.steps - onset_;
  out.found_by = found_by_;
  out.search_steps = search_steps_;
  // The node statistics over the nodes with a visit in the window: mean,
  // largest, and the standard deviation about the mean (two passes).
  auto node_mean = [this](int n) { return static_cast<double>(visit_sum_[n]) / visit_count_[n]; };
  double means = 0;
  int visited = 0;
  for (int n = 0; n < m; ++n) {
    if (visit_count_[n] == 0) continue;
    means += node_mean(n);
    out.visit_idleness_worst = std::max(out.visit_idleness_worst, node_mean(n));
    ++visited;
  }
  if (visited > 0) {
    out.visit_idleness = means / visited;
    double squares = 0;
    for (int n = 0; n < m; ++n) {
      if (visit_count_[n] > 0) squares += (node_mean(n) - out.visit_idleness) * (node_mean(n) - out.visit_idleness);
    }
    out.visit_idleness_sd = std::sqrt(squares / visited);
  }
  out.visit_idleness_max = visit_max_;
  out.interference = p_.interference_distance > 0 ? interference_ : -1;
  out.searchers = searcher_ids_;
  out.role_switches = role_switches_;
  out.robot_role_switches.resize(p_.n);
  out.robot_search_steps.resize(p_.n);
  for (const Robot& r : robots_) {
    out.robot_role_switches[r.id] = r.role_switches;
    out.robot_search_steps[r.id] = r.search_steps;
  }
  return out;
}

}  // namespace

void ReleaseThreadPlanner() { planner_slot = PlannerSlot{}; }

Result<TrialResult> RunTrial(const TrialWorld& world, const TrialParams& params, TelemetrySink* sink,
                             TrialControl* control) {
  if (Status s = params.Validate(); !s.ok()) return s;
  if (!(params.signal() == world.signal_params())) {
    return Status::InvalidArgument("tx_power/frequency/wall_loss: differ from the world's signal map");
  }
  if (params.visit_radius != world.visit_radius()) {
    return Status::InvalidArgument("visit_radius: differs from the world's");
  }
  if (auto why = FindPatrolStrategy(params.patrol)->Unsupported(world.bundle().graph(), params.n)) {
    return Status::InvalidArgument("patrol: " + params.patrol + " " + *why);
  }
  Trial trial(world, params, sink, control);
  std::optional<TrialResult> r = trial.Run();
  if (!r) {
    return Status::Cancelled("stopped after step " + std::to_string(control->steps_done.load()) + " of " +
                             std::to_string(params.steps));
  }
  return std::move(*r);
}

}  // namespace vigil
