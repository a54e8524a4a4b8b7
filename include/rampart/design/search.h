// The outer search over (alpha, log10 mu0) around the convex subproblem of Theorem 1
// (NLopt; docs/lmi-derivations.md "search"). Each evaluation solves
//   min mu0 mu1 + mu2  over P, Y, eps (or tau), mu1, mu2  at fixed (alpha, mu0);
// an infeasible or unverified evaluation is flagged and gets a large penalty.
// docs/paper-notes.md section 2 shows mu does not depend on mu0 (homogeneity): the table shows it.
#pragma once

#include <string>
#include <vector>

#include "rampart/design/design.h"

namespace rampart::design {

struct SearchOptions {
  double alpha_min = 1e-3;
  double alpha_max = 0.999;
  double log10_mu0_min = -3.0;
  double log10_mu0_max = 3.0;
  double initial_alpha = 0.05;
  double initial_log10_mu0 = 0.0;
  /// Coarse alpha grid (at log10 mu0 = initial) that seeds NLopt with a feasible point.
  int grid_points = 8;
  int max_evaluations = 40;          ///< NLopt evaluations after the grid
  std::string algorithm = "LN_BOBYQA";  ///< or "LN_COBYLA"
  double infeasible_penalty = 1e6;   ///< objective of an infeasible evaluation
  bool progress = true;              ///< one line per evaluation on stderr
  bool IsValid(std::string* error) const;
};

struct SearchEvaluation {
  int index = 0;             ///< 1-based
  std::string phase;         ///< "grid" or the NLopt algorithm
  double alpha = 0.0;
  double mu0 = 0.0;
  double mu = 0.0;           ///< 0 when not certified
  double mu1 = 0.0;
  bool feasible = false;     ///< solved and the recheck holds
  std::string status;        ///< DesignStatus name
  double seconds = 0.0;
};

struct SearchSummary {
  std::vector<SearchEvaluation> evaluations;
  bool found = false;
  double best_alpha = 0.0;
  double best_mu0 = 0.0;
  double best_mu = 0.0;
  double fixed_alpha = 0.05;   ///< the paper's constants, for comparison
  double fixed_mu = 0.0;       ///< 0 when the fixed constants are infeasible
  double seconds = 0.0;
  std::string nlopt_result;
  /// The spread of mu over the evaluations within 1 % of best_alpha (relative).
  double mu0_flatness = 0.0;
  std::string Table() const;
  std::string Csv() const;
  std::string BriefReport() const;
};

/// Runs the search. `base` gives the formulation, margins and backend.
SearchSummary SearchAlphaMu0(const ObserverProblem& problem, const DesignOptions& base,
                             const SearchOptions& options);

}  // namespace rampart::design
