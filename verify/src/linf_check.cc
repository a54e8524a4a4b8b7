// Randomized L-infinity verification (docs/verification.md, "Randomized
// L-infinity runs"; the bound is docs/paper-notes.md section 2, Theorem 1 as derived).
#include "rampart/verify/linf_check.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/gain_file.h"
#include "rampart/model/random.h"
#include "rampart/verify/lipschitz.h"
#include "rampart/verify/projection.h"
#include "region_sampler.h"
#include "worker_threads.h"

namespace rampart::verify {

uint64_t RunSeed(uint64_t seed, int run) {
  // SplitMix64 (Steele, Lea, Flood 2014) applied twice: a well-mixed stream per run.
  auto mix = [](uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  return mix(mix(seed) ^ (static_cast<uint64_t>(run) * 0xD1B54A32D192ED03ull));
}

namespace {

/// Shared, read-only data of all runs.
struct Shared {
  const model::ActmModel* model;
  const model::GainFile* gains;
  const model::StepInputs* nominal;
  const VerifyOptions* options;
  LinfBound bound;
  Eigen::VectorXd u_max;
  std::vector<int> demand_inputs, exit_inputs;  // indices into u
  bool needs_graph;       // the region restricts branches: InRegion needs the min graph
  bool project;            // clamp the true state, with the effective disturbance
  Eigen::VectorXd jam;     // upper corner of the invariant box
  Eigen::VectorXd projection_lower, projection_upper;  // the observer's box (if projected)
  bool switched = false;   // formulation "switched": the bound is the class recursion
  model::SwitchedBound switched_bound;
  /// The gain file's schedule (model/gain_schedule.h): on the region it selects L0, so the
  /// steps the check covers (both states in the region) run the certified gain.
  std::optional<model::GainSelector> selector;
};

/// Workspaces of one thread.
struct Worker {
  Eigen::VectorXd x, xhat, x_next, xhat_next, e, z, w, w_applied, y, innovation, values;
  Eigen::VectorXd xi, diff, p_diff;                // projected observer: xi and buffers
  Eigen::MatrixXd gain_workspace;                  // the fitted schedule's composed gain
  std::unique_ptr<PNormBoxProjector> projector;    // null for the plain observer
  model::Regime regime;
  model::StepInputs inputs;
  model::MinGraph graph;
  std::vector<int> hold_left;
  model::InputProfile profile;
  std::vector<char> applicable;  // switched: classes containing both x[k] and xhat[k]
};

void RedrawInput(const Shared& sh, Worker& wk, model::Random& rng, int index) {
  const VerifyOptions& o = *sh.options;
  const bool is_exit = index == 1 || std::find(sh.exit_inputs.begin(), sh.exit_inputs.end(), index) !=
                                         sh.exit_inputs.end();
  const double cap = sh.u_max[index];
  wk.inputs.u[index] = is_exit ? cap * (o.exit_capacity_min_fraction +
                                        (1.0 - o.exit_capacity_min_fraction) * rng.Uniform())
                               : cap * o.demand_max_fraction * rng.Uniform();
  const int span = o.hold_max_steps - o.hold_min_steps + 1;
  wk.hold_left[index] = o.hold_min_steps + std::min(span - 1, static_cast<int>(rng.Uniform() * span));
}

// The disturbance w[k], |w[k]|_2 <= W: bang-bang (held a random number of steps) or
// uniform in the ball.
void DrawDisturbance(bool bang, double wmax, model::Random* random, int* bang_hold_inout, Eigen::VectorXd* w_out) {
  model::Random& rng = *random;
  int& bang_hold = *bang_hold_inout;
  Eigen::VectorXd& w = *w_out;
  const int q = static_cast<int>(w.size());
  if (bang) {
    if (bang_hold <= 0) {
      for (int i = 0; i < q; ++i) w[i] = rng.Uniform() < 0.5 ? 1.0 : -1.0;
      w *= q > 0 ? wmax / std::sqrt(static_cast<double>(q)) : 0.0;
      bang_hold = 1 + std::min(99, static_cast<int>(rng.Uniform() * 100.0));
    }
    --bang_hold;
  } else {
    for (int i = 0; i < q; ++i) w[i] = rng.Normal();
    const double norm = w.norm();
    const double radius = wmax * rng.Uniform();
    if (norm > 0.0) w *= radius / norm;
  }
}

// One step of the true model and of the observer (both use w[k]), the true state clamped
// to the box and the observer projected when asked.
void StepTrueAndObserver(const Shared& sh, Worker& wk, RunResult* result) {
  const model::GainFile& g = *sh.gains;
  const model::ActmModel& model = *sh.model;
  const int n = model.num_states();
  wk.y.noalias() = g.C * wk.x;
  wk.y.noalias() += g.Dw * wk.w;
  wk.innovation = wk.y;
  wk.innovation.noalias() -= g.C * wk.xhat;
  model.Step(wk.xhat, wk.inputs, wk.xhat_next);
  const Eigen::MatrixXd& gain = sh.selector ? sh.selector->Select(wk.xhat, &wk.gain_workspace) : g.L;
  wk.xhat_next.noalias() += gain * wk.innovation;
  model.Step(wk.x, wk.inputs, wk.x_next);
  wk.x_next.noalias() += g.Bw * wk.w;
  if (wk.projector) {
    // Projected observer: xhat[k+1] = Pi_P(xi). Checked: with x[k+1] in the box the
    // projection does not increase V(x[k+1] - xhat[k+1]) (done after x[k+1] below).
    wk.xi = wk.xhat_next;
  }
  if (sh.project) {
    // x[k+1] = F + w_1 clamped to the box: the applied change becomes w'_1.
    wk.w_applied = wk.w;
    for (int i = 0; i < n; ++i) {
      const double clamped = std::clamp(wk.x_next[i], 0.0, sh.jam[i]);
      wk.w_applied[i] += clamped - wk.x_next[i];
      wk.x_next[i] = clamped;
    }
  }
  if (wk.projector && wk.projector->Project(wk.xhat_next)) {
    ++result->projected_steps;
    bool x_in_box = true;
    for (int i = 0; i < n && x_in_box; ++i)
      x_in_box = wk.x_next[i] >= sh.projection_lower[i] && wk.x_next[i] <= sh.projection_upper[i];
    if (x_in_box) {
      wk.diff = wk.x_next - wk.xhat_next;
      wk.p_diff.noalias() = g.P * wk.diff;
      const double v_projected = wk.diff.dot(wk.p_diff);
      wk.diff = wk.x_next - wk.xi;
      wk.p_diff.noalias() = g.P * wk.diff;
      const double v_unprojected = wk.diff.dot(wk.p_diff);
      if (v_projected > (1.0 + 1e-9) * v_unprojected + 1e-300) ++result->projection_expansions;
    }
  }
}

// Region membership of both trajectories at this step's inputs (*x_in_out: of the true
// state alone). Switched: wk.applicable, the classes containing both.
bool BothInRegion(const Shared& sh, Worker& wk, bool* x_in_out) {
  // (With no branch restriction the graph is not consulted: a box test.)
  const model::GainFile& g = *sh.gains;
  bool in_region = false;
  bool& x_in = *x_in_out;
  x_in = false;
  if (sh.switched) {
    const int num_classes = sh.switched_bound.num_classes();
    // A class applies when it contains both states (its LMI holds for every such pair).
    for (int c = 0; c < num_classes; ++c) {
      const model::Region& region = g.classes[c].region;
      const bool xc = InRegionWithGraph(region, wk.graph, wk.x, &wk.values, &wk.regime);
      x_in = x_in || xc;
      wk.applicable[c] = xc && InRegionWithGraph(region, wk.graph, wk.xhat, &wk.values, &wk.regime);
      in_region = in_region || wk.applicable[c];
    }
  } else {
    x_in = InRegionWithGraph(g.region, wk.graph, wk.x, &wk.values, &wk.regime);
    in_region = x_in && InRegionWithGraph(g.region, wk.graph, wk.xhat, &wk.values, &wk.regime);
  }
  return in_region;
}

// Switched: the largest per-cell bound at B = bound_v and the largest |e_i|.
void LargestCellBoundAndError(const model::SwitchedBound& sb, double bound_v, const Eigen::VectorXd& e, double* cell,
                              double* err) {
  for (int i = 0; i < static_cast<int>(e.size()); ++i) {
    *cell = std::max(*cell, sb.CellBound(bound_v, i));
    *err = std::max(*err, std::abs(e[i]));
  }
}

// Step k of the traced run.
void RecordTraceStep(const Shared& sh, const Worker& wk, int k, double z_norm, double zeta, bool covered,
                     double bound_v, RunTrace* trace) {
  const model::SwitchedBound& sb = sh.switched_bound;
  trace->x.col(k) = wk.x;
  trace->xhat.col(k) = wk.xhat;
  trace->z_norm[k] = z_norm;
  trace->zeta[k] = zeta;
  trace->covered[k] = covered ? 1 : 0;
  if (sh.switched) {
    double cell = 0.0, err = 0.0;
    LargestCellBoundAndError(sb, bound_v, wk.e, &cell, &err);
    trace->cell_bound[k] = covered ? cell : std::numeric_limits<double>::quiet_NaN();
    trace->cell_error[k] = err;
  }
}

// The inputs of step k + 1: the generated profile, or the held random inputs redrawn.
void NextInputs(const Shared& sh, Worker& wk, int k, model::Random* random) {
  const VerifyOptions& o = *sh.options;
  const model::ActmModel& model = *sh.model;
  model::Random& rng = *random;
  const int K = o.steps;
  const bool generated = o.input_mode == InputMode::kGenerator;
  bool changed = false;
  if (generated) {
    if (k + 1 < K) {
      wk.profile.Get(k + 1, &wk.inputs);
      changed = true;
    }
  } else {
    for (int i = 0; i < model.num_inputs(); ++i)
      if (--wk.hold_left[i] <= 0) {
        RedrawInput(sh, wk, rng, i);
        changed = true;
      }
  }
  if (changed && sh.needs_graph) model.UpdateMinGraph(wk.inputs, &wk.graph);
}

void RunOne(const Shared& sh, Worker& wk, int run, RunResult* result, RunTrace* trace) {
  const VerifyOptions& o = *sh.options;
  const model::GainFile& g = *sh.gains;
  const model::ActmModel& model = *sh.model;
  const int n = model.num_states();
  const int K = o.steps;
  result->run = run;
  result->seed = RunSeed(o.seed, run);
  // model::Random: portable draws (the same report with any standard library).
  model::Random rng(result->seed);
  // Disturbance kind: spread the bang-bang runs evenly over the run indices.
  const bool bang = std::floor((run + 1) * o.bang_bang_share) > std::floor(run * o.bang_bang_share);
  result->disturbance = bang ? DisturbanceKind::kBangBang : DisturbanceKind::kRandom;

  const bool generated = o.input_mode == InputMode::kGenerator;
  if (generated) {
    wk.profile = model::GenerateInputProfile(model.network(), o.generator, sh.nominal->beta,
                                             sh.nominal->xi, std::max(K, 1), result->seed);
    wk.profile.Get(0, &wk.inputs);
  } else {
    for (int i = 0; i < model.num_inputs(); ++i) RedrawInput(sh, wk, rng, i);
  }
  if (sh.needs_graph) {
    // Built once per worker, then refreshed in place (ActmModel::UpdateMinGraph:
    // equal to a fresh BuildMinGraph, without its allocations).
    if (wk.graph.NumNodes() == 0) wk.graph = model.BuildMinGraph(wk.inputs);
    model.UpdateMinGraph(wk.inputs, &wk.graph);
  }
  if (!detail::DrawStateInRegion(g.region, wk.graph, rng, &wk.x, &wk.values, &wk.regime) ||
      !detail::DrawStateInRegion(g.region, wk.graph, rng, &wk.xhat, &wk.values, &wk.regime))
    throw std::invalid_argument(fmt::format("at the first step's inputs of run {}: {}", run + 1,
                                            detail::NoStateInRegionMessage(g.region, wk.graph)));
  wk.e = wk.x - wk.xhat;
  const double v0 = wk.e.dot(g.P * wk.e);
  result->initial_v = v0;
  if (trace) {
    trace->x.resize(n, K + 1);
    trace->xhat.resize(n, K + 1);
    trace->z_norm.resize(K + 1);
    trace->zeta.resize(K + 1);
    trace->covered.assign(K + 1, 0);
    trace->cell_bound = Eigen::VectorXd::Zero(K + 1);
    trace->cell_error = Eigen::VectorXd::Zero(K + 1);
    trace->regime_class.assign(K + 1, -1);
  }
  const model::SwitchedBound& sb = sh.switched_bound;
  const int num_classes = sh.switched ? sb.num_classes() : 0;
  wk.applicable.assign(num_classes, 0);
  if (sh.switched) result->class_steps.assign(num_classes, 0);
  double bound_v = v0;  // switched: B[k] >= V(e[k]) (docs/lmi-derivations.md, "switched")
  double w_sup = 0.0, decay = 1.0;
  const double contraction = 1.0 - sh.bound.alpha;
  const double wmax = o.disturbance_bound;
  int bang_hold = 0;
  bool covered = true;
  for (int k = 0; k <= K; ++k) {
    DrawDisturbance(bang, wmax, &rng, &bang_hold, &wk.w);
    if (k < K) StepTrueAndObserver(sh, wk, result);
    w_sup = std::max(w_sup, (sh.project && k < K) ? wk.w_applied.norm() : wk.w.norm());
    bool x_in = false;
    const bool in_region = BothInRegion(sh, wk, &x_in);
    if (!in_region && covered) {
      covered = false;
      result->first_exit_step = k;
      result->true_state_left = !x_in;
    }
    wk.e = wk.x - wk.xhat;
    wk.z.noalias() = g.Z * wk.e;
    const double z_norm = wk.z.norm();
    const double w_now = (sh.project && k < K) ? wk.w_applied.norm() : wk.w.norm();
    const double zeta = sh.switched ? std::sqrt(sb.mu1 * bound_v + sb.mu2 * w_now * w_now)
                                    : std::sqrt(sh.bound.mu1 * decay * v0 + sh.bound.mu_squared * w_sup * w_sup);
    const double ratio =
        zeta > 0.0 ? z_norm / zeta : (z_norm > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
    const bool violated = z_norm > (1.0 + o.ratio_tolerance) * zeta;
    if (covered) {
      ++result->covered_steps;
      if (ratio > result->worst_ratio || result->worst_step < 0) {
        result->worst_ratio = ratio;
        result->worst_step = k;
      }
      if (violated) ++result->violations;
      if (sh.switched) {
        double cell = 0.0, err = 0.0;
        LargestCellBoundAndError(sb, bound_v, wk.e, &cell, &err);
        result->cell_bound_sum += cell;
        result->cell_bound_max = std::max(result->cell_bound_max, cell);
        result->cell_error_sum += err;
      }
    } else {
      ++result->uncovered_steps;
      if (in_region) ++result->uncovered_in_region_steps;
      result->uncovered_worst_ratio = std::max(result->uncovered_worst_ratio, ratio);
      if (violated) ++result->uncovered_violations;
    }
    if (trace) RecordTraceStep(sh, wk, k, z_norm, zeta, covered, bound_v, trace);
    if (sh.switched && covered && k < K) {
      // B[k+1] = min over the applicable classes of (1 - alpha_c) B[k] + beta_c |w[k]|^2.
      int chosen = -1;
      // With disturbance groups: sum_g beta_{c,g} |w_g[k]|^2 (docs/lmi-derivations.md, theorem G).
      if (sb.group_of.empty())
        bound_v = sb.Step(bound_v, w_now * w_now, wk.applicable, &chosen);
      else
        bound_v = sb.StepWith(bound_v, (sh.project && k < K) ? wk.w_applied : wk.w, wk.applicable, &chosen);
      if (chosen >= 0) ++result->class_steps[chosen];
      if (trace) trace->regime_class[k] = chosen;
    }
    if (k == K) break;
    wk.x.swap(wk.x_next);
    wk.xhat.swap(wk.xhat_next);
    decay *= contraction;
    NextInputs(sh, wk, k, &rng);
  }
  result->final_error_norm = (wk.x - wk.xhat).norm();
}

// The data every run reads (RunVerification), checked against the model: the switched
// classes, the true-state projection's layout, the observer's box, the inputs' bounds.
Shared BuildShared(const model::ActmModel& model, const model::GainFile& gains, const model::StepInputs& nominal,
                   const VerifyOptions& options) {
  const int n = model.num_states();
  const long q = gains.Bw.cols();
  Shared sh;
  sh.model = &model;
  sh.gains = &gains;
  sh.nominal = &nominal;
  sh.options = &options;
  sh.bound = LinfBound::FromGains(gains);
  sh.u_max = InputUpperBounds(model);
  sh.needs_graph = !gains.region.allowed.empty();
  if (gains.schedule.present()) sh.selector.emplace(gains.L, gains.region.upper, gains.schedule);
  if (gains.formulation == "switched") {
    if (gains.classes.empty()) throw std::invalid_argument("gain file: a switched certificate without classes");
    sh.switched = true;
    sh.switched_bound = model::SwitchedBound::FromGains(gains);
    for (const model::RegimeClass& c : gains.classes) {
      if (c.region.lower.size() != n || c.region.upper.size() != n)
        throw std::invalid_argument("gain file: every class region box must have size n");
      sh.needs_graph = sh.needs_graph || !c.region.allowed.empty();
    }
  }
  sh.jam = model.network().JamDensities();
  {
    // The projection needs w_1 (the first n entries of w) to act on x alone.
    bool layout = q >= n;
    if (layout) {
      layout = (gains.Bw.leftCols(n) - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff() == 0.0 &&
               gains.Dw.leftCols(n).cwiseAbs().maxCoeff() == 0.0;
    }
    sh.project = options.project_true_state && layout;
  }
  if (options.observer_projection == ObserverProjection::kPhysicalBox) {
    sh.projection_lower = Eigen::VectorXd::Zero(n);
    sh.projection_upper = sh.jam;
  } else if (options.observer_projection == ObserverProjection::kRegionBox) {
    sh.projection_lower = gains.region.lower;
    sh.projection_upper = gains.region.upper;
  }
  if (options.observer_projection != ObserverProjection::kNone) {
    // The certificate carries over only when the box contains the region (a covered
    // x[k+1] is then in the box) and P is positive definite (checked by the projector).
    // Switched: every class (a covered x[k+1] is in one of them).
    std::vector<const model::Region*> regions{&gains.region};
    for (const model::RegimeClass& c : gains.classes) regions.push_back(&c.region);
    for (const model::Region* r : regions)
      for (int i = 0; i < n; ++i)
        if (r->lower[i] < sh.projection_lower[i] || r->upper[i] > sh.projection_upper[i])
          throw std::invalid_argument(fmt::format(
              "projected observer: the {} box does not contain the region '{}' (state {}); the "
              "certificate would not carry over (use the plain observer)",
              ToString(options.observer_projection), r->name, i + 1));
    (void)PNormBoxProjector(gains.P, sh.projection_lower, sh.projection_upper);
  }
  // u = [f_in, f_out, on-ramp demands, off-ramp outflow limits]: f_out and the
  // off-ramp limits are exit capacities, the others demands.
  const int ni = model.network().NumOnRamps(), no = model.network().NumOffRamps();
  for (int l = 0; l < no; ++l) sh.exit_inputs.push_back(2 + ni + l);
  {
    model::StepInputs check_inputs = nominal;
    check_inputs.u = sh.u_max;
    model.ValidateInputs(check_inputs);
    if (sh.needs_graph) {
      // Validates the region against the graph once (throws InputError).
      (void)model.InRegion(gains.region, gains.region.lower, check_inputs);
    }
  }
  return sh;
}

// The totals of the runs, reduced in run order (deterministic whatever the threads).
void AddRunTotals(VerifySummary* summary) {
  VerifySummary& s = *summary;
  for (const RunResult& r : s.runs) {
    if (r.covered_steps > 0 && (r.worst_ratio > s.worst_ratio || s.worst_run < 0)) {
      s.worst_ratio = r.worst_ratio;
      s.worst_run = r.run;
      s.worst_step = r.worst_step;
    }
    s.violations += r.violations;
    if (r.violations > 0) ++s.runs_with_violation;
    s.covered_steps += r.covered_steps;
    s.uncovered_steps += r.uncovered_steps;
    if (r.first_exit_step >= 0) ++s.runs_left_region;
    if (r.first_exit_step >= 0 && r.true_state_left) ++s.runs_true_state_left;
    s.uncovered_worst_ratio = std::max(s.uncovered_worst_ratio, r.uncovered_worst_ratio);
    s.uncovered_violations += r.uncovered_violations;
    s.projected_steps += r.projected_steps;
    s.projection_expansions += r.projection_expansions;
    if (!r.class_steps.empty()) {
      s.class_steps.resize(r.class_steps.size(), 0);
      for (size_t c = 0; c < r.class_steps.size(); ++c) s.class_steps[c] += r.class_steps[c];
    }
    s.cell_bound_sum += r.cell_bound_sum;
    s.cell_error_sum += r.cell_error_sum;
    s.cell_bound_max = std::max(s.cell_bound_max, r.cell_bound_max);
  }
}

}  // namespace

VerifySummary RunVerification(const model::ActmModel& model, const model::GainFile& gains,
                              const model::StepInputs& nominal, const VerifyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("verify options: " + error);
  const int n = model.num_states();
  model::CheckFits(gains, model.network(), "gain file");
  const long p = gains.C.rows();
  const long q = gains.Bw.cols();
  if (!(gains.alpha > 0.0 && gains.alpha < 1.0))
    throw std::invalid_argument(fmt::format("gain file: alpha must be in (0, 1), got {}", gains.alpha));
  if (!(gains.mu1 > 0.0 && std::isfinite(gains.mu1)))
    throw std::invalid_argument(fmt::format("gain file: mu1 must be a finite number > 0, got {}", gains.mu1));
  if (!(gains.mu0 >= 0.0 && std::isfinite(gains.mu0)) || !(gains.mu2 >= 0.0 && std::isfinite(gains.mu2)))
    throw std::invalid_argument(
        fmt::format("gain file: mu0 and mu2 must be finite numbers >= 0, got {} and {}", gains.mu0, gains.mu2));

  const Shared sh = BuildShared(model, gains, nominal, options);

  VerifySummary s;
  s.gains_formulation = gains.formulation;
  s.region_name = gains.region.name;
  s.options = options;
  s.mu = std::sqrt(sh.bound.mu_squared);
  s.true_state_projected = sh.project;
  s.alpha = gains.alpha;
  s.runs.resize(options.runs);
  s.traces.resize(options.trace_runs.size());
  std::vector<int> trace_index(options.runs, -1);
  for (size_t t = 0; t < options.trace_runs.size(); ++t) trace_index[options.trace_runs[t]] = static_cast<int>(t);

  const int threads = detail::WorkerThreads(options.threads, options.runs);
  s.threads_used = threads;
  detail::RunOnThreads(threads, options.runs, [&](int, std::atomic<int>& next) {
    Worker wk;
    wk.x.resize(n);
    wk.xhat.resize(n);
    wk.x_next.resize(n);
    wk.xhat_next.resize(n);
    wk.e.resize(n);
    wk.z.resize(gains.Z.rows());
    wk.w.resize(q);
    wk.w_applied.resize(q);
    wk.y.resize(p);
    wk.innovation.resize(p);
    wk.inputs = nominal;
    wk.inputs.u.resize(model.num_inputs());
    wk.hold_left.assign(model.num_inputs(), 0);
    wk.xi.resize(n);
    wk.diff.resize(n);
    wk.p_diff.resize(n);
    if (options.observer_projection != ObserverProjection::kNone)
      wk.projector = std::make_unique<PNormBoxProjector>(gains.P, sh.projection_lower, sh.projection_upper);
    for (int run; (run = next.fetch_add(1)) < options.runs;) {
      RunTrace* trace = trace_index[run] >= 0 ? &s.traces[trace_index[run]] : nullptr;
      RunOne(sh, wk, options.first_run + run, &s.runs[run], trace);
    }
  });

  AddRunTotals(&s);
  s.SetVerdictMessage();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace rampart::verify
