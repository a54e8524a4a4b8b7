// The deriving recheck of a gain file (include/rampart/design/gain_recheck.h,
// docs/verification.md "What is rechecked on load"). Everything is rebuilt with the
// design's own functions (MakeObserverProblem, MakeRegionForProfile), so a valid file
// compares equal to rounding and a tampered one names its first changed field.
#include "rampart/design/gain_recheck.h"

#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "design_detail.h"
#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/model/input_error.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

using detail::kInf;
/// Derived and stored numbers come from the same code on the same data: they agree
/// bit for bit on one build, to rounding across builds.
constexpr double kRelativeTolerance = 1e-9;
/// The stored certificate's eigenvalues against the recomputed ones (as check-gains did).
constexpr double kCertificateTolerance = 1e-6;

/// Collects the first mismatch.
class Comparison {
 public:
  explicit Comparison(GainRecheck* r) : r_(r) {}
  bool failed() const { return r_->mismatch.has_value(); }
  void Fail(const std::string& field, const std::string& expected, const std::string& found,
            double difference = kInf) {
    if (!r_->mismatch) r_->mismatch = GainMismatch{field, expected, found, difference};
  }
  /// Compares a derived matrix with the stored one, entry by entry (1-based in messages).
  void Matrix(const std::string& field, const MatrixXd& derived, const MatrixXd& stored, const std::string& from) {
    if (failed()) return;
    if (derived.rows() != stored.rows() || derived.cols() != stored.cols()) {
      Fail(field, fmt::format("{} x {} ({})", derived.rows(), derived.cols(), from),
           fmt::format("{} x {}", stored.rows(), stored.cols()));
      return;
    }
    if (derived.size() == 0) return;
    const double scale = std::max(1.0, derived.cwiseAbs().maxCoeff());
    Eigen::Index i = 0, j = 0;
    const double diff = (derived - stored).cwiseAbs().maxCoeff(&i, &j);
    if (!(diff <= kRelativeTolerance * scale))
      Fail(fmt::format("{}[{}][{}]", field, i + 1, j + 1), fmt::format("{:.17g} ({})", derived(i, j), from),
           fmt::format("{:.17g}", stored(i, j)), diff);
  }
  void Vector(const std::string& field, const VectorXd& derived, const VectorXd& stored, const std::string& from) {
    if (failed()) return;
    if (derived.size() != stored.size()) {
      Fail(field, fmt::format("{} entries ({})", derived.size(), from), fmt::format("{}", stored.size()));
      return;
    }
    for (Eigen::Index k = 0; k < derived.size(); ++k) {
      const double diff = std::abs(derived(k) - stored(k));
      if (!(diff <= kRelativeTolerance * std::max(1.0, std::abs(derived(k))))) {
        Fail(fmt::format("{}[{}]", field, k + 1), fmt::format("{:.17g} ({})", derived(k), from),
             fmt::format("{:.17g}", stored(k)), diff);
        return;
      }
    }
  }

 private:
  GainRecheck* r_;
};

/// The state measured by each sensor name "y<k> (<state name>)" (SensorLayout::SensorName).
std::vector<int> StatesOfSensorNames(const model::Network& net, const std::vector<std::string>& names,
                                     Comparison* cmp) {
  std::map<std::string, int> state;
  for (int j = 0; j < net.NumStates(); ++j) state[net.StateName(j)] = j;
  std::vector<int> out;
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string prefix = fmt::format("y{} (", k + 1);
    const std::string& s = names[k];
    const bool shaped = s.size() > prefix.size() + 1 && s.compare(0, prefix.size(), prefix) == 0 && s.back() == ')';
    const auto it = shaped ? state.find(s.substr(prefix.size(), s.size() - prefix.size() - 1)) : state.end();
    if (it == state.end()) {
      cmp->Fail(fmt::format("sensor_names[{}]", k + 1),
                fmt::format("\"y{} (<a state of the embedded scenario, e.g. {}>)\"", k + 1, net.StateName(0)),
                "\"" + s + "\"");
      return {};
    }
    out.push_back(it->second);
  }
  return out;
}

