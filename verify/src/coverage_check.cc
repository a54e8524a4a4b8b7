// Coverage under the estimation protocol (include/rampart/verify/coverage_check.h,
// docs/verification.md "Coverage under the estimation protocol").
#include "rampart/verify/coverage_check.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <memory>
#include <stdexcept>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/gain_file.h"
#include "rampart/model/actm.h"
#include "rampart/model/input_error.h"
#include "rampart/model/protocol_run.h"
#include "rampart/verify/linf_check.h"
#include "rampart/verify/lipschitz.h"
#include "rampart/verify/projection.h"
#include "componentwise_bound.h"
#include "worker_threads.h"

namespace rampart::verify {
namespace {

/// The certificate as classes (region, alpha_c, beta_c); a region certificate is one class
/// with beta = alpha mu0 (LMI 1: V(e+) <= (1 - alpha) V(e) + alpha mu0 |w|^2).
struct Classes {
  std::vector<const model::Region*> regions;
  std::vector<double> alpha, beta;
  std::vector<Eigen::VectorXd> beta_groups;  ///< per class; empty: one ball (beta |w|^2)
  std::vector<int> group_of;                  ///< the group of each channel of w
  std::vector<std::string> names;
};

Classes ClassesOf(const model::GainFile& g) {
  Classes c;
  if (g.formulation == "switched") {
    for (const model::RegimeClass& k : g.classes) {
      c.regions.push_back(&k.region);
      c.alpha.push_back(k.alpha);
      c.beta.push_back(k.beta);
      c.beta_groups.push_back(k.beta_groups);
      c.names.push_back(k.region.name);
    }
    if (g.disturbance_groups != "single") c.group_of = g.disturbance_group_of;
  } else {
    c.regions.push_back(&g.region);
    c.alpha.push_back(g.alpha);
    c.beta.push_back(g.alpha * g.mu0);
    c.beta_groups.emplace_back();
    c.names.push_back(g.region.name);
  }
  return c;
}

struct RunTotals {
  int64_t steps = 0, claim_steps = 0, claim_violations = 0, violations = 0, reset_steps = 0, no_class_steps = 0;
  int64_t out_of_range_steps = 0;
  int64_t congested_steps = 0, congested_claim_steps = 0;
  std::vector<int64_t> class_steps;
  double claim_bound_sum = 0.0, claim_error_sum = 0.0, claim_bound_max = 0.0, worst_ratio = 0.0;
  double w_norm_max = 0.0, w_norm_sum = 0.0, bound_sum = 0.0, error_sum = 0.0;
  std::vector<int64_t> level_steps = std::vector<int64_t>(std::size(CoverageSummary::kReportLevels), 0);
  Eigen::VectorXd state_bound_sum;
  std::vector<int64_t> state_claim_steps;
  ComponentwiseTotals componentwise;
};


// One coverage check: the certificate's data read once (the constructor, in the order of
// its checks), the runs on threads, then their totals in run order.
struct CoverageCheckRun {
  CoverageCheckRun(model::Scenario scenario_in, const model::GainFile& gains, const CoverageOptions& options);
  // |e_i| <= min(sqrt(B (P^-1)_ii), a_i): the ellipsoid's extent and the physical box.
  double CellBound(double b, const Eigen::VectorXd& a) const;
  /// Returns the number of sections above critical density at x.
  int ScoreStep(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& xhat, CoverageTrace* trace,
                RunTotals* totals_out, Eigen::VectorXd* a_out, Eigen::VectorXd* e_out, double* b_inout) const;
  void RunOne(int position, PNormBoxProjector* projector);
  void RunAll();
  void AddTotals();

