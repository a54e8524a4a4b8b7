// Lipschitz bracketing of the ACTM nonlinearity (docs/verification.md,
// "Lipschitz constants"; seed paper Definition 1, eq. lipschitz).
#include "rampart/verify/lipschitz.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>

#include "rampart/model/random.h"

namespace rampart::verify {

std::string ToString(LipschitzVerdict verdict) {
  switch (verdict) {
    case LipschitzVerdict::kNotChecked: return "not checked";
    case LipschitzVerdict::kUnsound: return "unsound";
    case LipschitzVerdict::kUnproven: return "unproven";
    case LipschitzVerdict::kCertified: return "certified";
  }
  return "unknown";
}

bool LipschitzOptions::IsValid(int num_states, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (num_states < 1) return fail("the model has no state");
  if (samples < 1) return fail(fmt::format("samples must be >= 1, got {}", samples));
  if (local_starts < 0) return fail(fmt::format("local_starts must be >= 0, got {}", local_starts));
  if (local_max_evaluations < 1)
    return fail(fmt::format("local_max_evaluations must be >= 1, got {}", local_max_evaluations));
  if (max_draws_per_sample < 1) return fail("max_draws_per_sample must be >= 1");
  try {
    nlopt::opt probe(local_algorithm.c_str(), 2);
    (void)probe;
  } catch (const std::exception&) {
    return fail("local_algorithm: unknown NLopt algorithm '" + local_algorithm + "'");
  }
  return true;
}

LipschitzVerdict LipschitzSummary::Verdict(double gamma) const {
  if (!(gamma >= 0.0)) return LipschitzVerdict::kNotChecked;
  if (gamma < lower_bound) return LipschitzVerdict::kUnsound;
  if (gamma >= upper_bound) return LipschitzVerdict::kCertified;
  return LipschitzVerdict::kUnproven;
}

std::string LipschitzSummary::BriefReport() const {
  return fmt::format("Lipschitz constant of f on region '{}' (A: {}): {:.6f} <= gamma* <= {:.6f}",
                     region_name, linear_part_name, lower_bound, upper_bound);
}

std::string LipschitzSummary::FullReport(double gamma) const {
  std::string out = fmt::format(
      "Lipschitz constant of f(x, u) = F(x, u) - A x on region '{}' (n = {}, A: {})\n"
      "  lower bounds (each the difference quotient of a real pair of region states):\n"
      "    random pairs                 {:.6f}\n"
      "    sampled Jacobians |J|_2      {:.6f} (largest sampled {:.6f})\n"
      "    NLopt local searches         {:.6f}\n"
      "    lower bound                  {:.6f}\n"
      "  certified upper bound          {:.6f} (Jacobian enclosure; hull over {} input values)\n"
      "  samples {} accepted, {} draws rejected, {} function evaluations, {:.3f} s\n",
      region_name, num_states, linear_part_name, pair_lower_bound, jacobian_lower_bound,
      jacobian_sampled_max, local_search_lower_bound, lower_bound, upper_bound, enclosures,
      accepted_samples, rejected_draws, function_evaluations, seconds);
  if (!witness_regime.empty()) {
    out += fmt::format("  {} non-free-flow branches active at the lower bound's witness x{}\n",
                       witness_regime.size(), witness_regime.size() > 8 ? " (first 8)" : "");
    for (size_t k = 0; k < witness_regime.size() && k < 8; ++k) out += "    " + witness_regime[k] + "\n";
  }
  if (gamma >= 0.0) {
    const LipschitzVerdict v = Verdict(gamma);
    out += fmt::format("  assumed gamma = {}: {}", gamma, ToString(v));
    switch (v) {
      case LipschitzVerdict::kUnsound:
        out += fmt::format(" (a pair of region states has quotient {:.6f} > gamma)\n", lower_bound);
        break;
      case LipschitzVerdict::kUnproven:
        out += fmt::format(" (no pair found above gamma, but the certified bound is {:.6f})\n",
                           upper_bound);
        break;
      case LipschitzVerdict::kCertified:
        out += " (gamma >= the certified upper bound)\n";
        break;
      default: out += "\n";
    }
  }
  return out;
}

std::string LipschitzSummary::ToJson(double gamma) const {
  nlohmann::json j;
  j["region"] = region_name;
  j["linear_part"] = linear_part_name;
  j["num_states"] = num_states;
  j["pair_lower_bound"] = pair_lower_bound;
  j["jacobian_lower_bound"] = jacobian_lower_bound;
  j["jacobian_sampled_max"] = jacobian_sampled_max;
  j["local_search_lower_bound"] = local_search_lower_bound;
  j["lower_bound"] = lower_bound;
  j["upper_bound"] = upper_bound;
  j["enclosures"] = enclosures;
  j["witness_x"] = std::vector<double>(witness_x.data(), witness_x.data() + witness_x.size());
  j["witness_y"] = std::vector<double>(witness_y.data(), witness_y.data() + witness_y.size());
  j["witness_u"] = std::vector<double>(witness_u.data(), witness_u.data() + witness_u.size());
  j["witness_regime"] = witness_regime;
  j["accepted_samples"] = accepted_samples;
  j["rejected_draws"] = rejected_draws;
  j["function_evaluations"] = function_evaluations;
  j["seconds"] = seconds;
  if (gamma >= 0.0) {
    j["gamma"] = gamma;
    j["verdict"] = ToString(Verdict(gamma));
  }
  return j.dump(2);
}

Eigen::VectorXd InputUpperBounds(const model::ActmModel& model) {
  const model::Network& net = model.network();
  const double cap = net.fd.Capacity();
  Eigen::VectorXd u_max = Eigen::VectorXd::Constant(model.num_inputs(), cap);
  u_max(0) = cap * net.Lanes(0);
  u_max(1) = cap * net.Lanes(net.num_sections - 1);
  return u_max;
}

bool InRegionWithGraph(const model::Region& region, const model::MinGraph& graph,
                       const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* values,
                       model::Regime* regime) {
  // Same test as ActmModel::InRegion: the box, then the allowed active branches.
  for (int k = 0; k < x.size(); ++k)
    if (x[k] < region.lower[k] || x[k] > region.upper[k]) return false;
  if (region.allowed.empty()) return true;
  graph.EvaluateNodes(x, values, regime);
  for (int j = 0; j < graph.NumNodes(); ++j)
    if (!region.allowed[j][regime->active[j]]) return false;
  return true;
}

Eigen::MatrixXd FreeFlowJacobian(const model::ActmModel& model, const model::StepInputs& nominal) {
  const model::MinGraph graph = model.BuildMinGraph(nominal);
  model::Regime regime;
  regime.active.resize(graph.NumNodes());
  for (int j = 0; j < graph.NumNodes(); ++j) regime.active[j] = graph.nodes[j].free_flow_branch;
  return graph.Jacobian(regime);
}

namespace {

/// One draw of the inputs with its min graph (for region membership).
struct InputDraw {
  model::StepInputs inputs;
  model::MinGraph graph;
};

struct Context {
  const model::ActmModel* model = nullptr;
  const model::Region* region = nullptr;
  const InputDraw* draw = nullptr;
  int n = 0;
  Eigen::VectorXd x, y, fx, fy, values;
  model::Regime regime;
  int64_t evaluations = 0;
  bool InRegion(const Eigen::VectorXd& z) {
    return InRegionWithGraph(*region, draw->graph, z, &values, &regime);
  }
  /// |f(x) - f(y)| / |x - y|, or 0 when the pair is not usable.
  double Quotient(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    const double d = (a - b).norm();
    if (!(d > 1e-14)) return 0.0;
    if (!InRegion(a) || !InRegion(b)) return 0.0;
    model->EvaluateF(a, draw->inputs, fx);
    model->EvaluateF(b, draw->inputs, fy);
    evaluations += 2;
    return (fx - fy).norm() / d;
  }
};

double QuotientObjective(unsigned dim, const double* z, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  c->x = Eigen::Map<const Eigen::VectorXd>(z, c->n);
  c->y = Eigen::Map<const Eigen::VectorXd>(z + c->n, c->n);
  return c->Quotient(c->x, c->y);
}

double SpectralNorm(const Eigen::MatrixXd& J) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J.transpose() * J, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
}

double JacobianObjective(unsigned dim, const double* z, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  c->x = Eigen::Map<const Eigen::VectorXd>(z, c->n);
  if (!c->InRegion(c->x)) return 0.0;
  ++c->evaluations;
  return SpectralNorm(c->model->Jacobian(c->x, c->draw->inputs));
}

/// Turns a point x where |J(x)|_2 is large into a pair (x, x + h v) along J's top
/// right singular vector: a real difference quotient, so a valid lower bound.
double ConfirmJacobian(Context& c, const Eigen::VectorXd& x, const Eigen::VectorXd& width,
                       Eigen::VectorXd* y_out) {
  const Eigen::MatrixXd J = c.model->Jacobian(x, c.draw->inputs);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J.transpose() * J);
  const Eigen::VectorXd v = eig.eigenvectors().col(eig.eigenvectors().cols() - 1);
  double best = 0.0;
  double h = 1e-6 * std::max(width.mean(), 1e-12);
  for (int attempt = 0; attempt < 6; ++attempt, h *= 0.1) {
    for (double sign : {1.0, -1.0}) {
      const Eigen::VectorXd y = x + sign * h * v;
      const double q = c.Quotient(x, y);
      if (q > best) {
        best = q;
        *y_out = y;
      }
    }
    if (best > 0.0) break;
  }
  return best;
}

