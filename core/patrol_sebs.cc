// SEBS: the State Exchange Bayesian Strategy (Portugal & Rocha 2013), in the
// form patrolling_sim implements and SPEC section 1 states:
//
//   gain(n) = idleness(n) / max(edge_cost(v, n), edge_min)
//   p(n)    = G1 exp(ln(1/G1) / G2 * gain(n))   if gain(n) < G2, else 1
//   p(n)   *= 2^(R - c) / (2^R - 1)             if c > 0 other robots intend n
//   next    = argmax p, ties broken uniformly at random
//
// A node with one neighbour goes there directly (no random draw).
#include <cmath>
#include <limits>
#include <vector>

#include "core/patrol_strategy.h"

namespace vigil {

namespace {

// SEBS's constants for one choice, computed once instead of per neighbour
// (a log and two exp2 per neighbour were most of an arrival's cost). Each
// is the same expression SebsProbability evaluates, so the same value.
struct SebsTerms {
  double rate;     // ln(1/G1) / G2
  double two_r;    // 2^R - 1
};

SebsTerms Terms(int team_size, const TrialParams& p) {
  // The last parameters seen by this thread: a sweep's trials share them,
  // so the log is taken once per thread, not once per arrival.
  thread_local double g1 = std::numeric_limits<double>::quiet_NaN(), g2 = g1, rate = 0;
  thread_local int r = -1;
  thread_local double two_r = 0;
  if (!(p.g1 == g1 && p.g2 == g2)) {
    rate = std::log(1.0 / p.g1) / p.g2;
    g1 = p.g1;
    g2 = p.g2;
  }
  if (team_size != r) {
    two_r = std::exp2(static_cast<double>(team_size)) - 1.0;
    r = team_size;
  }
  return {rate, two_r};
}

double Probability(double gain, int others_intending, int team_size, const SebsTerms& k, const TrialParams& p) {
  double prob = gain < p.g2 ? p.g1 * std::exp(k.rate * gain) : 1.0;
  if (others_intending > 0) {
    // 2^(R-c) / (2^R - 1), computed as a ratio so large teams do not overflow.
    const double r = team_size, c = others_intending;
    prob *= std::exp2(r - c) / k.two_r;
  }
  return prob;
}

}  // namespace

double SebsProbability(double gain, int others_intending, int team_size, const TrialParams& p) {
  return Probability(gain, others_intending, team_size, Terms(team_size, p), p);
}

namespace {

class Sebs final : public PatrolStrategy {
 public:
  int ChooseNext(const PatrolView& view, Rng& rng) const override {
    const auto& edges = view.graph->nodes[view.at].edges;
    if (edges.size() == 1) return edges[0].to;
    const TrialParams& p = *view.params;
    const SebsTerms terms = Terms(view.team_size, p);
    double best = -1;
    int ties = 0;
    int choice = edges[0].to;
    // One pass with reservoir tie-breaking: the k-th tie replaces the choice
    // with probability 1/k, which picks uniformly among all ties.
    for (const PatrolEdge& e : edges) {
      const double gain = view.idleness[e.to] / std::max<double>(e.cost_px, p.edge_min);
      const double prob = Probability(gain, view.intended[e.to], view.team_size, terms, p);
      if (prob > best) {
        best = prob;
        choice = e.to;
        ties = 1;
      } else if (prob == best) {
        ++ties;
        if (rng.Below(ties) == 0) choice = e.to;
      }
    }
    return choice;
  }
};

}  // namespace

const PatrolStrategy& SebsPatrol() {
  static const Sebs instance;
  return instance;
}

}  // namespace vigil
