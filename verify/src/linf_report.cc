// The L-infinity bound of a gain file, the options of a verification campaign and its
// summary's reports (include/rampart/verify/linf_check.h, docs/verification.md).
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/gain_file.h"
#include "rampart/verify/linf_check.h"
#include "rampart/io/enum_names.h"

namespace rampart::verify {

LinfBound LinfBound::FromGains(const model::GainFile& gains) {
  LinfBound b;
  b.alpha = gains.alpha;
  b.mu1 = gains.mu1;
  b.mu_squared = gains.mu0 * gains.mu1 + gains.mu2;
  b.P = gains.P;
  b.Z = gains.Z;
  return b;
}

double LinfBound::Evaluate(int k, double v0, double w_sup) const {
  return std::sqrt(mu1 * std::pow(1.0 - alpha, k) * v0 + mu_squared * w_sup * w_sup);
}

std::string ToString(DisturbanceKind kind) {
  return kind == DisturbanceKind::kRandom ? "random" : "bang-bang";
}

std::string ToString(InputMode mode) { return mode == InputMode::kUniform ? "uniform" : "generator"; }

constexpr io::EnumName<ObserverProjection> kObserverProjectionNames[] = {
    {ObserverProjection::kNone, "none"}, {ObserverProjection::kPhysicalBox, "physical-box"},
    {ObserverProjection::kRegionBox, "region-box"}};

std::string ToString(ObserverProjection projection) { return io::NameOf(projection, kObserverProjectionNames); }

bool VerifyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (runs < 1) return fail(fmt::format("runs must be >= 1, got {}", runs));
  if (first_run < 0 || first_run > std::numeric_limits<int>::max() - runs)
    return fail(fmt::format("first_run must be in [0, INT_MAX - runs], got {}", first_run));
  if (steps < 0) return fail(fmt::format("steps must be >= 0, got {}", steps));
  if (!(disturbance_bound >= 0.0) || !std::isfinite(disturbance_bound))
    return fail(fmt::format("disturbance bound must be >= 0, got {}", disturbance_bound));
  if (!(bang_bang_share >= 0.0 && bang_bang_share <= 1.0))
    return fail(fmt::format("bang_bang_share must be in [0, 1], got {}", bang_bang_share));
  if (threads < 0) return fail(fmt::format("threads must be >= 0, got {}", threads));
  if (!(ratio_tolerance >= 0.0)) return fail("ratio_tolerance must be >= 0");
  if (hold_min_steps < 1 || hold_max_steps < hold_min_steps)
    return fail(fmt::format("hold steps must satisfy 1 <= min <= max, got [{}, {}]", hold_min_steps,
                            hold_max_steps));
  if (!(demand_max_fraction >= 0.0 && demand_max_fraction <= 1.0))
    return fail(fmt::format("demand_max_fraction must be in [0, 1], got {}", demand_max_fraction));
  if (!(exit_capacity_min_fraction >= 0.0 && exit_capacity_min_fraction <= 1.0))
    return fail(fmt::format("exit_capacity_min_fraction must be in [0, 1], got {}",
                            exit_capacity_min_fraction));
  if (input_mode == InputMode::kGenerator) {
    std::string e;
    if (!generator.IsValid(&e)) return fail("generator: " + e);
  }
  for (int r : trace_runs)
    if (r < 0 || r >= runs) return fail(fmt::format("trace run {} is not in [0, {})", r, runs));
  return true;
}

double VerifySummary::ShareOfRunsLeavingRegion() const {
  return options.runs <= 0 ? 0.0 : static_cast<double>(runs_left_region) / options.runs;
}

void VerifySummary::AddShardTotals(const VerifySummary& b) {
  if (b.covered_steps > 0 && b.worst_run >= 0 && (b.worst_ratio > worst_ratio || worst_run < 0)) {
    worst_ratio = b.worst_ratio;
    worst_run = b.worst_run;
    worst_step = b.worst_step;
  }
  violations += b.violations;
  runs_with_violation += b.runs_with_violation;
  covered_steps += b.covered_steps;
  uncovered_steps += b.uncovered_steps;
  runs_left_region += b.runs_left_region;
  runs_true_state_left += b.runs_true_state_left;
  uncovered_worst_ratio = std::max(uncovered_worst_ratio, b.uncovered_worst_ratio);
  uncovered_violations += b.uncovered_violations;
  projected_steps += b.projected_steps;
  projection_expansions += b.projection_expansions;
  options.runs += b.options.runs;
}

