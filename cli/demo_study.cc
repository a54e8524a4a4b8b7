// `rampart demo` steps of the paper's numerical study (cli/demo_study.h).
#include "demo_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "rampart/cli/exit_codes.h"
#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/model/output.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/weights_horizon.h"
#include "rampart/verify/linf_check.h"
#include "rampart/verify/lipschitz.h"

namespace rampart::cli {
namespace {

std::string Indent(const std::string& text, const std::string& prefix = "  ") {
  std::string out;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    out += prefix + text.substr(start, end - start) + "\n";
    start = end + 1;
  }
  return out;
}

std::string FirstParagraph(const std::string& text) {
  const size_t end = text.find("\n\n");
  return end == std::string::npos ? text : text.substr(0, end);
}

}  // namespace

void StudyLipschitz(StudyState& s, const model::Scenario& scenario, const StudyIo& io) {
  std::ostream& out = *io.log;
  const design::DesignContext context = design::MakeDesignContext(scenario);
  const model::ActmModel model(scenario.network);
  verify::LipschitzOptions o;
  o.samples = 4000;
  o.local_starts = 4;
  o.local_max_evaluations = 2000;
  const verify::LipschitzSummary full = verify::EstimateLipschitz(model, model.FullRegion(), context.inputs, o);
  out << Indent(full.FullReport(0.5));
  s.summary.push_back(fmt::format(
      "Lipschitz: on the full box {:.4f} <= gamma* <= {:.4f}; the paper's gamma = 0.5 is {}", full.lower_bound,
      full.upper_bound, verify::ToString(full.Verdict(0.5))));
  if (!io.out_dir.empty()) model::WriteFileAtomically(io.out_dir / "lipschitz_full.json", full.ToJson(0.5) + "\n");
}

void StudyDesign(StudyState& s, const model::Scenario& scenario, const StudyIo& io) {
  std::ostream& out = *io.log;
  const design::DesignContext context = design::MakeDesignContext(scenario);
  struct Case {
    std::string label, formulation, region, backend;
  };
  // The paper's problem as printed and as derived (A = I, full box, the paper's
  // alpha = 0.05, mu1 = 1e4, gamma = 0.5), then the design that certifies: one
  // multiplier per min on the uncongested region.
  const std::vector<Case> cases = {
      {"paper, LMI as printed, A = I, full box, gamma = 0.5", "printed", "full", "rampart"},
      {"paper, LMI as derived, A = I, full box, gamma = 0.5", "derived", "full", "rampart"},
      {"multiplier per min, uncongested region", "multiplier", "uncongested", "csdp"},
  };
  for (const Case& c : cases) {
    design::DesignRequest request;
    request.region = design::MakeRegionForProfile(c.region, model::ActmModel(scenario.network), context);
    design::FromString(c.formulation, &request.design.formulation);
    request.design.backend.name = c.backend;
    if (c.formulation != "multiplier") request.problem.gamma = 0.5;
    request.witness_options.samples = 4000;
    const auto start = std::chrono::steady_clock::now();
    design::DesignOutcome outcome = design::RunDesign(context, request);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out << fmt::format("  - {}: {} ({:.2f} s)\n", c.label, outcome.summary.BriefReport(), seconds);
    if (!outcome.summary.is_certified()) {
      out << Indent(FirstParagraph(outcome.refutation), "      ");
      s.summary.push_back(fmt::format("design '{}': {}", c.label, design::ToString(outcome.summary.status)));
      continue;
    }
    // The load-time recheck of every command that opens gains.json (design/gain_recheck.h).
    const design::GainRecheck recheck = design::RecheckGains(outcome.gains, scenario);
    if (!recheck.is_certified()) {
      out << "      the load-time recheck refuses it: " << recheck.Verdict() << "\n";
      s.summary.push_back(fmt::format("design '{}': {}", c.label, recheck.Verdict()));
      s.exit_code = std::max(s.exit_code, kExitFailure);
      continue;
    }
    s.summary.push_back(fmt::format("design '{}': certified, mu = {:.4f}, computed in {:.3f} s", c.label,
                                    outcome.gains.mu, outcome.gains.design_seconds));
    if (!io.out_dir.empty()) {
      design::WriteGainFile(outcome.gains, (io.out_dir / "gains.json").string());
      out << "      wrote gains.json\n";
    }
    s.gains = outcome.gains;
  }
  if (!s.gains) {
    out << "  no certified design: the verification and comparison steps are skipped\n";
    s.exit_code = std::max(s.exit_code, kExitRefuted);
  }
}

