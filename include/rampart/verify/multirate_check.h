// What a certificate claims for multi-rate, causal corrections, and its check
// (docs/lmi-derivations.md, "Multi-rate corrections"; model/multirate.h).
//
// With readings that arrive only at some steps, the observer applies the columns of L
// of the sensors whose new reading arrived at step k (mask M_k = diag(m_k)):
//   xhat[k+1] = F(xhat[k], u[k]) + L M_k (y[k] - C xhat[k]),
// and a reading is an interval mean, y_i[k] = C_i x[k] + wt_i[k], where wt_i[k] = w_i +
// C_i (xbar_interval - x[k]) carries the reading noise and the staleness of the mean.
// The error system is switched, e[k+1] = (A - L M_k C) e + Delta f + (Bw - L M_k Dw) w~,
// and LMI 1 of mode M is LMI 1 with Y replaced by Y M (it is affine in Y). If LMI 1
// holds with the certificate's P for every arrival pattern of the schedule, V = e'P e
// is a common Lyapunov function, (D) holds at every step with w~ = [0; M_k wt[k]] and
// the bound |z[k]|^2 <= mu1 (1 - alpha)^k V[0] + mu^2 max_j |w~[j]|^2 follows as before.
// If some pattern fails, the certificate claims nothing for this schedule.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/multirate.h"
#include "rampart/model/scenario.h"

namespace rampart::verify {

struct PatternCheck {
  std::vector<bool> arrivals;  ///< p flags: sensors whose reading arrives
  bool holds = false;          ///< LMI 1 and LMI 2 with L M hold (the recheck)
  double worst_max_eigenvalue = 0.0;  ///< largest lambda_max over the blocks
  double required_margin = 0.0;
};

struct MultirateCheckOptions {
  int runs = 20;
  int steps = 1500;
  std::uint64_t seed = 1;
  double noise_std_veh_per_m = 1e-3;  ///< reading noise (one reading)
  bool IsValid(std::string* error) const;
};

struct MultirateCheck {
  std::vector<PatternCheck> patterns;
  bool certified_for_schedule = false;  ///< every pattern holds
  // Simulated runs of the multi-rate observer against the claimed bound (uncongested
  // traffic of the scenario's generator without episodes, the observer projected
  // onto [0, rho_m] in the P-norm).
  int runs = 0, steps = 0;
  long long covered_steps = 0, violations = 0;
  double worst_ratio = 0.0;  ///< max |z| / zeta over covered steps
  double max_staleness_noise = 0.0;  ///< max |w~|_2 seen
  [[nodiscard]] bool has_violation() const { return violations > 0; }
  std::string FullReport() const;
  std::string ToJson() const;
};

/// The certificate recheck of a gain file from its stored numbers: the caller passes
/// rampart::design's RecheckCertificate (verify does not link the design module).
using CertificateRecheck = std::function<model::Certificate(const model::GainFile&)>;

/// Checks every arrival pattern of `schedule` (`recheck` of the gains with L M) and, when
/// the schedule is certified, runs `options.runs` simulations checking the bound with the
/// measured w~. Throws rampart::InputError for a schedule of another size or bad options.
MultirateCheck CheckMultirate(const model::Scenario& scenario, const model::GainFile& gains,
                              const model::SensorSchedule& schedule, const MultirateCheckOptions& options,
                              const CertificateRecheck& recheck);

}  // namespace rampart::verify