void VerifySummary::SetVerdictMessage() {
  message = has_violation() ? fmt::format("VIOLATED: {} in-region steps exceed the certificate's bound", violations)
                            : (covered_steps == 0 ? "no step stayed in the region: nothing was tested"
                                                  : "no in-region violation");
}

double VerifySummary::ShareOfUncoveredSteps() const {
  const double total = static_cast<double>(covered_steps + uncovered_steps);
  return total == 0.0 ? 0.0 : uncovered_steps / total;
}

std::string VerifySummary::BriefReport() const {
  return fmt::format(
      "verify: {} runs x {} steps, worst |z|/zeta = {:.4f} (run {}, step {}), {} violations in "
      "region; {:.1f}% of runs left the region ({:.1f}% of steps uncovered), {:.2f} s on {} threads",
      options.runs, options.steps, worst_ratio, worst_run + 1, worst_step, violations,
      100.0 * ShareOfRunsLeavingRegion(), 100.0 * ShareOfUncoveredSteps(), seconds, threads_used);
}

std::string VerifySummary::FullReport() const {
  std::string out = fmt::format(
      "Randomized L-infinity verification\n"
      "  certificate        formulation '{}', region '{}', mu = {:.6g}, alpha = {:.6g}\n"
      "  bound              |z[k]| <= sqrt(mu1 (1-alpha)^k e0'P e0 + mu^2 max_(j<=k) |w[j]|^2)\n"
      "  runs               {} x {} steps, seed {}, disturbance bound W = {:.6g} ({:.0f}% bang-bang){}\n"
      "  inputs             {}\n"
      "  observer           {}\n"
      "  in region (covered steps: the run stayed in the region from step 0)\n"
      "    steps            {}\n"
      "    worst |z|/zeta   {:.6f} (run {}, step {})\n"
      "    violations       {} in {} runs\n"
      "  outside (steps at or after a run first left the region; the certificate says nothing)\n"
      "    runs that left   {} ({:.2f}%; {} because the true state left, {} the estimate alone)\n"
      "    steps            {} ({:.2f}% of all steps)\n"
      "    worst |z|/zeta   {:.6f}, {} steps above the bound\n"
      "  time               {:.3f} s on {} threads\n"
      "  verdict            {}\n",
      gains_formulation, region_name, mu, alpha, options.runs, options.steps, options.seed,
      options.disturbance_bound, 100.0 * options.bang_bang_share,
      true_state_projected ? ",\n                     true state kept in [0, rho_m] (effective |w'| <= |w|)" : "",
      options.input_mode == InputMode::kGenerator
          ? std::string("the scenario's profile generator, reseeded per run")
          : fmt::format("uniform: demands in [0, {:.2f} cap], exit capacities in [{:.2f} cap, cap], "
                        "held {}..{} steps",
                        options.demand_max_fraction, options.exit_capacity_min_fraction,
                        options.hold_min_steps, options.hold_max_steps),
      options.observer_projection == ObserverProjection::kNone
          ? std::string("xhat+ = F(xhat) + L (y - C xhat) (no projection)")
          : fmt::format("projected onto the {} in the P-norm: {} steps projected, {} increased V "
                        "(expected 0)",
                        options.observer_projection == ObserverProjection::kPhysicalBox
                            ? "physical box [0, rho_m]"
                            : "region's box",
                        projected_steps, projection_expansions),
      covered_steps, worst_ratio, worst_run + 1, worst_step, violations, runs_with_violation,
      runs_left_region, 100.0 * ShareOfRunsLeavingRegion(), runs_true_state_left,
      runs_left_region - runs_true_state_left, uncovered_steps,
      100.0 * ShareOfUncoveredSteps(), uncovered_worst_ratio, uncovered_violations, seconds,
      threads_used, message);
  if (gains_formulation == "switched" && covered_steps > 0) {
    // docs/verification.md, "Switched certificates".
    const int64_t total = covered_steps + uncovered_steps;
    out += fmt::format(
        "  switched bound     coverage {:.2f}% of steps ({} of {}); per-cell bound max_i sqrt(B (P^-1)_ii): "
        "mean {:.3f} veh/km, largest {:.3f} veh/km; actual max_i |e_i|: mean {:.3f} veh/km\n",
        100.0 * covered_steps / std::max<int64_t>(1, total), covered_steps, total, 1e3 * cell_bound_sum / covered_steps,
        1e3 * cell_bound_max, 1e3 * cell_error_sum / covered_steps);
    std::string used;
    for (size_t c = 0; c < class_steps.size(); ++c) used += fmt::format("{}class {}: {}", c ? ", " : "", c + 1, class_steps[c]);
    out += "  class updates      " + used + "\n";
  }
  return out;
}

