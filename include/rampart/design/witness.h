// Structural witnesses that no gain has a quadratic certificate (NOTES.md section 3,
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
  int samples = 20000;
  unsigned seed = 7;
  /// Stop after this many distinct decoupled states.
  int max_witnesses = 50;
};

/// Line scans (the other states at a fixed fraction of their box, the candidate swept)
/// then random samples of the region (uniform, free-flow-biased and congestion-biased per
/// coordinate); returns one witness per decoupled state in `candidates`.
std::vector<DecouplingWitness> FindDecouplingWitnesses(const model::ActmModel& model,
                                                       const model::StepInputs& inputs,
                                                       const model::Region& region,
                                                       const std::vector<int>& candidates,
                                                       const WitnessSearchOptions& options = {});

}  // namespace rampart::design