std::string AllowedText(const model::Region& r, size_t j, size_t b) {
  return r.allowed.empty() || r.allowed[j].empty() || r.allowed[j][b] ? "allowed" : "excluded";
}

/// The region the certificate is about, rebuilt: the built-in regions exactly as the
/// design makes them; any other region keeps its box and gets its branch table from it
/// (the union over the input profile of the branches that can be active, as
/// MakeRegionForProfile computes it, which is idempotent on a table it produced).
model::Region DeriveRegion(const model::Region& stored, const model::ActmModel& model, const DesignContext& context,
                           Comparison* cmp) {
  const int n = model.num_states();
  model::Region derived;
  std::string from;
  if (stored.name == "full" || stored.name == "uncongested") {
    derived = MakeRegionForProfile(stored.name, model, context);
    from = fmt::format("the built-in region '{}' of the embedded scenario", stored.name);
  } else {
    if (stored.lower.size() != n || stored.upper.size() != n) {
      cmp->Fail("region.lower/upper", fmt::format("boxes of {} entries (the scenario's states)", n),
                fmt::format("{} and {}", stored.lower.size(), stored.upper.size()));
      return stored;
    }
    derived = stored;
    const model::JacobianEnclosure first = model.EncloseJacobian(stored, context.inputs);
    if (first.region_empty) {
      cmp->Fail("region", "a nonempty region", "one whose allowed branches cannot be active on its box");
      return stored;
    }
    derived.allowed = first.possibly_active;
    AddBranchesActiveOverProfile(stored, model, context, &derived.allowed);
    from = "the branches that can be active on the stored box over the scenario's input profile";
  }
  cmp->Vector("region.lower", derived.lower, stored.lower, from);
  cmp->Vector("region.upper", derived.upper, stored.upper, from);
  if (cmp->failed()) return derived;
  const model::MinGraph g = model.BuildMinGraph(context.inputs);
  if (!stored.allowed.empty() && stored.allowed.size() != derived.allowed.size()) {
    cmp->Fail("region.allowed", fmt::format("{} nodes", derived.allowed.size()),
              fmt::format("{}", stored.allowed.size()));
    return derived;
  }
  for (size_t j = 0; j < derived.allowed.size(); ++j) {
    if (!stored.allowed.empty() && !stored.allowed[j].empty() && stored.allowed[j].size() != derived.allowed[j].size()) {
      cmp->Fail(fmt::format("region.allowed[{}]", j + 1), fmt::format("{} branches", derived.allowed[j].size()),
                fmt::format("{}", stored.allowed[j].size()));
      return derived;
    }
    for (size_t b = 0; b < derived.allowed[j].size(); ++b)
      if (AllowedText(derived, j, b) != AllowedText(stored, j, b)) {
        cmp->Fail(fmt::format("region.allowed[{}][{}]", j + 1, b + 1),
                  fmt::format("{} ({}: {}; {})", AllowedText(derived, j, b), g.nodes[j].name,
                              g.nodes[j].branches[b].description, from),
                  AllowedText(stored, j, b));
        return derived;
      }
  }
  return derived;
}

/// The linear part A as MakeObserverProblem builds it from A_source. A matrix file is
/// read relative to `base_dir`, then as given; when it is not there, the stored A is
/// used (everything derived from A is still rebuilt from it) and a note says so.
bool LinearPart(const GainFile& g, const std::filesystem::path& base_dir, int n, LinearPartOptions* a,
                GainRecheck* r, Comparison* cmp) {
  a->source = g.a_source;
  if (g.a_source == "identity" || g.a_source.rfind("regime:", 0) == 0) return true;
  if (g.a_source.empty()) {
    cmp->Fail("A_source", "\"identity\", \"regime:uncongested\" or the matrix file the design read", "nothing");
    return false;
  }
  namespace fs = std::filesystem;
  fs::path file = g.a_source;
  if (file.is_relative() && !base_dir.empty() && fs::is_regular_file(base_dir / file)) file = base_dir / file;
  if (fs::is_regular_file(file)) {
    cmp->Matrix("A", ReadMatrixFile(file.string(), n), g.A, "read from " + file.string());
    a->matrix = g.A;
    r->derived.push_back("A from " + file.string());
    return !cmp->failed();
  }
  a->matrix = g.A;
  r->notes.push_back(fmt::format(
      "A_source '{}' is not readable here: the stored A is used, and gamma or the multiplier structure is "
      "rebuilt from it",
      g.a_source));
  return true;
}

