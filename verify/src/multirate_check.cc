// The certificate under multi-rate corrections (include/rampart/verify/multirate_check.h,
// docs/lmi-derivations.md "Multi-rate corrections").
#include "rampart/verify/multirate_check.h"

#include <optional>

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/random.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/linf_check.h"
#include "rampart/verify/projection.h"

namespace rampart::verify {

bool MultirateCheckOptions::IsValid(std::string* error) const {
  if (runs < 0 || steps < 1 || !(noise_std_veh_per_m >= 0.0) || !std::isfinite(noise_std_veh_per_m)) {
    if (error) *error = fmt::format("runs >= 0, steps >= 1 and a noise std >= 0 expected, got {}, {}, {}", runs, steps,
                                    noise_std_veh_per_m);
    return false;
  }
  return true;
}

MultirateCheck CheckMultirate(const model::Scenario& scenario, const model::GainFile& gains,
                              const model::SensorSchedule& schedule, const MultirateCheckOptions& o,
                              const CertificateRecheck& recheck) {
  const model::Network& net = scenario.network;
  const int n = net.NumStates(), p = static_cast<int>(gains.C.rows());
  schedule.Validate(p, "--sensor-periods", "--sensor-periods");
  std::string error;
  if (!o.IsValid(&error)) throw InputError("multi-rate check options", "", error);
  MultirateCheck out;
  out.certified_for_schedule = true;
  for (const std::vector<bool>& arrivals : schedule.ArrivalPatterns()) {
    model::GainFile masked = gains;
    for (int i = 0; i < p; ++i)
      if (!arrivals[i]) masked.L.col(i).setZero();
    const model::Certificate c = recheck(masked);
    PatternCheck pc;
    pc.arrivals = arrivals;
    pc.holds = c.holds;
    pc.required_margin = c.required_margin;
    pc.worst_max_eigenvalue = -INFINITY;
    for (const auto& b : c.blocks) pc.worst_max_eigenvalue = std::max(pc.worst_max_eigenvalue, b.max_eigenvalue);
    out.certified_for_schedule = out.certified_for_schedule && pc.holds;
    out.patterns.push_back(pc);
  }
  if (!out.certified_for_schedule) return out;

  // Runs: uncongested traffic, the observer corrected only at arrivals, projected.
  const model::ActmModel model(net);
  const LinfBound bound = LinfBound::FromGains(gains);
  Eigen::MatrixXd stacked(n + p, gains.Bw.cols());
  stacked << gains.Bw, gains.Dw;
  const Eigen::MatrixXd to_w = stacked.completeOrthogonalDecomposition().pseudoInverse();
  PNormBoxProjector projector(gains.P, Eigen::VectorXd::Zero(n), net.JamDensities());
  std::optional<model::GainSelector> selector;
  if (gains.schedule.present()) selector.emplace(gains.L, gains.region.upper, gains.schedule);
  const std::vector<int> idx = scenario.sensors.StateIndices(net);
  model::ProfileGeneratorSpec spec = scenario.generator;
  spec.bottlenecks.clear();
  spec.demand_peaks.clear();
  out.runs = o.runs;
  out.steps = o.steps;
  Eigen::VectorXd xhat(n), next(n), innovation(p), wt(p), stack(n + p), e(n);
  Eigen::MatrixXd gain_workspace(n, p);  // the fitted schedule's composed gain
  model::StepInputs step;
  for (int r = 0; r < o.runs; ++r) {
    const std::uint64_t seed = model::DeriveSeed(o.seed, 100 + r);
    const model::InputProfile in = model::GenerateInputProfile(net, spec, scenario.split_ratio, scenario.xi, o.steps, seed);
    const model::Simulation sim = model::Simulate(model, in, scenario.initial_state, nullptr);
    Eigen::MatrixXd cx(p, o.steps + 1);
    for (int i = 0; i < p; ++i) cx.row(i) = sim.states.row(idx[i]);
    Eigen::MatrixXd y = model::AggregateCausal(cx, schedule);
    model::Random noise(model::DeriveSeed(seed, 2));
    for (int k = 0; k <= o.steps; ++k)
      for (int i = 0; i < p; ++i)
        if (!std::isnan(y(i, k))) y(i, k) += o.noise_std_veh_per_m * noise.Normal();
    xhat = 0.5 * net.CriticalDensities();
    e = sim.states.col(0) - xhat;
    const double v0 = e.dot(gains.P * e);
    double w_sup = 0.0;
    bool covered = true;
    for (int k = 0; k <= o.steps; ++k) {
      in.Get(std::min(k, o.steps - 1), &step);
      covered = covered && model.InRegion(gains.region, sim.states.col(k), step) && model.InRegion(gains.region, xhat, step);
      if (!covered) break;
      e = sim.states.col(k) - xhat;
      const double ratio = (gains.Z * e).norm() / bound.Evaluate(k, v0, w_sup);
      ++out.covered_steps;
      out.worst_ratio = std::max(out.worst_ratio, ratio);
      if (ratio > 1.0 + 1e-9) ++out.violations;
      if (k == o.steps) break;
      for (int i = 0; i < p; ++i) {
        const bool arrives = !std::isnan(y(i, k));
        innovation[i] = arrives ? y(i, k) - xhat[idx[i]] : 0.0;
        wt[i] = arrives ? y(i, k) - sim.states(idx[i], k) : 0.0;  // noise + staleness
      }
      stack << Eigen::VectorXd::Zero(n), wt;
      const double w_norm = (to_w * stack).norm();
      w_sup = std::max(w_sup, w_norm);
      out.max_staleness_noise = std::max(out.max_staleness_noise, wt.norm());
      model.Step(xhat, step, next);
      // The schedule selects L0 on the region (model/gain_schedule.h): covered steps run it.
      next.noalias() += (selector ? selector->Select(xhat, &gain_workspace) : gains.L) * innovation;
      projector.Project(next);
      xhat = next;
    }
  }
  return out;
}

std::string MultirateCheck::FullReport() const {
  std::string out = fmt::format("Multi-rate corrections: {} arrival patterns over one hyperperiod\n", patterns.size());
  for (const auto& pc : patterns) {
    std::string who;
    for (size_t i = 0; i < pc.arrivals.size(); ++i)
      if (pc.arrivals[i]) who += fmt::format("{}y{}", who.empty() ? "" : ",", i + 1);
    out += fmt::format("  readings from {{{}}}: LMIs with L M {} (largest lambda_max {:.3e}, required <= {:.3e})\n",
                       who.empty() ? "none" : who, pc.holds ? "hold" : "FAIL", pc.worst_max_eigenvalue,
                       -pc.required_margin);
  }
  if (!certified_for_schedule) {
    out += "  not certified for this schedule: some arrival pattern has no decrease with the certificate's P,\n"
           "  so the certificate claims nothing for the multi-rate observer (exit 3)\n";
    return out;
  }
  out += fmt::format(
      "  certified for this schedule (a common Lyapunov function for every pattern); {} runs x {} steps of the\n"
      "  multi-rate observer: {} covered steps, worst |z| / zeta = {:.4f}, {} violations (max |w~|_2 = {:.3e})\n",
      runs, steps, covered_steps, worst_ratio, violations, max_staleness_noise);
  return out;
}

std::string MultirateCheck::ToJson() const {
  nlohmann::ordered_json j;
  j["format"] = "rampart-multirate-check";
  j["format_version"] = 1;
  nlohmann::ordered_json ps = nlohmann::ordered_json::array();
  for (const auto& pc : patterns)
    ps.push_back({{"arrivals", pc.arrivals}, {"holds", pc.holds}, {"worst_max_eigenvalue", pc.worst_max_eigenvalue},
                  {"required_margin", pc.required_margin}});
  j["patterns"] = ps;
  j["certified_for_schedule"] = certified_for_schedule;
  j["runs"] = runs;
  j["steps"] = steps;
  j["covered_steps"] = covered_steps;
  j["violations"] = violations;
  j["worst_ratio"] = worst_ratio;
  j["max_staleness_noise"] = max_staleness_noise;
  return j.dump(2) + "\n";
}

}  // namespace rampart::verify
