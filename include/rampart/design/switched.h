// The switched certificate: one P and one gain L, a rate per regime class
// (docs/lmi-derivations.md, "switched: one P, one L, a rate per regime class").
//
// Classes c = 0..K-1 are regions R_c (a box and allowed branches). For every pair of
// states x, xhat both in R_c the LMI of class c proves
//   V(e[k+1]) <= (1 - alpha_c) V(e[k]) + beta_c |w[k]|^2,   V = e' P e,
// with alpha_c < 1 (alpha_c <= 0 allows a growth of V by 1 - alpha_c per step). Along a
// run, B[0] = V(e[0]) and B[k+1] = min over the classes containing both x[k] and xhat[k]
// of (1 - alpha_c) B[k] + beta_c |w[k]|^2 bound V(e[k]) <= B[k], and |z[k]|^2 <= mu1 B[k].
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/design/design.h"
#include "rampart/design/gain_file.h"

namespace rampart::design {

/// One class as the design is given it.
struct SwitchedClassInput {
  std::string spec;               ///< "full", "uncongested" or a region file
  model::Region region;
  MultiplierStructure structure;  ///< BuildMultiplierStructure on `region`
  double alpha = 0.0;             ///< the rate asked for (class 0: the decay alpha > 0)
  bool allow_growth = true;       ///< a growth slack gamma_c >= 0 in the (e, e) block
};

struct SwitchedOptions {
  /// Objective: sum_c beta_c' + growth_weight * sum_c gamma_c' (normalised units, P' >= Z'Z).
  double growth_weight = 1e3;
  /// No growth slack: every class at exactly its asked rate (a refutation is then a proof
  /// that no P, L, multipliers of this form reach those rates).
  bool fixed_rates = false;
  /// Refinement passes after the first solve (docs/lmi-derivations.md, "switched"): the
  /// growth slack shaped by the previous P, so the rate loss is gamma_c itself.
  int refinements = 1;
  /// Objective weight of the growth slacks in the refinement passes (gamma_c is a rate there).
  double refined_growth_weight = 1e3;
  /// Two stages: design class 1 alone (the ordinary multiplier design at its alpha), then
  /// the rates of every class for that P and L (SolveSwitchedForGain).
  bool two_stage = false;
  /// How w is split into groups, each with its own gain beta_{c,g} in every class
  /// (docs/lmi-derivations.md, "Disturbance groups"): "single" (one ball: beta_c |w|^2, the
  /// form of every file before), "readings-process" or "per-channel" (model/gain_file.h,
  /// DisturbanceGroupMap). Needs the layout w = [process (n); readings (p)].
  std::string disturbance_groups = "single";
  /// The scale of each channel of w (q entries, >= 0): group g's gain enters the objective
  /// with the weight wbar_g^2 = sum of the squared scales of its channels (each raised to at
  /// least 1e-2 of the largest), normalised to sum 1. Empty: equal scales.
  Eigen::VectorXd channel_scale;
  std::string channel_scale_source = "equal";
  /// Progress lines (one per pass); may be empty.
  std::function<void(const std::string&)> progress;
};

/// Solves one SDP (normalised, mu1 = 1, then rescaled to options.mu1): common P', Y',
/// per class tau_c', beta_c', gamma_c' (if allowed),
///   LMI_c(P', Y', tau_c', -beta_c' I, -gamma_c' I) + m tr(P')/n I <= 0,
///   Z'Z - P' + m tr(P')/n I <= 0,
/// and writes the certified rate alpha_c - gamma_c / lambda_min(P) of each class into the
/// gain file (formulation "switched"), rechecked from the stored numbers. `base` gives C,
/// Bw, Dw, Z (its structure is ignored). `gains` is filled only when certified.
DesignSummary SolveSwitched(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                            const DesignOptions& options, const SwitchedOptions& switched, GainFile* gains,
                            CompiledLmiProgram* exported = nullptr);

/// Two stages (docs/lmi-derivations.md, "switched", "Two stages"): the P and L of `gain`
/// (a certified gain file, in practice the multiplier design of class 1) are kept, and each
/// class gets the best rate for them, from one small SDP per class over tau_c, beta_c' and a
/// free gamma_c (no P, Y variables):
///   min w gamma_c + beta_c'  s.t.  LMI_c(P', Y', tau_c, -beta_c' I, -gamma_c P') + m tr(P')/n I <= 0,
/// P' = mu1 P, Y' = P' L; the rate is alpha_c - gamma_c (gamma_c = 0 for a class without
/// growth slack). The gain file is rechecked like SolveSwitched's. The observer is the one
/// of `gain`, unchanged.
DesignSummary SolveSwitchedForGain(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                                   const GainFile& gain, const DesignOptions& options, const SwitchedOptions& switched,
                                   GainFile* gains);

/// The recheck of a switched gain file from its stored numbers (Y := P L), with each
/// class's branch geometry derived from the file's scenario and region (it must equal the
/// stored one; DeriveClassStructures): P > 0, every
/// class LMI at its stored alpha_c, beta_c, multipliers and branch geometry with
/// lambda_max <= -margin_factor lambda_min(P), the output LMI Z'Z/mu1 - P, and class 0
/// consistent with the top-level alpha, mu0 (beta_0 <= alpha mu0) and region.
Certificate RecheckSwitchedCertificate(const GainFile& gains);
/// The same with the branch geometry of each class given (for example rebuilt from the
/// scenario and the class's region instead of read from the file): one per class.
Certificate RecheckSwitchedCertificate(const GainFile& gains, const std::vector<MultiplierStructure>& structures);

/// The branch geometry of every class rebuilt from the file's scenario (network, split
/// ratios, xi) and the class's stored region. Throws rampart::InputError without a scenario.
std::vector<MultiplierStructure> DeriveClassStructures(const GainFile& gains);

/// The bound along a run (the recursion of the file comment) is part of the gain-file
/// format, model/gain_file.h.
using model::SwitchedBound;

}  // namespace rampart::design