/// Per formulation, the data beyond (A, C, Bw, Dw, Z) that the design derives from the
/// model and the region. A new formulation adds its case here.
void CompareFormulationData(Formulation f, const ObserverProblem& d, const ProblemInfo& info, const GainFile& g,
                            GainRecheck* r, Comparison* cmp) {
  switch (f) {
    case Formulation::kPrinted:
    case Formulation::kDerived: {
      // gamma bounds the Lipschitz constant of f - (A - I) x on the region: certified
      // when it is at least the enclosure's bound (MakeObserverProblem), else an assumption.
      const double bound = info.gamma_upper_bound;
      const bool covers = g.gamma >= bound * (1.0 - kRelativeTolerance);
      r->derived.push_back(fmt::format("certified Lipschitz bound {:.6g} on the region (stored gamma {:.6g})",
                                       bound, g.gamma));
      if (g.gamma_certified && !covers)
        cmp->Fail("gamma", fmt::format(">= {:.17g} (the certified bound on the region, gamma_certified is true)", bound),
                  fmt::format("{:.17g}", g.gamma), bound - g.gamma);
      else if (!covers)
        r->assumptions.push_back(fmt::format(
            "gamma = {:.6g} is assumed, not certified: the certified bound on region '{}' is {:.6g}", g.gamma,
            g.region.name, bound));
      return;
    }
    case Formulation::kMultiplier: {
      const std::string from = "the min graph of the embedded scenario on the region";
      cmp->Matrix("multiplier_structure.a_eff", d.structure.a_eff, g.a_eff, from);
      cmp->Matrix("multiplier_structure.d_free", d.structure.d_free, g.d_free, from);
      cmp->Matrix("multiplier_structure.branch_a", d.structure.branch_a, g.branch_a, from);
      cmp->Matrix("multiplier_structure.branch_b", d.structure.branch_b, g.branch_b, from);
      if (!cmp->failed() && !g.multiplier_names.empty() && g.multiplier_names != d.structure.names)
        cmp->Fail("multiplier_structure.names", "the free min nodes of the region", "other names");
      r->derived.push_back(fmt::format("multiplier structure ({} free min nodes) from the region", d.structure.num_free()));
      return;
    }
  }
}

/// The noise weights behind Bw and Dw (noise_weights.h): a protocol source is derived
/// again from the embedded scenario's training run; a directory source cannot be read
/// here, so its stored weights are used (Bw and Dw are still rebuilt from them) and a
/// note says so.
bool DeriveWeights(const GainFile& g, const model::Scenario& scenario, NoiseWeights* out, GainRecheck* r,
                   Comparison* cmp) {
  const NoiseWeights& stored = g.noise_weights;
  *out = stored;
  if (stored.source != "protocol") {
    r->notes.push_back(fmt::format(
        "noise weights from the training directory '{}' are not re-derived by the recheck: the stored weights are "
        "used and Bw, Dw rebuilt from them (`rampart design --weights-from {}` derives them again)",
        stored.directory, stored.directory));
    return true;
  }
  if (!scenario.estimation.present) {
    cmp->Fail("noise_weights.source", "\"directory\" (the embedded scenario has no estimation protocol)",
              "\"protocol\"");
    return false;
  }
  if (stored.training_seed != scenario.estimation.training_seed) {
    cmp->Fail("noise_weights.training_seed",
              fmt::format("{} (the embedded scenario's estimation.training_seed)", scenario.estimation.training_seed),
              std::to_string(stored.training_seed));
    return false;
  }
  if (stored.sensor_error_std.size() != scenario.sensors.NumSensors()) {
    cmp->Fail("noise_weights.sensor_error_std_veh_per_m",
              fmt::format("{} entries (the embedded scenario's sensors)", scenario.sensors.NumSensors()),
              std::to_string(stored.sensor_error_std.size()));
    return false;
  }
  const NoiseWeights derived = NoiseWeightsFromProtocol(scenario, stored.options);
  const std::string from = fmt::format("the protocol's training run, seed {}", derived.training_seed);
  // Relative to the largest weight: the weights are small numbers [veh/m].
  const double s = std::max(derived.Scale(), 1e-300);
  cmp->Vector("noise_weights.model_error_std_veh_per_m (/ s)", derived.model_error_std / s, stored.model_error_std / s,
              from);
  cmp->Vector("noise_weights.sensor_error_std_veh_per_m (/ s)", derived.sensor_error_std / s,
              stored.sensor_error_std / s, from);
  if (!cmp->failed() && derived.sensor_periods_steps != stored.sensor_periods_steps)
    cmp->Fail("noise_weights.sensor_periods_steps", "the protocol's periods", "other periods");
  // The data fingerprint is a record, not compared: it is bit-exact, the weights agree to rounding across builds.
  if (cmp->failed()) return false;
  *out = derived;
  r->derived.push_back(fmt::format("noise weights from {} (horizon {} steps)", from, stored.options.horizon_steps));
  return true;
}

