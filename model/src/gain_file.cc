// The gain-file format: JSON and .mat encodings, the reader, the size checks and the
// switched bound (include/rampart/model/gain_file.h, docs/file-formats.md "gain file").
#include "rampart/model/gain_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <Eigen/Cholesky>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/io/json.h"
#include "rampart/model/input_error.h"
#include "rampart/model/mat5.h"
#include "gain_schedule_json.h"

namespace rampart::model {

Eigen::MatrixXd GainMatrixFromJson(const std::string& path, const nlohmann::json& v, const std::string& field,
                                   int rows, int cols) {
  if (!v.is_array()) throw InputError(path, field, "an array of rows", v.dump().substr(0, 40));
  const int r = static_cast<int>(v.size());
  const int c = r > 0 && v[0].is_array() ? static_cast<int>(v[0].size()) : 0;
  // Every row's shape before the r x c allocation: [[c numbers], [], [], ...] would
  // otherwise allocate r c doubles for a file of about 3 r + 2 c bytes.
  for (int i = 0; i < r; ++i)
    if (!v[i].is_array() || static_cast<int>(v[i].size()) != c)
      throw InputError(path, fmt::format("{}[{}]", field, i + 1), fmt::format("a row of {} numbers", c),
                       v[i].dump().substr(0, 40));
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j) {
      if (!v[i][j].is_number() || !std::isfinite(v[i][j].get<double>()))
        throw InputError(path, fmt::format("{}[{}][{}]", field, i + 1, j + 1), "a finite number",
                         v[i][j].dump());
      m(i, j) = v[i][j].get<double>();
    }
  }
  if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols))
    throw InputError(path, field, fmt::format("a {} x {} matrix", rows, cols), fmt::format("{} x {}", r, c));
  return m;
}