// The number of input draws of EstimateLipschitz.
constexpr int kPool = 64;

std::vector<InputDraw> DrawInputPool(const model::ActmModel& model, const model::StepInputs& nominal,
                                     const Eigen::VectorXd& u_max, model::Random* rng) {
  std::vector<InputDraw> pool(kPool);
  for (auto& d : pool) {
    d.inputs = nominal;
    d.inputs.u.resize(model.num_inputs());
    for (int k = 0; k < model.num_inputs(); ++k) d.inputs.u[k] = u_max[k] * rng->Uniform();
    model.ValidateInputs(d.inputs);
    d.graph = model.BuildMinGraph(d.inputs);
  }
  return pool;
}

// A start of the local searches: a pair (or a Jacobian point x = y) and its input draw.
struct LipschitzCandidate {
  double value;
  int draw;
  Eigen::VectorXd x, y;
};

// The best `local_starts` (at least 1) candidates, best first.
void KeepTopCandidates(int local_starts, LipschitzCandidate cand, std::vector<LipschitzCandidate>* list) {
  const size_t keep = static_cast<size_t>(std::max(local_starts, 1));
  list->push_back(std::move(cand));
  std::sort(list->begin(), list->end(), [](const LipschitzCandidate& a, const LipschitzCandidate& b) { return a.value > b.value; });
  if (list->size() > keep) list->resize(keep);
}