/// The schedule's gains are not part of the certificate (docs/lmi-derivations.md, "What a
/// scheduled gain file certifies"); each is derived again from its stored linearisation,
/// q, r and H (model/gain_schedule.h), so an edited gain is refused. The linearisations
/// come from training runs the file does not hold and are not rederived.
bool RecheckSchedule(const GainFile& g, const model::Network& net, const MatrixXd& C, GainRecheck* r,
                     Comparison* cmp) {
  const model::GainSchedule& s = g.schedule;
  if (s.num_sections != net.num_sections) {
    cmp->Fail("schedule.num_sections", fmt::format("{} (the embedded scenario's sections)", net.num_sections),
              std::to_string(s.num_sections));
    return false;
  }
  cmp->Vector("schedule.key_thresholds_veh_per_m",
              model::ScheduleKeyThresholds(g.region.upper, net.JamDensities(), s.key_threshold_fraction, s.num_sections),
              s.key_thresholds, fmt::format("the region's upper bound + {:g} (rho_m - upper)", s.key_threshold_fraction));
  if (cmp->failed()) return false;
  if (s.fitted()) {
    // Fitted rows (verify/fitted_gain_design.h) come from training runs the file does not
    // hold: their numbers cannot be derived again. What is checked: the thresholds above,
    // and that the reader accepted the rows (sections, patterns other than 0, sizes).
    r->derived.push_back(fmt::format("schedule: {} fitted rows on the key thresholds of the region; the rows come from "
                                     "training runs the file does not hold and are not derived again; not part of the "
                                     "certificate",
                                     s.row_gains.size()));
    return true;
  }
  // The Riccati iteration settles to a relative 1e-10: the derived gain agrees to rounding.
  constexpr double kScheduleTolerance = 1e-7;
  for (size_t c = 0; c < s.classes.size(); ++c) {
    const std::string field = fmt::format("schedule.classes[{}].L", c + 1);
    MatrixXd L;
    if (!model::ScheduledClassGain(s, s.classes[c], g.L, C, &L)) {
      cmp->Fail(field, "the steady-state Kalman gain of the stored jacobian", "a jacobian whose Riccati iteration does not settle");
      return false;
    }
    const double scale = std::max(1.0, L.cwiseAbs().maxCoeff());
    Eigen::Index i = 0, j = 0;
    const double diff = (L - s.classes[c].L).cwiseAbs().maxCoeff(&i, &j);
    if (!(diff <= kScheduleTolerance * scale)) {
      cmp->Fail(fmt::format("{}[{}][{}]", field, i + 1, j + 1),
                fmt::format("{:.17g} (the steady-state Kalman gain of the stored jacobian, q = {:g}, r = {:g}, H = {}, "
                            "rows margin {})",
                            L(i, j), s.process_noise_variance, s.measurement_noise_variance, s.correction_interval_steps,
                            s.kalman_rows_margin),
                fmt::format("{:.17g}", s.classes[c].L(i, j)), diff);
      return false;
    }
  }
  r->derived.push_back(fmt::format("schedule: the gains of its {} classes from their stored linearisations "
                                   "(q = {:g}, r = {:g}, H = {}); not part of the certificate",
                                   s.classes.size(), s.process_noise_variance, s.measurement_noise_variance,
                                   s.correction_interval_steps));
  return true;
}