namespace {

using nlohmann::json;

json MatrixToJson(const Eigen::MatrixXd& m) { return GainMatrixToJson(m); }

json VectorToJson(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

struct Reader {
  const std::string& path;
  const json& root;

  const json& Get(const std::string& field) const {
    if (!root.contains(field)) throw InputError(path, field, "a value", "nothing (field missing)");
    return root.at(field);
  }
  double Number(const std::string& field) const {
    const json& v = Get(field);
    if (!v.is_number()) throw InputError(path, field, "a number", v.dump());
    const double x = v.get<double>();
    if (!std::isfinite(x)) throw InputError(path, field, "a finite number", v.dump());
    return x;
  }
  std::string String(const std::string& field) const {
    const json& v = Get(field);
    if (!v.is_string()) throw InputError(path, field, "a string", v.dump());
    return v.get<std::string>();
  }
  Eigen::MatrixXd Matrix(const std::string& field, int rows = -1, int cols = -1) const {
    return ParseMatrix(Get(field), field, rows, cols);
  }
  Eigen::MatrixXd OptionalMatrix(const std::string& field) const {
    if (!root.contains(field)) return Eigen::MatrixXd();
    return ParseMatrix(root.at(field), field, -1, -1);
  }
  Eigen::MatrixXd ParseMatrix(const json& v, const std::string& field, int rows, int cols) const {
    return GainMatrixFromJson(path, v, field, rows, cols);
  }
  Eigen::VectorXd Vector(const json& v, const std::string& field) const {
    if (!v.is_array()) throw InputError(path, field, "an array of numbers", v.dump().substr(0, 40));
    Eigen::VectorXd x(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) throw InputError(path, fmt::format("{}[{}]", field, i + 1), "a number", v[i].dump());
      x(i) = v[i].get<double>();
    }
    return x;
  }
};

json RegionToJson(const Region& r) {
  json j;
  j["name"] = r.name;
  j["lower"] = VectorToJson(r.lower);
  j["upper"] = VectorToJson(r.upper);
  json allowed = json::array();
  for (const auto& node : r.allowed) allowed.push_back(node);
  j["allowed"] = allowed;
  return j;
}

// The stored multiplier structure of the whole file or of one switched class (both carry
// the same five fields).
template <class WithStructure>
json StructureToJson(const WithStructure& x) {
  json s;
  s["names"] = x.multiplier_names;
  s["a_eff"] = MatrixToJson(x.a_eff);
  s["d_free"] = MatrixToJson(x.d_free);
  s["branch_a"] = MatrixToJson(x.branch_a);
  s["branch_b"] = MatrixToJson(x.branch_b);
  return s;
}

// docs/file-formats.md, "gain file", noise_weights: the training run behind Bw and Dw.
json WeightsToJson(const NoiseWeights& w) {
  json j;
  j["source"] = w.source;
  if (w.source == "directory") j["directory"] = w.directory;
  if (w.source == "protocol") j["training_seed"] = w.training_seed;
  j["horizon_steps"] = w.options.horizon_steps;
  j["floor_relative"] = w.options.floor_relative;
  j["sensor_periods_steps"] = w.sensor_periods_steps;
  j["model_error_std_veh_per_m"] = VectorToJson(w.model_error_std);
  j["sensor_error_std_veh_per_m"] = VectorToJson(w.sensor_error_std);
  j["training_steps"] = w.training_steps;
  j["readings_used"] = w.readings_used;
  j["data_fingerprint"] = fmt::format("{:016x}", w.data_fingerprint);
  j["rule"] = "Bw = [diag(max(model_error_std / s, floor)), 0], Dw = [0, diag(max(sensor_error_std / s, floor))], "
              "s = the largest of both";
  return j;
}

json GainToJson(const GainFile& g) {
  json j;
  j["format"] = g.format;
  j["version"] = g.version;
  j["formulation"] = g.formulation;
  j["region"] = RegionToJson(g.region);
  j["sensor_names"] = g.sensor_names;
  j["n"] = g.C.cols();
  j["p"] = g.C.rows();
  j["q"] = g.Bw.cols();
  j["L"] = MatrixToJson(g.L);
  j["P"] = MatrixToJson(g.P);
  j["Y"] = MatrixToJson(g.Y);
  j["A"] = MatrixToJson(g.A);
  j["A_source"] = g.a_source;
  j["C"] = MatrixToJson(g.C);
  j["Bw"] = MatrixToJson(g.Bw);
  j["Dw"] = MatrixToJson(g.Dw);
  j["Z"] = MatrixToJson(g.Z);
  j["alpha"] = g.alpha;
  j["mu0"] = g.mu0;
  j["mu1"] = g.mu1;
  j["mu2"] = g.mu2;
  j["mu"] = g.mu;
  j["mu0_normalised"] = g.mu0_normalised;
  j["gamma"] = g.gamma;
  j["gamma_certified"] = g.gamma_certified;
  j["gamma_lower_bound"] = g.gamma_lower_bound;
  j["epsilon"] = g.epsilon;
  j["multipliers"] = VectorToJson(g.multipliers);
  if (g.noise_weights.present()) j["noise_weights"] = WeightsToJson(g.noise_weights);
  if (g.formulation == "multiplier") {
    j["multiplier_structure"] = StructureToJson(g);
  }
  if (g.formulation == "switched") {
    // docs/file-formats.md, "gain file", switched formulation: one entry per regime class.
    json classes = json::array();
    for (const RegimeClass& c : g.classes) {
      json jc;
      jc["spec"] = c.spec;
      jc["region"] = RegionToJson(c.region);
      jc["alpha"] = c.alpha;
      jc["beta"] = c.beta;
      if (c.beta_groups.size() > 0) jc["beta_groups"] = VectorToJson(c.beta_groups);
      jc["multipliers"] = VectorToJson(c.multipliers);
      jc["multiplier_structure"] = StructureToJson(c);
      classes.push_back(std::move(jc));
    }
    j["classes"] = classes;
    if (g.disturbance_groups != "single") {
      // docs/file-formats.md, "gain file": the grouped disturbance (docs/lmi-derivations.md).
      json dg;
      dg["mode"] = g.disturbance_groups;
      dg["group_of"] = g.disturbance_group_of;
      dg["scale"] = VectorToJson(g.disturbance_scale);
      dg["scale_source"] = g.disturbance_scale_source;
      j["disturbance_groups"] = dg;
    }
  }
  json scenario = json::parse(g.scenario_json, nullptr, /*allow_exceptions=*/false);
  j["scenario"] = scenario.is_discarded() ? json(g.scenario_json) : scenario;
  json summary = json::parse(g.solver_summary_json, nullptr, false);
  j["solver_summary"] = summary.is_discarded() ? json(g.solver_summary_json) : summary;
  j["design_seconds"] = g.design_seconds;
  j["warnings"] = g.warnings;
  if (!g.tuning_json.empty()) j["tuning"] = json::parse(g.tuning_json);
  if (g.schedule.present()) j["schedule"] = GainScheduleToJson(g.schedule);
  json cert;
  json blocks = json::array();
  for (const Certificate::Block& b : g.certificate.blocks)
    blocks.push_back({{"name", b.name}, {"max_eigenvalue", b.max_eigenvalue}});
  cert["blocks"] = blocks;
  cert["p_min_eigenvalue"] = g.certificate.p_min_eigenvalue;
  cert["margin_factor"] = g.certificate.margin_factor;
  cert["required_margin"] = g.certificate.required_margin;
  cert["holds"] = g.certificate.holds;
  cert["rule"] = "every block B: lambda_max(B) <= -margin_factor * lambda_min(P), Y = P L";
  j["certificate"] = cert;
  return j;
}

NoiseWeights ParseWeights(const std::string& path, const json& v, int n, int p) {
  if (!v.is_object()) throw InputError(path, "noise_weights", "an object", v.dump().substr(0, 40));
  const Reader r{path, v};
  const std::string f = "noise_weights.";
  NoiseWeights w;
  w.source = r.String("source");
  if (w.source != "protocol" && w.source != "directory")
    throw InputError(path, f + "source", "\"protocol\" or \"directory\"", w.source);
  if (w.source == "directory") w.directory = r.String("directory");
  if (w.source == "protocol") {
    const double seed = r.Number("training_seed");
    if (!(seed >= 0.0) || seed != std::floor(seed))
      throw InputError(path, f + "training_seed", "a whole number >= 0", r.Get("training_seed").dump());
    w.training_seed = static_cast<std::uint64_t>(seed);
  }
  const double h = r.Number("horizon_steps");
  if (!(h >= 1.0) || h != std::floor(h) || h > 1e9)
    throw InputError(path, f + "horizon_steps", "a whole number >= 1", r.Get("horizon_steps").dump());
  w.options.horizon_steps = static_cast<int>(h);
  w.options.floor_relative = r.Number("floor_relative");
  if (!(w.options.floor_relative > 0.0 && w.options.floor_relative <= 1.0))
    throw InputError(path, f + "floor_relative", "a number in (0, 1]", r.Get("floor_relative").dump());
  w.model_error_std = r.Vector(r.Get("model_error_std_veh_per_m"), f + "model_error_std_veh_per_m");
  w.sensor_error_std = r.Vector(r.Get("sensor_error_std_veh_per_m"), f + "sensor_error_std_veh_per_m");
  if (w.model_error_std.size() != n)
    throw InputError(path, f + "model_error_std_veh_per_m", fmt::format("{} numbers (one per state)", n),
                     std::to_string(w.model_error_std.size()));
  if (w.sensor_error_std.size() != p)
    throw InputError(path, f + "sensor_error_std_veh_per_m", fmt::format("{} numbers (one per sensor)", p),
                     std::to_string(w.sensor_error_std.size()));
  for (const auto* v : {&w.model_error_std, &w.sensor_error_std})
    if (!v->allFinite() || (v->size() && v->minCoeff() < 0.0))
      throw InputError(path, f + (v == &w.model_error_std ? "model_error_std_veh_per_m" : "sensor_error_std_veh_per_m"),
                       "finite numbers >= 0", "a negative or non-finite value");
  if (!(w.Scale() > 0.0)) throw InputError(path, f + "model_error_std_veh_per_m", "some weight > 0", "all zero");
  if (v.contains("sensor_periods_steps")) w.sensor_periods_steps = v["sensor_periods_steps"].get<std::vector<int>>();
  if (v.contains("training_steps")) w.training_steps = static_cast<int>(r.Number("training_steps"));
  if (v.contains("readings_used")) w.readings_used = static_cast<long long>(r.Number("readings_used"));
  if (v.contains("data_fingerprint")) {
    const std::string hex = r.String("data_fingerprint");
    if (hex.empty() || hex.size() > 16 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
      throw InputError(path, f + "data_fingerprint", "16 hexadecimal digits", hex);
    w.data_fingerprint = std::stoull(hex, nullptr, 16);
  }
  return w;
}

// The multiplier structure of a regime class (classes[c].multiplier_structure) with F multipliers.
void ReadGainClassStructure(const std::string& path, const json& s, const std::string& prefix, int n, int F,
                            RegimeClass* k) {
  const Reader rs{path, s};
  k->a_eff = rs.Matrix("a_eff", n, n);
  k->d_free = F > 0 ? rs.Matrix("d_free", n, F) : Eigen::MatrixXd(n, 0);
  k->branch_a = F > 0 ? rs.Matrix("branch_a", F, n + F) : Eigen::MatrixXd(0, n);
  k->branch_b = F > 0 ? rs.Matrix("branch_b", F, n + F) : Eigen::MatrixXd(0, n);
  if (s.contains("names")) {
    if (!s["names"].is_array()) throw InputError(path, prefix + "names", "an array of strings", s["names"].dump());
    k->multiplier_names = s["names"].get<std::vector<std::string>>();
  }
}

// The region of a regime class (classes[c].region): lower and upper with n numbers each.
void ReadGainClassRegion(const std::string& path, const json& region, const std::string& prefix, int n,
                         Region* out) {
  const Reader rr{path, region};
  out->name = rr.String("name");
  out->lower = rr.Vector(rr.Get("lower"), prefix + "lower");
  out->upper = rr.Vector(rr.Get("upper"), prefix + "upper");
  if (out->lower.size() != n || out->upper.size() != n)
    throw InputError(path, prefix + "lower/upper", fmt::format("{} numbers each", n),
                     fmt::format("{} and {}", out->lower.size(), out->upper.size()));
  if (region.contains("allowed")) out->allowed = region["allowed"].get<std::vector<std::vector<bool>>>();
}

// The regime classes of a switched gain file ("classes").
void ReadGainRegimeClasses(const std::string& path, const Reader& r, int n, GainFile* g) {
  const json& classes = r.Get("classes");
  if (!classes.is_array() || classes.empty())
    throw InputError(path, "classes", "a nonempty array of regime classes", classes.dump().substr(0, 40));
  for (size_t c = 0; c < classes.size(); ++c) {
    const std::string prefix = fmt::format("classes[{}].", c + 1);
    if (!classes[c].is_object()) throw InputError(path, prefix, "an object", classes[c].dump().substr(0, 40));
    const Reader rc{path, classes[c]};
    RegimeClass k;
    k.spec = classes[c].value("spec", std::string());
    k.alpha = rc.Number("alpha");
    k.beta = rc.Number("beta");
    if (!(k.alpha < 1.0)) throw InputError(path, prefix + "alpha", "a number below 1", fmt::format("{}", k.alpha));
    if (!(k.beta >= 0.0)) throw InputError(path, prefix + "beta", "a number >= 0", fmt::format("{}", k.beta));
    if (classes[c].contains("beta_groups")) {
      k.beta_groups = rc.Vector(rc.Get("beta_groups"), prefix + "beta_groups");
      if (!k.beta_groups.allFinite() || (k.beta_groups.size() > 0 && !(k.beta_groups.minCoeff() >= 0.0)))
        throw InputError(path, prefix + "beta_groups", "finite numbers >= 0", "a negative or non-finite value");
    }
    k.multipliers = rc.Vector(rc.Get("multipliers"), prefix + "multipliers");
    ReadGainClassStructure(path, rc.Get("multiplier_structure"), prefix + "multiplier_structure.", n,
                           static_cast<int>(k.multipliers.size()), &k);
    ReadGainClassRegion(path, rc.Get("region"), prefix + "region.", n, &k.region);
    g->classes.push_back(std::move(k));
  }
}

// The disturbance groups of a switched gain file ("disturbance_groups", classes[c].beta_groups;
// docs/lmi-derivations.md, "Disturbance groups"): absent, no class may carry group gains.
void ReadGainDisturbanceGroups(const std::string& path, const Reader& r, int n, int p, int q, GainFile* g) {
  if (!r.root.contains("disturbance_groups")) {
    for (size_t c = 0; c < g->classes.size(); ++c)
      if (g->classes[c].beta_groups.size() > 0)
        throw InputError(path, fmt::format("classes[{}].beta_groups", c + 1),
                         "nothing (the file has no disturbance_groups)", "group gains");
    return;
  }
  const json& dg = r.root["disturbance_groups"];
  if (!dg.is_object()) throw InputError(path, "disturbance_groups", "an object", dg.dump().substr(0, 40));
  const Reader rd{path, dg};
  g->disturbance_groups = rd.String("mode");
  const std::vector<int> expected = DisturbanceGroupMap(g->disturbance_groups, n, p);  // throws on a bad mode
  const json& map = rd.Get("group_of");
  if (!map.is_array())
    throw InputError(path, "disturbance_groups.group_of", "an array of integers", map.dump().substr(0, 40));
  for (const json& v : map) {
    if (!v.is_number_integer())
      throw InputError(path, "disturbance_groups.group_of", "integers", v.dump().substr(0, 40));
    g->disturbance_group_of.push_back(v.get<int>());
  }
  if (static_cast<int>(g->disturbance_group_of.size()) != q)
    throw InputError(path, "disturbance_groups.group_of", fmt::format("{} entries (one per disturbance channel)", q),
                     std::to_string(g->disturbance_group_of.size()));
  const int groups = NumDisturbanceGroups(expected);
  g->disturbance_scale = rd.Vector(rd.Get("scale"), "disturbance_groups.scale");
  if (g->disturbance_scale.size() != groups || !g->disturbance_scale.allFinite() ||
      (groups > 0 && !(g->disturbance_scale.minCoeff() >= 0.0)))
    throw InputError(path, "disturbance_groups.scale", fmt::format("{} finite numbers >= 0", groups),
                     fmt::format("{} entries", g->disturbance_scale.size()));
  if (dg.contains("scale_source")) g->disturbance_scale_source = rd.String("scale_source");
  for (size_t c = 0; c < g->classes.size(); ++c)
    if (g->classes[c].beta_groups.size() != groups)
      throw InputError(path, fmt::format("classes[{}].beta_groups", c + 1),
                       fmt::format("{} numbers (one per disturbance group, mode '{}')", groups, g->disturbance_groups),
                       std::to_string(g->classes[c].beta_groups.size()));
}

GainFile ParseGainJson(const std::string& path, const json& root) {
  if (!root.is_object()) throw InputError(path, "", "a JSON object", root.type_name());
  const Reader r{path, root};
  GainFile g;
  g.format = r.String("format");
  if (g.format != "rampart-gains") throw InputError(path, "format", "\"rampart-gains\"", g.format);
  // Exactly 1: a version this reader does not know (1.7, 2) is refused, never truncated.
  if (r.Number("version") != 1.0)
    throw InputError(path, "version", "1 (the only gain-file format version this rampart reads)",
                     r.Get("version").dump());
  g.version = 1;
  g.formulation = r.String("formulation");
  const bool switched = g.formulation == "switched";
  if (!switched && g.formulation != "printed" && g.formulation != "derived" && g.formulation != "multiplier")
    throw InputError(path, "formulation", "printed, derived, multiplier or switched", g.formulation);
  if (switched && root.contains("schedule"))
    throw InputError(path, "schedule", "no schedule with formulation switched (one gain on every class)", "a schedule");
  g.C = r.Matrix("C");
  const int n = static_cast<int>(g.C.cols()), p = static_cast<int>(g.C.rows());
  if (n == 0 || p == 0) throw InputError(path, "C", "a nonempty p x n matrix", "an empty one");
  g.L = r.Matrix("L", n, p);
  g.P = r.Matrix("P", n, n);
  g.Y = r.Matrix("Y", n, p);
  g.A = r.Matrix("A", n, n);
  g.Bw = r.Matrix("Bw", n, -1);
  const int q = static_cast<int>(g.Bw.cols());
  g.Dw = r.Matrix("Dw", p, q);
  g.Z = r.Matrix("Z", -1, n);
  g.alpha = r.Number("alpha");
  g.mu0 = r.Number("mu0");
  g.mu1 = r.Number("mu1");
  g.mu2 = r.Number("mu2");
  g.mu = r.Number("mu");
  g.gamma = r.Number("gamma");
  g.epsilon = r.Number("epsilon");
  // Impossible constants are bad input (exit 2), not a failed certificate.
  if (!(g.alpha > 0.0 && g.alpha < 1.0)) throw InputError(path, "alpha", "a number in (0, 1)", r.Get("alpha").dump());
  if (!(g.mu1 > 0.0)) throw InputError(path, "mu1", "a number > 0", r.Get("mu1").dump());
  for (const char* field : {"mu0", "mu2", "mu", "gamma", "epsilon"})
    if (!(r.Number(field) >= 0.0)) throw InputError(path, field, "a number >= 0", r.Get(field).dump());
  if (root.contains("mu0_normalised")) g.mu0_normalised = r.Number("mu0_normalised");
  if (root.contains("gamma_lower_bound")) g.gamma_lower_bound = r.Number("gamma_lower_bound");
  if (root.contains("gamma_certified"))
    g.gamma_certified = io::JsonBool(root["gamma_certified"], path, "gamma_certified");
  if (root.contains("A_source")) g.a_source = r.String("A_source");
  g.multipliers = r.Vector(r.Get("multipliers"), "multipliers");
  if (switched) {
    ReadGainRegimeClasses(path, r, n, &g);
    ReadGainDisturbanceGroups(path, r, n, p, q, &g);
  }
  if (g.formulation == "multiplier") {
    const json& s = r.Get("multiplier_structure");
    const Reader rs{path, s};
    g.a_eff = rs.Matrix("a_eff", n, n);
    g.d_free = rs.Matrix("d_free", n, -1);
    const int F = static_cast<int>(g.multipliers.size());
    if (F > 0 && g.d_free.cols() != F)
      throw InputError(path, "multiplier_structure.d_free", fmt::format("{} columns", F),
                       std::to_string(g.d_free.cols()));
    if (F == 0) g.d_free.resize(n, 0);
    g.branch_a = F > 0 ? rs.Matrix("branch_a", F, n + F) : Eigen::MatrixXd(0, n);
    g.branch_b = F > 0 ? rs.Matrix("branch_b", F, n + F) : Eigen::MatrixXd(0, n);
    if (s.contains("names")) g.multiplier_names = s["names"].get<std::vector<std::string>>();
  }
  const json& region = r.Get("region");
  const Reader rr{path, region};
  g.region.name = rr.String("name");
  g.region.lower = rr.Vector(rr.Get("lower"), "region.lower");
  g.region.upper = rr.Vector(rr.Get("upper"), "region.upper");
  if (region.contains("allowed"))
    g.region.allowed = region["allowed"].get<std::vector<std::vector<bool>>>();
  if (root.contains("sensor_names")) g.sensor_names = root["sensor_names"].get<std::vector<std::string>>();
  if (root.contains("scenario"))
    g.scenario_json = root["scenario"].is_string() ? root["scenario"].get<std::string>() : root["scenario"].dump();
  if (root.contains("solver_summary"))
    g.solver_summary_json = root["solver_summary"].is_string() ? root["solver_summary"].get<std::string>()
                                                                : root["solver_summary"].dump();
  if (root.contains("design_seconds")) g.design_seconds = r.Number("design_seconds");
  if (root.contains("warnings")) g.warnings = root["warnings"].get<std::vector<std::string>>();
  if (root.contains("noise_weights")) g.noise_weights = ParseWeights(path, r.Get("noise_weights"), n, p);
  if (root.contains("tuning")) {
    if (!root["tuning"].is_object()) throw InputError(path, "tuning", "an object", root["tuning"].dump().substr(0, 40));
    g.tuning_json = root["tuning"].dump();
  }
  if (root.contains("schedule")) {
    g.schedule = ParseGainSchedule(path, root["schedule"], n, p);
  }
  const json& cert = r.Get("certificate");
  const Reader rc{path, cert};
  g.certificate.margin_factor = rc.Number("margin_factor");
  g.certificate.p_min_eigenvalue = rc.Number("p_min_eigenvalue");
  g.certificate.required_margin = rc.Number("required_margin");
  g.certificate.holds = cert.contains("holds") && cert["holds"].is_boolean() && cert["holds"].get<bool>();
  if (cert.contains("blocks"))
    for (const json& b : cert["blocks"])
      g.certificate.blocks.push_back({b.value("name", ""), b.value("max_eigenvalue", 0.0)});
  return g;
}

}  // namespace

GainFile ReadGainFile(const std::string& path) {
  // io::ReadJsonFile: size and depth limits, duplicate keys, overflow (1e999) with its field.
  const json root = io::ReadJsonFile(path, "a readable gain file");
  try {
    return ParseGainJson(path, root);
  } catch (const json::exception& e) {
    // A value of the wrong type where no field reader checks it.
    throw InputError(path, "", "a gain file with the documented field types (docs/file-formats.md)", e.what());
  }
}

std::string EncodeGainJson(const GainFile& gains) { return GainToJson(gains).dump(1) + "\n"; }

namespace {

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace

std::string EncodeGainMat(const GainFile& gains) {
  const Certificate& cert = gains.certificate;
  Mat5Writer w;
  w.AddString("format", gains.format);
  w.AddScalar("version", gains.version);
  w.AddString("formulation", gains.formulation);
  w.AddString("region_name", gains.region.name);
  w.AddMatrix("region_lower", gains.region.lower);
  w.AddMatrix("region_upper", gains.region.upper);
  w.AddMatrix("L", gains.L);
  w.AddMatrix("P", gains.P);
  w.AddMatrix("Y", gains.Y);
  w.AddMatrix("A", gains.A);
  w.AddMatrix("C", gains.C);
  w.AddMatrix("Bw", gains.Bw);
  w.AddMatrix("Dw", gains.Dw);
  w.AddMatrix("Z", gains.Z);
  w.AddScalar("alpha", gains.alpha);
  w.AddScalar("mu0", gains.mu0);
  w.AddScalar("mu1", gains.mu1);
  w.AddScalar("mu2", gains.mu2);
  w.AddScalar("mu", gains.mu);
  w.AddScalar("gamma", gains.gamma);
  w.AddScalar("epsilon", gains.epsilon);
  w.AddMatrix("multipliers", gains.multipliers);
  if (gains.noise_weights.present()) {
    w.AddString("noise_weights_source", gains.noise_weights.source == "directory" ? gains.noise_weights.directory
                                                                                : "protocol");
    w.AddMatrix("model_error_std", gains.noise_weights.model_error_std);
    w.AddMatrix("sensor_error_std", gains.noise_weights.sensor_error_std);
  }
  if (gains.formulation == "multiplier") {
    w.AddMatrix("a_eff", gains.a_eff);
    w.AddMatrix("d_free", gains.d_free);
    w.AddMatrix("branch_a", gains.branch_a);
    w.AddMatrix("branch_b", gains.branch_b);
  }
  if (gains.formulation == "switched") {
    Eigen::VectorXd alpha(gains.classes.size()), beta(gains.classes.size());
    std::vector<std::string> class_names;
    for (size_t k = 0; k < gains.classes.size(); ++k) {
      alpha(k) = gains.classes[k].alpha;
      beta(k) = gains.classes[k].beta;
      class_names.push_back(gains.classes[k].region.name);
    }
    w.AddMatrix("class_alpha", alpha);
    w.AddMatrix("class_beta", beta);
    if (gains.disturbance_groups != "single") {
      const int groups = NumDisturbanceGroups(gains.disturbance_group_of);
      Eigen::MatrixXd beta_groups = Eigen::MatrixXd::Zero(gains.classes.size(), groups);
      for (size_t k = 0; k < gains.classes.size(); ++k)
        if (gains.classes[k].beta_groups.size() == groups) beta_groups.row(k) = gains.classes[k].beta_groups.transpose();
      Eigen::VectorXd group_of(gains.disturbance_group_of.size());
      for (size_t i = 0; i < gains.disturbance_group_of.size(); ++i) group_of(i) = gains.disturbance_group_of[i] + 1;
      w.AddString("disturbance_groups", gains.disturbance_groups);
      w.AddMatrix("class_beta_groups", beta_groups);
      w.AddMatrix("disturbance_group_of", group_of);
      w.AddMatrix("disturbance_scale", gains.disturbance_scale);
    }
    w.AddString("class_names", Join(class_names, ";"));
  }
  if (gains.schedule.present()) AddGainScheduleMat(gains.schedule, &w);
  w.AddString("sensor_names", Join(gains.sensor_names, ","));
  w.AddString("scenario_json", gains.scenario_json);
  w.AddString("solver_summary_json", gains.solver_summary_json);
  w.AddScalar("design_seconds", gains.design_seconds);
  Eigen::VectorXd eig(cert.blocks.size());
  std::vector<std::string> names;
  for (size_t i = 0; i < cert.blocks.size(); ++i) {
    eig(i) = cert.blocks[i].max_eigenvalue;
    names.push_back(cert.blocks[i].name);
  }
  w.AddMatrix("certificate_max_eigenvalues", eig);
  w.AddString("certificate_block_names", Join(names, ";"));
  w.AddScalar("certificate_p_min_eigenvalue", cert.p_min_eigenvalue);
  w.AddScalar("certificate_margin_factor", cert.margin_factor);
  w.AddScalar("certificate_required_margin", cert.required_margin);
  w.AddScalar("certificate_holds", cert.holds ? 1.0 : 0.0);
  return w.Encode();
}


Scenario EmbeddedScenario(const GainFile& gains, const std::string& path) {
  if (gains.scenario_json.empty()) return DefaultScenario();
  return ParseScenario(gains.scenario_json, path + ": scenario", std::filesystem::path(path).parent_path());
}

void CheckFits(const GainFile& g, const Network& net, const std::string& path) {
  const long n = net.NumStates(), p = g.C.rows();
  const std::string of = fmt::format("(the network's {} states)", n);
  auto fit = [&](const Eigen::MatrixXd& m, long rows, long cols, const char* field, const std::string& why) {
    if ((rows >= 0 && m.rows() != rows) || (cols >= 0 && m.cols() != cols))
      throw InputError(path, field, fmt::format("{} x {} {}", rows >= 0 ? std::to_string(rows) : "any",
                                                cols >= 0 ? std::to_string(cols) : "any", why),
                       fmt::format("{} x {}", m.rows(), m.cols()));
  };
  fit(g.C, -1, n, "C", of);
  fit(g.L, n, p, "L", of);
  fit(g.P, n, n, "P", of);
  fit(g.A, n, n, "A", of);
  fit(g.Bw, n, -1, "Bw", of);
  fit(g.Dw, p, g.Bw.cols(), "Dw", "(p x q)");
  fit(g.Z, -1, n, "Z", of);
  if (g.region.lower.size() != n || g.region.upper.size() != n)
    throw InputError(path, "region", fmt::format("boxes of {} entries {}", n, of),
                     fmt::format("{} and {}", g.region.lower.size(), g.region.upper.size()));
  if (g.schedule.present() && g.schedule.num_sections != net.num_sections)
    throw InputError(path, "schedule.num_sections", fmt::format("{} (the network's sections)", net.num_sections),
                     std::to_string(g.schedule.num_sections));
}

void CheckFits(const GainFile& g, const Scenario& scenario, const std::string& path, bool same_sensors) {
  const Network& net = scenario.network;
  const long p = g.C.rows();
  CheckFits(g, net, path);
  if (same_sensors) {
    if (p != scenario.sensors.NumSensors())
      throw InputError(path, "C", fmt::format("{} sensors (scenario '{}')", scenario.sensors.NumSensors(), scenario.name),
                       std::to_string(p));
    if (!(g.C - scenario.sensors.OutputMatrix(net)).isZero(0.0))
      throw InputError(path, "C", fmt::format("the sensor layout of scenario '{}'", scenario.name), "a different C");
  }
}

std::vector<int> DisturbanceGroupMap(const std::string& mode, int n, int p) {
  std::vector<int> map(n + p, 0);
  if (mode == "single") return map;
  if (mode == "readings-process") {
    for (int i = n; i < n + p; ++i) map[i] = 1;
    return map;
  }
  if (mode == "per-channel") {
    for (int i = 0; i < n + p; ++i) map[i] = i;
    return map;
  }
  throw InputError("disturbance groups", "mode", "single, readings-process or per-channel", mode);
}

int NumDisturbanceGroups(const std::vector<int>& group_of) {
  int groups = 0;
  for (int g : group_of) groups = std::max(groups, g + 1);
  return groups;
}

SwitchedBound SwitchedBound::FromGains(const GainFile& g) {
  SwitchedBound b;
  for (const RegimeClass& c : g.classes) {
    b.alpha.push_back(c.alpha);
    b.beta.push_back(c.beta);
    b.beta_groups.push_back(c.beta_groups);
  }
  b.group_of = g.disturbance_group_of;
  b.mu1 = g.mu1;
  b.mu2 = g.mu2;
  const Eigen::MatrixXd Pi = g.P.ldlt().solve(Eigen::MatrixXd::Identity(g.P.rows(), g.P.cols()));
  b.p_inverse_diagonal = Pi.diagonal();
  return b;
}

double SwitchedBound::Step(double b, double w2, const std::vector<char>& applicable, int* chosen) const {
  double best = -1.0;
  int which = -1;
  for (int c = 0; c < num_classes(); ++c) {
    if (!applicable[c]) continue;
    const double next = (1.0 - alpha[c]) * b + beta[c] * w2;
    if (which < 0 || next < best) {
      best = next;
      which = c;
    }
  }
  if (chosen) *chosen = which;
  return best;
}

double SwitchedBound::StepWith(double b, const Eigen::Ref<const Eigen::VectorXd>& w,
                               const std::vector<char>& applicable, int* chosen) const {
  double best = -1.0;
  int which = -1;
  for (int c = 0; c < num_classes(); ++c) {
    if (!applicable[c]) continue;
    double gain = 0.0;
    if (beta_groups[c].size() > 0 && static_cast<long>(group_of.size()) == w.size()) {
      for (long i = 0; i < w.size(); ++i) gain += beta_groups[c](group_of[i]) * w(i) * w(i);
    } else {
      gain = beta[c] * w.squaredNorm();
    }
    const double next = (1.0 - alpha[c]) * b + gain;
    if (which < 0 || next < best) {
      best = next;
      which = c;
    }
  }
  if (chosen) *chosen = which;
  return best;
}

double SwitchedBound::CellBound(double b, int i) const { return std::sqrt(std::max(0.0, b) * p_inverse_diagonal(i)); }

}  // namespace rampart::model