// A larger lower bound q, from the pair (x, y) at inputs u, becomes the witness.
void RecordLipschitzWitness(double q, const Eigen::VectorXd& u, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                            LipschitzSummary* s) {
  if (q > s->lower_bound) {
    s->lower_bound = q;
    s->witness_x = x;
    s->witness_y = y;
    s->witness_u = u;
  }
}

// The starts of the pair searches: the best random pairs, and the best Jacobian points
// paired at a larger distance along their direction.
std::vector<LipschitzCandidate> PairSearchStarts(const std::vector<LipschitzCandidate>& pairs, const std::vector<LipschitzCandidate>& jacobians,
                                        const model::Region& region) {
  const int n = static_cast<int>(region.lower.size());
  const Eigen::VectorXd width = region.upper - region.lower;
  std::vector<LipschitzCandidate> starts = pairs;
  for (const auto& cand : jacobians) {
    if (cand.y.size() != n || (cand.y - cand.x).norm() == 0.0) continue;
    const Eigen::VectorXd dir = (cand.y - cand.x).normalized();
    LipschitzCandidate st = cand;
    st.y = (cand.x + 0.01 * width.norm() * dir).cwiseMax(region.lower).cwiseMin(region.upper);
    starts.push_back(st);
  }
  return starts;
}

// Certified upper bound: the model encloses the Jacobian over the region's box at
// one input value (its input-limited branches are constants). The hull over the
// input corners u = 0 and u = u_max and over the pool of random inputs covers those
// inputs; docs/verification.md states this limit (no interval in u).
double EnclosedSpectralNormBound(const model::ActmModel& model, const model::Region& region,
                                 const model::StepInputs& nominal, const Eigen::VectorXd& u_max,
                                 const std::vector<InputDraw>& pool) {
  model::JacobianEnclosure hull;
  auto add = [&](const model::StepInputs& in) {
    const model::JacobianEnclosure e = model.EncloseJacobian(region, in);
    if (e.region_empty) return;
    if (hull.lower.size() == 0) {
      hull.lower = e.lower;
      hull.upper = e.upper;
    } else {
      hull.lower = hull.lower.cwiseMin(e.lower);
      hull.upper = hull.upper.cwiseMax(e.upper);
    }
  };
  model::StepInputs corner = nominal;
  corner.u = Eigen::VectorXd::Zero(model.num_inputs());
  add(corner);
  corner.u = u_max;
  add(corner);
  for (const auto& d : pool) add(d.inputs);
  return hull.lower.size() == 0 ? 0.0 : hull.SpectralNormUpperBound();
}