void CompareStoredCertificate(const GainFile& g, GainRecheck* r) {
  const Certificate& now = r->certificate;
  const Certificate& stored = g.certificate;
  r->stored_certificate_matches = false;
  if (stored.blocks.size() != now.blocks.size()) {
    r->stored_certificate_difference =
        fmt::format("the file states {} certificate blocks, the recheck has {}", stored.blocks.size(), now.blocks.size());
    return;
  }
  auto close = [&](double a, double b) {
    return std::abs(a - b) <= kCertificateTolerance * std::max(std::abs(b), std::abs(now.required_margin));
  };
  for (size_t k = 0; k < now.blocks.size(); ++k)
    if (stored.blocks[k].name != now.blocks[k].name || !close(stored.blocks[k].max_eigenvalue, now.blocks[k].max_eigenvalue)) {
      r->stored_certificate_difference = fmt::format("the file states lambda_max = {:.6e} for '{}', the recheck {:.6e}",
                                                     stored.blocks[k].max_eigenvalue, now.blocks[k].name,
                                                     now.blocks[k].max_eigenvalue);
      return;
    }
  if (!close(stored.p_min_eigenvalue, now.p_min_eigenvalue) || !close(stored.required_margin, now.required_margin)) {
    r->stored_certificate_difference = fmt::format(
        "the file states lambda_min(P) = {:.6e} and a required margin {:.6e}, the recheck {:.6e} and {:.6e}",
        stored.p_min_eigenvalue, stored.required_margin, now.p_min_eigenvalue, now.required_margin);
    return;
  }
  r->stored_certificate_matches = true;
}

}  // namespace

std::string GainMismatch::Describe() const {
  std::string s = fmt::format("{}: derived {}, stored {}", field, expected, found);
  if (std::isfinite(difference)) s += fmt::format(" (difference {:.3e})", difference);
  return s;
}

std::string GainRecheck::Verdict() const {
  if (mismatch) return "REFUSED: the file does not match its own data: " + mismatch->Describe();
  if (!lmis_checked) return "REFUSED: the LMIs were not checked";
  if (!certificate.holds) return "REFUSED: the LMIs do not hold at the stored numbers";
  if (!stored_certificate_matches) return "REFUSED: the stored certificate is not the recomputed one: " + stored_certificate_difference;
  if (!assumptions.empty()) return "NOT CERTIFIED: " + assumptions.front();
  return "certified";
}