void StudyVerify(StudyState& s, const model::Scenario& scenario, const StudyIo& io) {
  std::ostream& out = *io.log;
  if (!s.gains) {
    out << "  skipped (no certified gain)\n";
    return;
  }
  const design::DesignContext context = design::MakeDesignContext(scenario);
  const model::ActmModel model(scenario.network);
  verify::VerifyOptions o;
  o.runs = 200;
  o.steps = 3000;
  o.input_mode = verify::InputMode::kGenerator;
  // The certificate is about free flow: the scenario's generator without its
  // bottleneck and demand-peak episodes (`rampart verify --no-episodes`).
  o.generator = scenario.generator;
  o.generator.bottlenecks.clear();
  o.generator.demand_peaks.clear();
  const verify::VerifySummary v = verify::RunVerification(model, *s.gains, context.inputs, o);
  out << Indent(v.FullReport());
  s.summary.push_back("verify (certified gain): " + v.BriefReport());
  if (v.has_violation()) s.exit_code = std::max(s.exit_code, kExitViolation);
  // The same runs with the estimate projected onto [0, rho_m] in the P-norm (the
  // default of `rampart verify`, docs/verification.md): the certificate holds for
  // that observer too, and far more steps stay inside the region.
  verify::VerifyOptions op = o;
  op.observer_projection = verify::ObserverProjection::kPhysicalBox;
  const verify::VerifySummary vp = verify::RunVerification(model, *s.gains, context.inputs, op);
  out << "  the same runs, estimate projected onto [0, rho_m] in the P-norm:\n"
      << Indent(vp.FullReport());
  s.summary.push_back("verify (certified gain, projected observer): " + vp.BriefReport());
  if (vp.has_violation()) s.exit_code = std::max(s.exit_code, kExitViolation);
  // The check can fail: the same observer claimed with a tenfold smaller mu and a
  // tenfold faster decay (alpha = 0.5): not what was certified.
  design::GainFile bad = *s.gains;
  bad.mu0 *= 1e-2;
  bad.mu2 *= 1e-2;
  bad.mu *= 0.1;
  bad.alpha = 0.5;
  verify::VerifyOptions ob = o;
  ob.runs = 40;
  const verify::VerifySummary vb = verify::RunVerification(model, bad, context.inputs, ob);
  out << fmt::format("  the same gain claimed with mu / 10 = {:.4f} and alpha = 0.5: {}\n", bad.mu,
                     vb.BriefReport());
  s.summary.push_back(fmt::format("verify (claim mu/10, alpha 0.5: not certified): {} in-region violations (exit {})",
                                  vb.violations, vb.has_violation() ? kExitViolation : kExitSuccess));
  if (!io.out_dir.empty()) {
    model::WriteFileAtomically(io.out_dir / "verify.json", v.ToJson() + "\n");
    model::WriteFileAtomically(io.out_dir / "verify_projected.json", vp.ToJson() + "\n");
    model::WriteFileAtomically(io.out_dir / "verify_tampered_mu.json", vb.ToJson() + "\n");
  }
}