// NLopt local search of the difference quotient over pairs (x, y) in the region's box from
// (x0, y0): the best pair found, x then y.
std::vector<double> SearchPairQuotient(Context* context, const LipschitzOptions& options,
                                       const std::vector<double>& lower2, const std::vector<double>& upper2,
                                       const Eigen::VectorXd& width, const Eigen::VectorXd& x0,
                                       const Eigen::VectorXd& y0) {
  Context& c = *context;
  const int n = c.n;
  nlopt::opt opt(options.local_algorithm.c_str(), 2 * n);
  opt.set_lower_bounds(lower2);
  opt.set_upper_bounds(upper2);
  opt.set_max_objective(QuotientObjective, &c);
  opt.set_maxeval(options.local_max_evaluations);
  opt.set_xtol_rel(1e-10);
  std::vector<double> step(2 * n);
  for (int k = 0; k < n; ++k) step[k] = step[n + k] = 0.02 * std::max(width[k], 1e-9);
  opt.set_initial_step(step);
  std::vector<double> z(2 * n);
  for (int k = 0; k < n; ++k) {
    z[k] = x0[k];
    z[n + k] = y0[k];
  }
  double value = 0.0;
  try {
    opt.optimize(z, value);
  } catch (const std::exception&) {
    // NLopt's roundoff-limited and similar stops keep the best point in z.
  }
  return z;
}

// Nelder-Mead on |J(x)|_2 over the region's box from x0 (piecewise constant: the simplex
// hops between regimes): the best point found.
std::vector<double> SearchJacobianNorm(Context* context, const LipschitzOptions& options,
                                       const std::vector<double>& lower1, const std::vector<double>& upper1,
                                       const Eigen::VectorXd& width, const Eigen::VectorXd& x0) {
  Context& c = *context;
  const int n = c.n;
  nlopt::opt opt(nlopt::LN_NELDERMEAD, n);
  opt.set_lower_bounds(lower1);
  opt.set_upper_bounds(upper1);
  opt.set_max_objective(JacobianObjective, &c);
  opt.set_maxeval(options.local_max_evaluations);
  std::vector<double> step(n);
  for (int k = 0; k < n; ++k) step[k] = 0.1 * std::max(width[k], 1e-9);
  opt.set_initial_step(step);
  std::vector<double> z(x0.data(), x0.data() + n);
  double value = 0.0;
  try {
    opt.optimize(z, value);
  } catch (const std::exception&) {
  }
  return z;
}

// Name the witness regime in the model's terms.
void NameWitnessRegime(const model::ActmModel& model, const model::StepInputs& nominal, LipschitzSummary* summary) {
  LipschitzSummary& s = *summary;
  const int n = model.num_states();
  if (s.witness_x.size() == n) {
    model::StepInputs in = nominal;
    in.u = s.witness_u;
    const model::MinGraph graph = model.BuildMinGraph(in);
    Eigen::VectorXd values;
    model::Regime regime;
    graph.EvaluateNodes(s.witness_x, &values, &regime);
    for (int j = 0; j < graph.NumNodes(); ++j) {
      const auto& node = graph.nodes[j];
      if (regime.active[j] != node.free_flow_branch)
        s.witness_regime.push_back(node.name + ": " + node.branches[regime.active[j]].description);
    }
  }
}

}  // namespace