GainRecheck RecheckGains(const GainFile& g, const model::Scenario& scenario, const std::filesystem::path& base_dir) {
  GainRecheck r;
  Comparison cmp(&r);
  Formulation f;
  // A switched file (docs/lmi-derivations.md, "switched") is built like a multiplier one; its
  // classes' branch geometry is derived again, class by class, by RecheckSwitchedCertificate.
  const bool switched = g.formulation == "switched";
  if (switched) {
    f = Formulation::kMultiplier;
  } else if (!FromString(g.formulation, &f)) {
    cmp.Fail("formulation", "printed, derived, multiplier or switched", g.formulation);
    return r;
  }
  const model::Network& net = scenario.network;
  const int n = net.NumStates();
  const std::string of_scenario = fmt::format("the embedded scenario '{}': {} sections, {} on-ramps, {} off-ramps",
                                              scenario.name, net.num_sections, net.NumOnRamps(), net.NumOffRamps());
  if (g.C.cols() != n || g.P.rows() != n || g.L.rows() != n || g.A.rows() != n) {
    cmp.Fail("n", fmt::format("{} states ({})", n, of_scenario),
             fmt::format("matrices for {} states (C has {} columns)", g.C.cols(), g.C.cols()));
    return r;
  }
  r.derived.push_back(fmt::format("n = {} from {}", n, of_scenario));

  // Sensors: C from the sensor names (the scenario's own layout when the file has none).
  const std::vector<int> states =
      g.sensor_names.empty() ? scenario.sensors.StateIndices(net) : StatesOfSensorNames(net, g.sensor_names, &cmp);
  if (cmp.failed()) return r;
  const MatrixXd C = SensorMatrix(n, states);
  cmp.Matrix("C", C, g.C,
             g.sensor_names.empty() ? "the embedded scenario's sensors" : fmt::format("{} sensor names", states.size()));
  if (cmp.failed()) return r;
  r.derived.push_back(fmt::format("C from {} sensor names", states.size()));

  const model::ActmModel model(net);
  const DesignContext context = MakeDesignContext(scenario);
  const model::Region region = DeriveRegion(g.region, model, context, &cmp);
  if (cmp.failed()) return r;
  r.derived.push_back("region '" + region.name + "' (box and branch table)");

  ProblemOptions options;
  if (!LinearPart(g, base_dir, n, &options.a, &r, &cmp)) return r;
  // Z = z I with z > 0 is the only performance output the design builds.
  const double z = g.Z.rows() > 0 && g.Z.cols() > 0 ? g.Z(0, 0) : 0.0;
  if (!(z > 0.0) || !std::isfinite(z)) {
    cmp.Fail("Z", "z_scale I_n with z_scale > 0 (the design's performance output)",
             fmt::format("Z[1][1] = {:.17g}", z));
    return r;
  }
  options.z_scale = z;
  options.gamma = -1.0;  // the certified bound, compared below
  options.lipschitz_samples = 0;
  if (g.noise_weights.present() && !DeriveWeights(g, scenario, &options.weights, &r, &cmp)) return r;
  const bool weighted = options.weights.present();
  ProblemInfo info;
  const ObserverProblem d = MakeObserverProblem(model, context.inputs, C, region, options, &info);
  cmp.Matrix("A", d.A, g.A, "A_source '" + g.a_source + "'");
  cmp.Matrix("Bw", d.Bw, g.Bw, weighted ? "the noise weights" : "[I_n, 0]: a disturbance on every state");
  cmp.Matrix("Dw", d.Dw, g.Dw, weighted ? "the noise weights" : "[0, I_p]: noise on every sensor");
  cmp.Matrix("Z", d.Z, g.Z, fmt::format("{:g} I_n", z));
  if (cmp.failed()) return r;
  r.derived.push_back(fmt::format("A ({}), {}, Z = {:g} I", g.a_source,
                                  weighted ? "Bw, Dw from the noise weights" : "Bw = [I, 0], Dw = [0, I]", z));
  if (switched)
    r.derived.push_back(fmt::format("the branch geometry of each of the {} classes from the scenario and the class's region",
                                    g.classes.size()));
  else
    CompareFormulationData(f, d, info, g, &r, &cmp);
  if (cmp.failed()) return r;
  // Y is stored for readers; the recheck uses Y := P L.
  cmp.Matrix("Y", g.P * g.L, g.Y, "P L");
  if (g.mu0_normalised != 0.0 && !(std::abs(g.mu0_normalised - g.mu0 * g.mu1) <=
                                   kRelativeTolerance * std::max(1.0, std::abs(g.mu0 * g.mu1))))
    cmp.Fail("mu0_normalised", fmt::format("{:.17g} (mu0 mu1)", g.mu0 * g.mu1), fmt::format("{:.17g}", g.mu0_normalised),
             std::abs(g.mu0_normalised - g.mu0 * g.mu1));
  if (cmp.failed()) return r;
  if (g.schedule.present() && !RecheckSchedule(g, net, C, &r, &cmp)) return r;

  r.certificate = RecheckCertificate(g);
  r.lmis_checked = true;
  CompareStoredCertificate(g, &r);
  return r;
}

}  // namespace rampart::design