void StudyEstimation(StudyState& s, const model::Scenario& scenario, const StudyIo& io) {
  std::ostream& out = *io.log;
  if (!s.gains) {
    out << "  skipped (no certified gain)\n";
    return;
  }
  verify::EstimationStudyOptions o;
  // The design that uses the data (docs/lmi-derivations.md, "Weights from data"): Bw, Dw
  // weighted by the protocol's training run, H = the longest sensor period. It is the
  // table's observer when it certifies; the unweighted gain stays as a row.
  std::optional<design::GainFile> weighted;
  if (scenario.estimation.present) {
    const design::DesignContext context = design::MakeDesignContext(scenario);
    design::DesignRequest request;
    request.region = design::MakeRegionForProfile("uncongested", model::ActmModel(scenario.network), context);
    request.design.formulation = design::Formulation::kMultiplier;
    design::NoiseWeightOptions wo;
    wo.horizon_steps = model::ProtocolWeightsHorizon(scenario);
    request.problem.weights = design::NoiseWeightsFromProtocol(scenario, wo);
    design::DesignOutcome outcome = design::RunDesign(context, request);
    if (outcome.summary.is_certified() && design::RecheckGains(outcome.gains, scenario).is_certified()) {
      out << "  " << request.problem.weights.Report(scenario.network);
      out << fmt::format("  weighted design (multiplier, uncongested, H = {}): certified, mu = {:.4f}\n",
                         wo.horizon_steps, outcome.gains.mu);
      if (!io.out_dir.empty()) {
        design::WriteGainFile(outcome.gains, (io.out_dir / "gains_weighted.json").string());
        out << "  wrote gains_weighted.json\n";
      }
      weighted = outcome.gains;
    } else {
      out << "  weighted design: " << outcome.summary.BriefReport() << " (the unweighted gain is used)\n";
    }
  }
  s.estimation = verify::RunEstimationStudy(scenario, weighted ? &*weighted : &*s.gains, o);
  if (weighted) {
    for (verify::EstimatorResult& r : s.estimation->results)
      if (r.key == "observer") r.name = "certified observer, weighted";
    verify::EstimationStudyOptions plain = o;
    plain.estimators = {"observer"};
    const verify::EstimationStudy p = verify::RunEstimationStudy(scenario, &*s.gains, plain);
    verify::EstimatorResult r = p.results.front();
    r.key = "observer_unweighted";
    r.name = "certified observer, Bw = [I, 0]";
    s.estimation->results.insert(s.estimation->results.begin() + 1, r);
  }
  out << Indent(s.estimation->FullReport());
  s.summary.push_back(s.estimation->BriefReport());
  if (!io.out_dir.empty()) {
    model::WriteFileAtomically(io.out_dir / "estimation.json", s.estimation->ToJson());
    const std::filesystem::path dir = io.out_dir / "estimation_figures";
    std::filesystem::create_directories(dir);
    const auto files = verify::WriteEstimationFigures(dir.string(), scenario.network, *s.estimation);
    out << fmt::format("  wrote estimation.json and {} files in estimation_figures/\n", files.size());
  }
}

void StudyCompare(StudyState& s, const model::Scenario& scenario, const model::Simulation& sim,
                  const StudyIo& io) {
  std::ostream& out = *io.log;
  if (!s.gains) {
    out << "  skipped (no certified gain)\n";
    return;
  }
  verify::CompareOptions o;
  s.comparison = verify::RunComparison(scenario, sim, *s.gains, o);
  out << "  PAPER REPRODUCTION (the seed paper's setting: estimators given the true inputs, no process\n"
         "  disturbance, every sensor every step, noise variance r = 1e-3; this says nothing about\n"
         "  estimation, see the table above): "
      << s.comparison->BriefReport() << "\n";
  s.summary.push_back("paper reproduction (Table II setting): " + s.comparison->BriefReport());
  const model::ActmModel model(scenario.network);
  s.bound = verify::TraceBound(model, sim, *s.gains, s.comparison->observer.estimates);
  out << fmt::format(
      "  the certificate on this run: |z[k]| / zeta[k] <= {:.4f} over {} of {} steps in the region "
      "(first exit at step {}), {} violations\n",
      s.bound->worst_ratio, s.bound->covered_steps, sim.NumSteps() + 1, s.bound->first_exit_step,
      s.bound->violations);
  if (!io.out_dir.empty()) model::WriteFileAtomically(io.out_dir / "compare.json", s.comparison->ToJson() + "\n");
}

void StudyFigures(StudyState& s, const model::Scenario& scenario, const model::Simulation& sim,
                  const StudyIo& io) {
  std::ostream& out = *io.log;
  if (!s.comparison || !s.bound) {
    out << "  skipped (no comparison)\n";
    return;
  }
  if (io.out_dir.empty()) {
    out << "  skipped (no --out folder)\n";
    return;
  }
  const std::filesystem::path dir = io.out_dir / "figures";
  std::filesystem::create_directories(dir);
  const verify::FigureReport r = verify::WriteFigures(
      dir, scenario, sim, *s.comparison, *s.bound,
      fmt::format("{}, {} gain on '{}'", scenario.name, s.gains->formulation, s.gains->region.name));
  out << "  " << r.message << "\n";
  for (const auto& f : r.failures) out << "  gnuplot failed on figures/" << f << "\n";
  for (const auto& p : r.pngs) out << "  figures/" << p << "\n";
  out << "  data (CSV) and editable gnuplot scripts (.gp) are beside them\n";
  s.summary.push_back(fmt::format("figures: {} PNG files ({})", r.pngs.size(), r.message));
}

void StudySummary(StudyState& s, const StudyIo& io) {
  std::ostream& out = *io.log;
  for (const auto& line : s.summary) out << "  - " << line << "\n";
}

}  // namespace rampart::cli
