// Structural witnesses that no gain has a quadratic certificate (docs/paper-notes.md section 3,
// docs/lmi-derivations.md "witnesses"), in the layout's own terms.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/sensors.h"

namespace rampart::design {

/// An unobservable mode of (A, C) that the decrease condition cannot handle:
/// A v = lambda v, C v = 0, |lambda|^2 >= 1 - alpha. For A = I every v in null(C) is
/// one (the unmeasured states), and (A - L C) v = v for every L.
struct UndetectableMode {
  bool found = false;
  double eigenvalue_modulus = 0.0;
  Eigen::VectorXd mode;                 ///< unit vector, size n
  std::vector<int> unmeasured_states;   ///< states with no sensor (0-based)
  std::vector<int> support;             ///< states where |mode| > 1e-8 (0-based)
  std::string explanation;              ///< one readable paragraph
};
/// PBH test on the eigenvectors of A (real eigenvalues; exact for A = I, where it
/// returns e_j for the first unmeasured state j).
UndetectableMode FindUndetectableMode(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, double alpha,
                                      const model::Network& network);

/// A state in the region, its regime, and an unmeasured state j that decouples there:
/// column j of the Jacobian of F = x + f is e_j on a neighbourhood x +- t e_j inside the
/// region and the regime.
struct DecouplingWitness {
  int state = -1;                 ///< j, 0-based
  std::string kind;               ///< "queue tail", "ramp queue", "merge at capacity", ...
  Eigen::VectorXd x;              ///< the state (size n) [veh/m]
  model::Regime regime;
  std::string active_branches;    ///< the active branches of the nodes that read x_j
  std::string explanation;        ///< one readable paragraph
};

struct WitnessSearchOptions {
  /// Exhaustive regime search first (docs/lmi-derivations.md, "Witnesses: what the search
  /// guarantees"); sampling only for states whose enumeration exceeds the limit below.
  bool exhaustive = true;
  /// Largest number of branch patterns enumerated for one state (decoupling patterns on
  /// the nodes that read it, times the completions on their inputs and on the region's
  /// restricted nodes); beyond it the state falls back to sampling.
  long max_patterns_per_state = 1L << 20;
  int samples = 20000;
  unsigned seed = 7;
  /// Stop after this many distinct decoupled states.
  int max_witnesses = 50;
};

/// What the search established for one candidate state.
enum class WitnessOutcome {
  kWitness,               ///< a witness was found and verified by evaluating the model
  kNoDecouplingPattern,   ///< proved: no allowed branch pattern makes column j of J_F equal e_j
  kNoRealizablePattern,   ///< decoupling patterns exist, but no regime with one of them has
                          ///< an interior point in the region (one LP per regime, solved)
  kNotExhaustive,         ///< too many patterns: sampled, none found (no conclusion)
};
std::string ToString(WitnessOutcome o);

struct StateWitnessSearch {
  int state = -1;
  WitnessOutcome outcome = WitnessOutcome::kNotExhaustive;
  long patterns = 0;              ///< branch patterns on the nodes that read x_j
  long decoupling_patterns = 0;   ///< of which column j of J_F is e_j
  long regimes_checked = 0;       ///< LPs solved (decoupling pattern x completion)
};

/// Witnesses for the candidate states (0-based), at most one per state. For each state j,
/// exhaustively (options.exhaustive):
///  1. enumerate every allowed branch pattern of the nodes whose value depends on x_j
///     (directly or through other nodes) and keep those where df/dx_j = 0 (exact);
///  2. for each, enumerate the allowed branches of the nodes these read and of the nodes
///     whose branches the region restricts (and of their inputs), and solve the LP
///     max delta s.t. x in the box, x_j at least delta inside its bounds, every branch
///     inequality of those nodes satisfied by delta (rows scaled to unit norm);
///  3. delta > 0 gives a candidate x, accepted only after evaluating the model at x and
///     x +- t e_j (same regime, in the region, column j of J_F equal to e_j).
/// States beyond max_patterns_per_state (or all, when !exhaustive) are searched by line
/// scans and random samples. `report` (optional) gets one entry per candidate.
std::vector<DecouplingWitness> FindDecouplingWitnesses(const model::ActmModel& model,
                                                       const model::StepInputs& inputs,
                                                       const model::Region& region,
                                                       const std::vector<int>& candidates,
                                                       const WitnessSearchOptions& options = {},
                                                       std::vector<StateWitnessSearch>* report = nullptr);

}  // namespace rampart::design