LipschitzSummary EstimateLipschitz(const model::ActmModel& model, const model::Region& region,
                                   const model::StepInputs& nominal, const LipschitzOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int n = model.num_states();
  std::string error;
  if (!options.IsValid(n, &error)) throw std::invalid_argument("lipschitz options: " + error);
  if (region.lower.size() != n || region.upper.size() != n)
    throw std::invalid_argument(fmt::format("region '{}': box must have size {}", region.name, n));

  LipschitzSummary s;
  s.region_name = region.name;
  s.num_states = n;

  model::Random rng(options.seed);
  auto unit = [&rng]() { return rng.Uniform(); };
  const Eigen::VectorXd width = region.upper - region.lower;
  const Eigen::VectorXd u_max = InputUpperBounds(model);

  // A pool of input draws (each with its min graph, needed for region membership).
  const std::vector<InputDraw> pool = DrawInputPool(model, nominal, u_max, &rng);

  s.upper_bound = EnclosedSpectralNormBound(model, region, nominal, u_max, pool);
  s.enclosures = 2 + kPool;

  Context c;
  c.model = &model;
  c.region = &region;
  c.n = n;
  c.x.resize(n);
  c.y.resize(n);
  c.fx.resize(n);
  c.fy.resize(n);

  auto draw_point = [&](Eigen::VectorXd* z) {
    for (int attempt = 0; attempt < options.max_draws_per_sample; ++attempt) {
      for (int k = 0; k < n; ++k) (*z)[k] = region.lower[k] + width[k] * unit();
      if (c.InRegion(*z)) return true;
      ++s.rejected_draws;
    }
    return false;
  };

  std::vector<LipschitzCandidate> pairs, jacobians;
  auto record_best = [&](double q, int draw, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
    RecordLipschitzWitness(q, pool[draw].inputs.u, x, y, &s);
  };
  auto keep_top = [&](std::vector<LipschitzCandidate>& list, LipschitzCandidate cand) {
    KeepTopCandidates(options.local_starts, std::move(cand), &list);
  };

  Eigen::VectorXd x(n), y(n);
  for (int i = 0; i < options.samples; ++i) {
    const int draw = std::min(kPool - 1, static_cast<int>(unit() * kPool));
    c.draw = &pool[draw];
    // Random pair.
    if (draw_point(&x) && draw_point(&y)) {
      ++s.accepted_samples;
      const double q = c.Quotient(x, y);
      if (q > s.pair_lower_bound) s.pair_lower_bound = q;
      record_best(q, draw, x, y);
      if (pairs.size() < static_cast<size_t>(std::max(options.local_starts, 1)) || q > pairs.back().value)
        keep_top(pairs, {q, draw, x, y});
    }
    // Random Jacobian.
    if (draw_point(&x)) {
      const double norm = SpectralNorm(model.Jacobian(x, c.draw->inputs));
      ++c.evaluations;
      s.jacobian_sampled_max = std::max(s.jacobian_sampled_max, norm);
      if (jacobians.size() < static_cast<size_t>(std::max(options.local_starts, 1)) ||
          norm > jacobians.back().value)
        keep_top(jacobians, {norm, draw, x, x});
    }
  }
  // Confirm the best sampled Jacobians with real pairs.
  for (auto& cand : jacobians) {
    c.draw = &pool[cand.draw];
    const double q = ConfirmJacobian(c, cand.x, width, &cand.y);
    s.jacobian_lower_bound = std::max(s.jacobian_lower_bound, q);
    record_best(q, cand.draw, cand.x, cand.y);
  }

  // NLopt local searches, bounded by the region's box.
  std::vector<double> lower2(2 * n), upper2(2 * n), lower1(n), upper1(n);
  for (int k = 0; k < n; ++k) {
    lower1[k] = lower2[k] = lower2[n + k] = region.lower[k];
    upper1[k] = upper2[k] = upper2[n + k] = region.upper[k];
  }
  // (a) The difference quotient over pairs, from the best random pairs and from the
  //     best Jacobian points paired at a larger distance along their direction.
  const std::vector<LipschitzCandidate> starts = PairSearchStarts(pairs, jacobians, region);
  for (const auto& st : starts) {
    c.draw = &pool[st.draw];
    const std::vector<double> z = SearchPairQuotient(&c, options, lower2, upper2, width, st.x, st.y);
    const Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(z.data(), n);
    const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(z.data() + n, n);
    const double q = c.Quotient(a, b);  // re-evaluate: the reported value is this pair's
    s.local_search_lower_bound = std::max(s.local_search_lower_bound, q);
    record_best(q, st.draw, a, b);
  }
  // (b) |J|_2 over x (piecewise constant: Nelder-Mead's simplex hops between
  //     regimes), then the best point is confirmed by a pair.
  for (const auto& st : jacobians) {
    c.draw = &pool[st.draw];
    const std::vector<double> z = SearchJacobianNorm(&c, options, lower1, upper1, width, st.x);
    const Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(z.data(), n);
    if (!c.InRegion(a)) continue;
    Eigen::VectorXd b;
    const double q = ConfirmJacobian(c, a, width, &b);
    s.local_search_lower_bound = std::max(s.local_search_lower_bound, q);
    if (q > 0.0) record_best(q, st.draw, a, b);
  }
  s.function_evaluations = c.evaluations;

  NameWitnessRegime(model, nominal, &s);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.message = s.lower_bound <= s.upper_bound * (1.0 + 1e-9)
                  ? "bracket consistent"
                  : "inconsistent: a pair's quotient exceeds the certified bound (model defect)";
  return s;
}

}  // namespace rampart::verify