std::string VerifySummary::ToJson(bool include_timing) const {
  nlohmann::json j;
  j["format"] = "rampart-verify-report";
  j["version"] = 1;
  j["formulation"] = gains_formulation;
  j["region"] = region_name;
  j["mu"] = mu;
  j["alpha"] = alpha;
  j["options"] = {{"runs", options.runs},
                  {"steps", options.steps},
                  {"seed", options.seed},
                  {"input_mode", ToString(options.input_mode)},
                  {"disturbance_bound", options.disturbance_bound},
                  {"bang_bang_share", options.bang_bang_share},
                  {"ratio_tolerance", options.ratio_tolerance},
                  {"hold_min_steps", options.hold_min_steps},
                  {"hold_max_steps", options.hold_max_steps},
                  {"demand_max_fraction", options.demand_max_fraction},
                  {"exit_capacity_min_fraction", options.exit_capacity_min_fraction},
                  {"true_state_projected", true_state_projected},
                  {"observer_projection", ToString(options.observer_projection)}};
  j["worst_ratio"] = worst_ratio;
  j["worst_run"] = worst_run + 1;
  j["worst_step"] = worst_step;
  j["violations"] = violations;
  j["runs_with_violation"] = runs_with_violation;
  j["covered_steps"] = covered_steps;
  j["uncovered_steps"] = uncovered_steps;
  j["runs_left_region"] = runs_left_region;
  j["runs_true_state_left"] = runs_true_state_left;
  j["share_runs_left_region"] = ShareOfRunsLeavingRegion();
  j["share_uncovered_steps"] = ShareOfUncoveredSteps();
  j["uncovered_worst_ratio"] = uncovered_worst_ratio;
  j["uncovered_violations"] = uncovered_violations;
  j["projected_steps"] = projected_steps;
  j["projection_expansions"] = projection_expansions;
  j["verdict"] = has_violation() ? "violated" : "no violation";
  if (gains_formulation == "switched") {
    const int64_t total = covered_steps + uncovered_steps;
    j["coverage"] = total > 0 ? static_cast<double>(covered_steps) / total : 0.0;
    j["class_steps"] = class_steps;
    j["cell_bound_mean_veh_per_km"] = covered_steps > 0 ? 1e3 * cell_bound_sum / covered_steps : 0.0;
    j["cell_bound_max_veh_per_km"] = 1e3 * cell_bound_max;
    j["cell_error_mean_veh_per_km"] = covered_steps > 0 ? 1e3 * cell_error_sum / covered_steps : 0.0;
  }
  nlohmann::json runs_json = nlohmann::json::array();
  for (const RunResult& r : runs) {
    runs_json.push_back({{"run", r.run + 1},
                         {"seed", r.seed},
                         {"disturbance", ToString(r.disturbance)},
                         {"worst_ratio", r.worst_ratio},
                         {"worst_step", r.worst_step},
                         {"violations", r.violations},
                         {"covered_steps", r.covered_steps},
                         {"uncovered_steps", r.uncovered_steps},
                         {"first_exit_step", r.first_exit_step},
                         {"true_state_left", r.true_state_left},
                         {"uncovered_in_region_steps", r.uncovered_in_region_steps},
                         {"uncovered_worst_ratio", r.uncovered_worst_ratio},
                         {"uncovered_violations", r.uncovered_violations},
                         {"initial_v", r.initial_v},
                         {"final_error_norm", r.final_error_norm}});
  }
  j["runs"] = runs_json;
  if (include_timing) j["timing"] = {{"seconds", seconds}, {"threads", threads_used}};
  return j.dump(2);
}

}  // namespace rampart::verify