  const model::Scenario scenario;
  const model::GainFile& g;
  const CoverageOptions& o;
  const model::Network& net = scenario.network;
  const model::ActmModel model;
  const int n, p;
  Classes classes;
  int num_classes = 0;
  int num_groups = 0;  ///< disturbance groups (0: one ball)
  Eigen::MatrixXd P, P_abs;
  Eigen::VectorXd p_inverse_diagonal, jam, critical;
  const int sections = net.num_sections;
  // The certificate's model: the split ratios and xi of the gain file's scenario (its branch
  // geometry was built with them); the true u[k] moves branch constants only.
  model::StepInputs nominal;
  const double level = o.claim_level_veh_per_km * 1e-3;  // veh/m
  /// w = [d; v] (Bw = [I 0], Dw = [0 I]), else w = w_map [d; v], w_map = [Bw; Dw]^+ (q x (n + p)),
  /// and with rank [Bw; Dw] < n + p, range_check = [Bw; Dw] (a step whose (d, v) it does not
  /// reproduce has no w: the certificate makes no claim about it).
  bool identity_layout = true;
  Eigen::MatrixXd w_map, range_check;
  int w_map_rank = 0;
  /// The run's (d, v) as the certificate's w into *w; false when (d, v) is not in the range
  /// of [Bw; Dw] (round-off tolerance 1e-9 relative).
  bool MapDisturbance(const Eigen::VectorXd& d, const Eigen::VectorXd& v, Eigen::VectorXd* dv,
                      Eigen::VectorXd* w) const;
  /// The gain file's schedule (model/gain_schedule.h): the certificate claims nothing at a
  /// step whose gain is not L0.
  std::optional<model::GainSelector> selector;
  CoverageSummary s;
  std::vector<int> trace_index;
  std::vector<RunTotals> totals;
};

CoverageCheckRun::CoverageCheckRun(model::Scenario scenario_in, const model::GainFile& gains,
                                   const CoverageOptions& options)
    : scenario(std::move(scenario_in)), g(gains), o(options), model(scenario.network),
      n(model.num_states()), p(static_cast<int>(gains.C.rows())) {
  // The certificate's w from the run's (d, v): w = [d; v] for Bw = [I 0], Dw = [0 I], else
  // the least-norm w with [Bw; Dw] w = [d; v] (docs/lmi-derivations.md, "The run's
  // disturbance in the certificate's w").
  {
    const int q = static_cast<int>(g.Bw.cols());
    Eigen::MatrixXd bw = Eigen::MatrixXd::Zero(n, n + p), dw = Eigen::MatrixXd::Zero(p, n + p);
    bw.leftCols(n).setIdentity();
    dw.rightCols(p).setIdentity();
    identity_layout = q == n + p && g.Bw == bw && g.Dw == dw;
    if (!identity_layout) {
      if (!g.Bw.allFinite() || !g.Dw.allFinite())
        throw std::invalid_argument("gain file: Bw and Dw must be finite");
      Eigen::MatrixXd m(n + p, q);
      m << g.Bw, g.Dw;
      const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(m);
      w_map = cod.pseudoInverse();
      w_map_rank = static_cast<int>(cod.rank());
      if (w_map_rank < n + p) range_check = m;
    } else {
      w_map_rank = n + p;
    }
  }
  classes = ClassesOf(g);
  if (g.schedule.present()) selector.emplace(g.L, g.region.upper, g.schedule);
  num_classes = static_cast<int>(classes.regions.size());
  for (const model::Region* r : classes.regions)
    if (r->lower.size() != n || r->upper.size() != n)
      throw std::invalid_argument("gain file: every class region box must have size n");
  // Grouped disturbance (docs/lmi-derivations.md, "Disturbance groups"): class c's update
  // uses sum_g beta_{c,g} |w_g|^2 with the run's own w_g.
  num_groups = model::NumDisturbanceGroups(classes.group_of);
  if (!classes.group_of.empty()) {
    if (classes.group_of.size() != static_cast<size_t>(g.Bw.cols()))
      throw std::invalid_argument("gain file: disturbance_groups.group_of must have q entries (one per channel of w)");
    for (const Eigen::VectorXd& bg : classes.beta_groups)
      if (bg.size() != num_groups) throw std::invalid_argument("gain file: one gain per disturbance group expected");
  }
  P = 0.5 * (g.P + g.P.transpose());
  P_abs = P.cwiseAbs();
  p_inverse_diagonal = P.ldlt().solve(Eigen::MatrixXd::Identity(n, n)).diagonal();
  jam = net.JamDensities();
  critical = net.CriticalDensities();
  nominal.beta = scenario.split_ratio;
  nominal.xi = scenario.xi;
  {
    const nlohmann::json j = nlohmann::json::parse(g.scenario_json, nullptr, false);
    if (!j.is_discarded() && j.is_object()) {
      nlohmann::json k = j;
      k["inputs"] = {{"generator", nlohmann::json::object()}};
      const model::Scenario own = model::ParseScenario(k.dump(), "gain file scenario");
      if (own.split_ratio.size() == nominal.beta.size()) nominal.beta = own.split_ratio;
      if (own.xi.size() == nominal.xi.size()) nominal.xi = own.xi;
    }
  }
  s.gains_formulation = g.formulation;
  s.region_name = g.region.name;
  s.scenario_name = scenario.name;
  s.options = o;
  s.num_classes = num_classes;
  s.class_names = classes.names;
  s.class_alpha = classes.alpha;
  s.disturbance_groups = g.disturbance_groups;
  s.disturbance_map = identity_layout ? "w = [d; v] (Bw = [I 0], Dw = [0 I])"
                      : w_map_rank == n + p
                          ? fmt::format("w = [Bw; Dw]^+ [d; v] (rank {} = n + p: every (d, v) has one)", w_map_rank)
                          : fmt::format("w = [Bw; Dw]^+ [d; v] where [Bw; Dw] w = [d; v] (rank {} < n + p = {})",
                                        w_map_rank, n + p);
  s.protocol = o.paper_setting || !scenario.estimation.present
                   ? "the seed paper's setting (true inputs, every sensor every step)"
                   : "the scenario's estimation protocol (measured inputs, nominal split ratios, process "
                     "disturbance, multi-rate noisy readings held between readings)";
  s.traces.resize(o.trace_runs.size());
  trace_index.assign(o.runs, -1);
  for (size_t t = 0; t < o.trace_runs.size(); ++t) trace_index[o.trace_runs[t]] = static_cast<int>(t);
  totals.resize(o.runs);
}

bool CoverageCheckRun::MapDisturbance(const Eigen::VectorXd& d, const Eigen::VectorXd& v, Eigen::VectorXd* dv,
                                      Eigen::VectorXd* w) const {
  dv->head(n) = d;
  dv->tail(p) = v;
  if (identity_layout) {
    *w = *dv;
    return true;
  }
  w->noalias() = w_map * *dv;
  if (range_check.size() == 0) return true;
  const double scale = dv->cwiseAbs().maxCoeff();
  return (range_check * *w - *dv).cwiseAbs().maxCoeff() <= 1e-9 * scale;
}

double CoverageCheckRun::CellBound(double b, const Eigen::VectorXd& a) const {
  double m = 0.0;
  for (int i = 0; i < n; ++i) m = std::max(m, std::min(std::sqrt(std::max(0.0, b) * p_inverse_diagonal[i]), a[i]));
  return m;
}

// The bounds at step k against the truth x: the reset to the physical box, V(e) <= B, the
// claim level, the trace.
int CoverageCheckRun::ScoreStep(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& xhat,
                                 CoverageTrace* trace, RunTotals* totals_out, Eigen::VectorXd* a_out,
                                 Eigen::VectorXd* e_out, double* b_inout) const {
  Eigen::VectorXd& a = *a_out;
  Eigen::VectorXd& e = *e_out;
  RunTotals& t = *totals_out;
  double& b = *b_inout;
  // The reset: |e_i| <= a_i because the truth is in [0, rho_m].
  for (int i = 0; i < n; ++i) a[i] = std::max(std::abs(xhat[i]), std::abs(jam[i] - xhat[i]));
  const double b_box = a.dot(P_abs * a);
  if (b_box < b) {
    b = b_box;
    ++t.reset_steps;
    if (trace) trace->reset[k] = 1;
  }
  e = x - xhat;
  const double v = e.dot(P * e);
  const double ratio = b > 0.0 ? v / b : (v > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  t.worst_ratio = std::max(t.worst_ratio, ratio);
  if (v > (1.0 + 1e-9) * b + 1e-300) ++t.violations;
  const double bound = CellBound(b, a);
  const double err = e.cwiseAbs().maxCoeff();
  int congested = 0;
  for (int i = 0; i < sections; ++i) congested += x[i] > critical[i] ? 1 : 0;
  ++t.steps;
  if (congested > 0) ++t.congested_steps;
  t.bound_sum += 1e3 * bound;
  t.error_sum += 1e3 * err;
  for (size_t l = 0; l < t.level_steps.size(); ++l)
    if (1e3 * bound <= CoverageSummary::kReportLevels[l]) ++t.level_steps[l];
  for (int i = 0; i < n; ++i) {
    const double bi = std::min(std::sqrt(std::max(0.0, b) * p_inverse_diagonal[i]), a[i]);
    t.state_bound_sum[i] += 1e3 * bi;
    if (bi <= level) ++t.state_claim_steps[i];
  }
  if (bound <= level) {
    ++t.claim_steps;
    if (congested > 0) ++t.congested_claim_steps;
    t.claim_bound_sum += 1e3 * bound;
    t.claim_error_sum += 1e3 * err;
    t.claim_bound_max = std::max(t.claim_bound_max, 1e3 * bound);
    // |e_i| <= sqrt(B (P^-1)_ii) on the ellipsoid (a claim the engineer reads).
    for (int i = 0; i < n; ++i)
      if (std::abs(e[i]) > (1.0 + 1e-9) * std::min(std::sqrt(std::max(0.0, b) * p_inverse_diagonal[i]), a[i])) {
        ++t.claim_violations;
        break;
      }
  }
  if (trace) {
    trace->cell_bound[k] = 1e3 * bound;
    trace->cell_error[k] = 1e3 * err;
    trace->box_bound[k] = 1e3 * a.maxCoeff();
    trace->congested[k] = congested;
  }
  return congested;
}

// Run `position` (o.first_run + position) of the protocol, the observer and the recursion
// of the bound B side by side.
void CoverageCheckRun::RunOne(int position, PNormBoxProjector* projector) {
  RunTotals& t = totals[position];
  t.class_steps.assign(num_classes, 0);
  t.state_bound_sum = Eigen::VectorXd::Zero(n);
  t.state_claim_steps.assign(n, 0);
  const int run = o.first_run + position;
  const model::ProtocolRun pr = model::SimulateProtocol(scenario, RunSeed(o.seed, run), o.paper_setting);
  const int K = static_cast<int>(pr.truth.states.cols()) - 1;
  CoverageTrace* trace = trace_index[position] >= 0 ? &s.traces[trace_index[position]] : nullptr;
  if (trace) {
    trace->cell_bound.resize(K + 1);
    trace->cell_error.resize(K + 1);
    trace->box_bound.resize(K + 1);
    trace->w_norm = Eigen::VectorXd::Zero(K + 1);
    trace->congested.assign(K + 1, 0);
    trace->regime_class.assign(K + 1, 0);
    trace->reset.assign(K + 1, 0);
  }
  Eigen::VectorXd xhat = o.initial_density_fraction * critical, xi(n), f_true(n), f_hat(n), f_obs(n), e(n), a(n);
  Eigen::VectorXd y(p), w1(n), w2(p), dv(n + p), w(g.Bw.cols()), w_group_sq(num_groups);
  Eigen::MatrixXd gain_workspace(n, p);  // the fitted schedule's composed gain
  y = g.C * xhat;  // before a sensor's first reading: no innovation
  model::StepInputs truth_step = nominal, est_step;
  model::MinGraph graph;
  Eigen::VectorXd values;
  model::Regime regime;
  std::vector<char> applicable(num_classes, 0);
  double b = std::numeric_limits<double>::infinity();
  std::optional<detail::ComponentwiseBound> componentwise;
  if (o.componentwise) {
    componentwise.emplace(n, o.componentwise_window);
    t.componentwise.level_steps.assign(std::size(CoverageSummary::kReportLevels), 0);
    if (trace) trace->componentwise_bound.resize(K + 1);
  }
  for (int k = 0; k <= K; ++k) {
    const auto x = pr.truth.states.col(k);
    const int congested = ScoreStep(k, x, xhat, trace, &t, &a, &e, &b);
    if (componentwise) componentwise->Score(k, e, a, congested > 0, level, &t.componentwise, trace);
    if (k == K) break;
    // Step k: the true model's inputs (u[k], beta0) and the estimators' (u^[k], beta^[k]).
    pr.truth.inputs.Get(k, &est_step);
    truth_step.u = est_step.u;
    pr.estimator_inputs.Get(k, &est_step);
    if (graph.NumNodes() == 0) graph = model.BuildMinGraph(truth_step);
    model.UpdateMinGraph(truth_step, &graph);
    bool any = false;
    int scheduled = -1;  // -1: L0, the certified gain
    const Eigen::MatrixXd& observer_gain = selector ? selector->Select(xhat, &gain_workspace, &scheduled) : g.L;
    for (int c = 0; c < num_classes; ++c) {
      applicable[c] = scheduled < 0 && InRegionWithGraph(*classes.regions[c], graph, x, &values, &regime) &&
                      InRegionWithGraph(*classes.regions[c], graph, xhat, &values, &regime);
      any = any || applicable[c];
    }
    // Held readings: each sensor's latest reading.
    for (int i = 0; i < p; ++i)
      if (!std::isnan(pr.readings(i, k))) y[i] = pr.readings(i, k);
    model.Step(x, truth_step, f_true);
    model.Step(xhat, truth_step, f_hat);
    model.Step(xhat, est_step, f_obs);
    xi = f_obs;
    xi.noalias() += observer_gain * (y - g.C * xhat);
    // The run's process error d = w1 and reading error v = w2 as the certificate's w.
    w1 = pr.truth.states.col(k + 1) - f_true - (f_obs - f_hat);
    w2 = y - g.C * x;
    const bool in_range = MapDisturbance(w1, w2, &dv, &w);
    const double w_sq = identity_layout ? w1.squaredNorm() + w2.squaredNorm() : w.squaredNorm();
    if (in_range) {
      t.w_norm_max = std::max(t.w_norm_max, std::sqrt(w_sq));
      t.w_norm_sum += std::sqrt(w_sq);
    } else {
      ++t.out_of_range_steps;
    }
    if (trace) trace->w_norm[k] = in_range ? std::sqrt(w_sq) : std::numeric_limits<double>::quiet_NaN();
    if (num_groups > 0) {
      w_group_sq.setZero();
      for (int i = 0; i < static_cast<int>(w.size()); ++i) w_group_sq[classes.group_of[i]] += w[i] * w[i];
    }
    double next = std::numeric_limits<double>::infinity();
    int chosen = -1;
    if (!in_range) {
      // No w of the certificate gives this step's (d, v): B[k+1] unknown, reset at k + 1.
    } else if (any && std::isfinite(b)) {
      for (int c = 0; c < num_classes; ++c) {
        if (!applicable[c]) continue;
        const double gain =
            classes.beta_groups[c].size() > 0 ? classes.beta_groups[c].dot(w_group_sq) : classes.beta[c] * w_sq;
        const double candidate = (1.0 - classes.alpha[c]) * b + gain;
        if (chosen < 0 || candidate < next) {
          next = candidate;
          chosen = c;
        }
      }
      ++t.class_steps[chosen];
    } else {
      ++t.no_class_steps;
    }
    if (trace) trace->regime_class[k] = chosen + 1;
    b = next;
    if (componentwise) componentwise->Update(model, graph, x, xhat, observer_gain, g.C, w1, w2);
    if (projector) projector->Project(xi);
    xhat = xi;
  }
}

void CoverageCheckRun::RunAll() {
  detail::RunOnThreads(detail::WorkerThreads(o.threads, o.runs), o.runs, [&](int, std::atomic<int>& next_run) {
    std::unique_ptr<PNormBoxProjector> projector;
    if (o.projection) projector = std::make_unique<PNormBoxProjector>(P, Eigen::VectorXd::Zero(n), jam);
    for (int r; (r = next_run.fetch_add(1)) < o.runs;) RunOne(r, projector.get());
  });
}

void CoverageCheckRun::AddTotals() {
  s.class_steps.assign(num_classes, 0);
  if (o.componentwise) s.componentwise.level_steps.assign(std::size(CoverageSummary::kReportLevels), 0);
  s.state_bound_sum = Eigen::VectorXd::Zero(n);
  s.state_claim_steps.assign(n, 0);
  for (const RunTotals& t : totals) {
    s.state_bound_sum += t.state_bound_sum;
    for (int i = 0; i < n; ++i) s.state_claim_steps[i] += t.state_claim_steps[i];  // in run order: the same totals whatever the threads
    s.steps += t.steps;
    s.claim_steps += t.claim_steps;
    s.claim_violations += t.claim_violations;
    s.violations += t.violations;
    s.reset_steps += t.reset_steps;
    s.no_class_steps += t.no_class_steps;
    s.out_of_range_steps += t.out_of_range_steps;
    s.congested_steps += t.congested_steps;
    s.congested_claim_steps += t.congested_claim_steps;
    for (int c = 0; c < num_classes; ++c) s.class_steps[c] += t.class_steps[c];
    s.claim_bound_sum += t.claim_bound_sum;
    s.claim_error_sum += t.claim_error_sum;
    s.claim_bound_max = std::max(s.claim_bound_max, t.claim_bound_max);
    s.worst_ratio = std::max(s.worst_ratio, t.worst_ratio);
    s.w_norm_max = std::max(s.w_norm_max, t.w_norm_max);
    s.w_norm_sum += t.w_norm_sum;
    s.bound_sum += t.bound_sum;
    s.error_sum += t.error_sum;
    for (size_t l = 0; l < s.level_steps.size(); ++l) s.level_steps[l] += t.level_steps[l];
    if (o.componentwise) s.componentwise.Add(t.componentwise);
  }
}

}  // namespace


bool CoverageOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (runs < 1) return fail(fmt::format("runs must be >= 1, got {}", runs));
  if (first_run < 0) return fail(fmt::format("first_run must be >= 0, got {}", first_run));
  if (steps < 1) return fail(fmt::format("steps must be >= 1, got {}", steps));
  if (threads < 0) return fail(fmt::format("threads must be >= 0, got {}", threads));
  if (!(claim_level_veh_per_km > 0.0) || !std::isfinite(claim_level_veh_per_km))
    return fail(fmt::format("claim level must be a positive number of veh/km, got {}", claim_level_veh_per_km));
  if (!(initial_density_fraction >= 0.0 && initial_density_fraction <= 1.0))
    return fail(fmt::format("initial density fraction must be in [0, 1], got {}", initial_density_fraction));
  for (int r : trace_runs)
    if (r < 0 || r >= runs) return fail(fmt::format("trace run {} is not in [0, {})", r, runs));
  if (componentwise_window < 0)
    return fail(fmt::format("componentwise window must be >= 0 steps, got {}", componentwise_window));
  if (componentwise && projection)
    return fail("the componentwise bound holds for the plain observer: it needs the estimate unprojected "
                "(a projection in the P-norm can enlarge single components of the error)");
  return true;
}

CoverageSummary RunCoverageCheck(const model::Scenario& scenario_in, const model::GainFile& g,
                                 const CoverageOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument("coverage options: " + error);
  model::Scenario scenario = scenario_in;
  scenario.steps = o.steps;
  model::CheckFits(g, scenario.network, "gain file");
  CoverageCheckRun run(std::move(scenario), g, o);
  run.RunAll();
  run.AddTotals();
  CoverageSummary& s = run.s;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

namespace {
// " 5 veh/km: 1.00%, 10 veh/km: ..." for the report levels.
std::string LevelShares(const std::vector<int64_t>& level_steps, int64_t steps) {
  std::string out;
  for (size_t l = 0; l < level_steps.size(); ++l)
    out += fmt::format("{} {:g} veh/km: {:.2f}%", l ? "," : "", CoverageSummary::kReportLevels[l],
                       100.0 * level_steps[l] / steps);
  return out;
}

nlohmann::json LevelsJson(const std::vector<int64_t>& level_steps, int64_t steps) {
  nlohmann::json levels = nlohmann::json::array();
  for (size_t l = 0; l < level_steps.size(); ++l)
    levels.push_back({{"level_veh_per_km", CoverageSummary::kReportLevels[l]}, {"steps", level_steps[l]},
                      {"share", steps > 0 ? static_cast<double>(level_steps[l]) / steps : 0.0}});
  return levels;
}
}  // namespace

std::string CoverageSummary::FullReport() const {
  std::string out = fmt::format(
      "coverage under {}: {} runs x {} steps, scenario '{}', gain file formulation '{}' ({} class{}, disturbance "
      "groups '{}')\n",
      protocol, options.runs, options.steps, scenario_name, gains_formulation, num_classes, num_classes == 1 ? "" : "es",
      disturbance_groups);
  for (int c = 0; c < num_classes; ++c)
    out += fmt::format("  class {} '{}': alpha = {:.6g}, bound updates {}\n", c + 1, class_names[c], class_alpha[c],
                       c < static_cast<int>(class_steps.size()) ? class_steps[c] : 0);
  const double share = steps > 0 ? 100.0 * claim_steps / steps : 0.0;
  out += fmt::format(
      "  claim: per-cell bound max_i min(sqrt(B[k] (P^-1)_ii), a_i[k]) <= {:g} veh/km: {:.2f}% of steps ({} of {}); "
      "violations at claim steps {}\n",
      options.claim_level_veh_per_km, share, claim_steps, steps, claim_violations);
  out += fmt::format("  steps with a section above critical density: {} ({:.2f}%), of them with a claim {:.2f}%\n",
                     congested_steps, steps > 0 ? 100.0 * congested_steps / steps : 0.0,
                     congested_steps > 0 ? 100.0 * congested_claim_steps / congested_steps : 0.0);
  if (claim_steps > 0)
    out += fmt::format("  at claim steps: mean bound {:.2f} veh/km per cell (max {:.2f}), mean actual max |e_i| {:.2f} veh/km\n",
                       claim_bound_sum / claim_steps, claim_bound_max, claim_error_sum / claim_steps);
  if (steps > 0) {
    out += fmt::format("  over all steps: mean per-cell bound {:.2f} veh/km, mean actual max |e_i| {:.2f} veh/km\n",
                       bound_sum / steps, error_sum / steps);
    out += "  share of steps with the per-cell bound at most" + LevelShares(level_steps, steps) + "\n";
    int64_t pairs = 0;
    std::string per_state;
    for (int i = 0; i < state_bound_sum.size(); ++i) {
      pairs += state_claim_steps[i];
      per_state += fmt::format("{}{:.0f}", i ? " " : "", state_bound_sum[i] / steps);
    }
    out += fmt::format("  claims about one state (bound on |e_i| <= {:g} veh/km): {:.2f}% of (state, step) pairs\n",
                       options.claim_level_veh_per_km,
                       100.0 * static_cast<double>(pairs) / (static_cast<double>(steps) * state_bound_sum.size()));
    out += "  mean per-state bound [veh/km], states 1..n: " + per_state + "\n";
  }
  out += fmt::format("  resets to the box bound {}, steps with no class containing both states {}\n", reset_steps,
                     no_class_steps);
  out += fmt::format("  the run's process and reading errors (d, v) as the certificate's w: {}; steps whose (d, v) no w "
                     "gives (no claim about the next step) {}\n",
                     disturbance_map, out_of_range_steps);
  out += fmt::format("  disturbance |w| seen by the bound: mean {:.3g}, max {:.3g} veh/m\n",
                     steps > 0 ? w_norm_sum / steps : 0.0, w_norm_max);
  out += fmt::format("  V(e[k]) <= B[k] at every step: {} (worst V/B = {:.4f}, {} violations)\n",
                     violations == 0 ? "yes" : "NO", worst_ratio, violations);
  if (options.componentwise && steps > 0) {
    const ComponentwiseTotals& c = componentwise;
    out += fmt::format(
        "componentwise bound (plain observer, {}, docs/lmi-derivations.md \"Componentwise bound\"): max_i b_i[k] <= "
        "{:g} veh/km at {:.2f}% of steps ({} of {}); of the steps with a section above critical density {:.2f}%\n",
        options.componentwise_window > 0 ? fmt::format("windows of {} steps", options.componentwise_window) : "one step",
        options.claim_level_veh_per_km, 100.0 * c.claim_steps / steps, c.claim_steps, steps,
        congested_steps > 0 ? 100.0 * c.congested_claim_steps / congested_steps : 0.0);
    if (c.claim_steps > 0)
      out += fmt::format("  at claim steps: mean bound {:.2f} veh/km, mean actual max |e_i| {:.2f} veh/km\n",
                         c.claim_bound_sum / c.claim_steps, c.claim_error_sum / c.claim_steps);
    out += fmt::format("  over all steps: mean max_i b_i {:.2f} veh/km; share of steps with it at most{}\n",
                       c.bound_sum / steps, LevelShares(c.level_steps, steps));
    out += fmt::format("  |e_i[k]| <= b_i[k] for every state and step: {} (worst |e_i|/b_i = {:.4f}, {} violations)\n",
                       c.violations == 0 ? "yes" : "NO", c.worst_ratio, c.violations);
  }
  out += fmt::format("  {:.1f} s\n", seconds);
  return out;
}

std::string CoverageSummary::ToJson() const {
  nlohmann::json j;
  j["gains_formulation"] = gains_formulation;
  j["region"] = region_name;
  j["scenario"] = scenario_name;
  j["protocol"] = protocol;
  j["runs"] = options.runs;
  j["steps"] = options.steps;
  j["seed"] = options.seed;
  j["claim_level_veh_per_km"] = options.claim_level_veh_per_km;
  j["class_names"] = class_names;
  j["class_alpha"] = class_alpha;
  j["disturbance_groups"] = disturbance_groups;
  j["class_steps"] = class_steps;
  j["checked_steps"] = steps;
  j["claim_steps"] = claim_steps;
  j["coverage"] = coverage();
  j["claim_violations"] = claim_violations;
  j["violations"] = violations;
  j["worst_ratio"] = worst_ratio;
  j["reset_steps"] = reset_steps;
  j["no_class_steps"] = no_class_steps;
  j["disturbance_map"] = disturbance_map;
  j["out_of_range_steps"] = out_of_range_steps;
  j["congested_steps"] = congested_steps;
  j["congested_claim_steps"] = congested_claim_steps;
  j["mean_claim_bound_veh_per_km"] = claim_steps > 0 ? claim_bound_sum / claim_steps : 0.0;
  j["max_claim_bound_veh_per_km"] = claim_bound_max;
  j["mean_claim_error_veh_per_km"] = claim_steps > 0 ? claim_error_sum / claim_steps : 0.0;
  j["mean_bound_veh_per_km"] = steps > 0 ? bound_sum / steps : 0.0;
  j["mean_error_veh_per_km"] = steps > 0 ? error_sum / steps : 0.0;
  j["coverage_by_level"] = LevelsJson(level_steps, steps);
  if (options.componentwise) {
    const ComponentwiseTotals& c = componentwise;
    j["componentwise"] = {
        {"window_steps", options.componentwise_window},
        {"claim_steps", c.claim_steps},
        {"coverage", steps > 0 ? static_cast<double>(c.claim_steps) / steps : 0.0},
        {"congested_claim_steps", c.congested_claim_steps},
        {"violations", c.violations},
        {"worst_ratio", c.worst_ratio},
        {"mean_bound_veh_per_km", steps > 0 ? c.bound_sum / steps : 0.0},
        {"mean_claim_bound_veh_per_km", c.claim_steps > 0 ? c.claim_bound_sum / c.claim_steps : 0.0},
        {"mean_claim_error_veh_per_km", c.claim_steps > 0 ? c.claim_error_sum / c.claim_steps : 0.0},
        {"coverage_by_level", LevelsJson(c.level_steps, steps)}};
  }
  int64_t pairs = 0;
  std::vector<double> mean_state_bound;
  for (int i = 0; i < state_bound_sum.size(); ++i) {
    pairs += state_claim_steps[i];
    mean_state_bound.push_back(steps > 0 ? state_bound_sum[i] / steps : 0.0);
  }
  j["state_step_coverage"] =
      steps > 0 ? static_cast<double>(pairs) / (static_cast<double>(steps) * state_bound_sum.size()) : 0.0;
  j["mean_state_bound_veh_per_km"] = mean_state_bound;
  j["seconds"] = seconds;
  return j.dump(2);
}

}  // namespace rampart::verify
