// Sweep specs: parsing, validation and expansion into items (docs/file-formats.md,
// "sweep spec"). Every error names the spec field ("grid.alpha", "items[2].scenario").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/sweep/sweep.h"
#include "rampart/io/enum_names.h"

namespace rampart::sweep {

using verify::RunSeed;
using verify::VerifyOptions;
namespace {

using Json = nlohmann::json;

const std::vector<std::string> kItemKeys = {"scenario", "layout", "region", "formulation", "alpha", "seed"};

class SpecReader {
 public:
  SpecReader(std::string source, std::filesystem::path base) : source_(std::move(source)), base_(std::move(base)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(source_, field, what);
  }
  void AllowOnly(const Json& object, const std::string& field, const std::vector<std::string>& keys) const {
    if (!object.is_object()) Fail(field, "expected a JSON object");
    for (auto it = object.begin(); it != object.end(); ++it)
      if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
        std::string list;
        for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
        Fail(Join(field, it.key()), "unknown key (expected one of: " + list + ")");
      }
  }
  static std::string Join(const std::string& field, const std::string& key) {
    return field.empty() ? key : field + "." + key;
  }
  std::string String(const Json& v, const std::string& field) const {
    if (!v.is_string()) Fail(field, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  double Number(const Json& v, const std::string& field) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) Fail(field, "expected a finite number, got " + v.dump());
    return v.get<double>();
  }
  int64_t Integer(const Json& v, const std::string& field, int64_t lo, int64_t hi) const {
    if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
      Fail(field, fmt::format("expected an integer in [{}, {}], got {}", lo, hi, v.dump()));
    return v.get<int64_t>();
  }
  bool Bool(const Json& v, const std::string& field) const {
    if (!v.is_boolean()) Fail(field, "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  /// A path relative to the spec's folder; must exist.
  std::string ExistingFile(const Json& v, const std::string& field) const {
    std::filesystem::path p = String(v, field);
    if (p.is_relative()) p = base_ / p;
    if (!std::filesystem::is_regular_file(p)) Fail(field, "no such file: " + p.string());
    return p.string();
  }
  std::string OutputPath(const Json& v, const std::string& field) const {
    std::filesystem::path p = String(v, field);
    if (p.empty()) Fail(field, "expected a file name");
    if (p.is_relative()) p = base_ / p;
    return p.string();
  }

  /// Sets one item field from a JSON value.
  void SetItemField(const std::string& key, const Json& v, const std::string& field, SweepItem* item,
                    bool* seed_given) const {
    if (key == "scenario") {
      item->scenario = v.is_string() && v.get<std::string>().empty() ? "" : ExistingFile(v, field);
    } else if (key == "layout") {
      item->layout = String(v, field);
    } else if (key == "region") {
      const std::string r = String(v, field);
      item->region = (r == "full" || r == "uncongested") ? r : ExistingFile(v, field);
    } else if (key == "formulation") {
      const std::string f = String(v, field);
      if (f != "printed" && f != "derived" && f != "multiplier") Fail(field, "expected printed, derived or multiplier, got " + v.dump());
      item->formulation = f;
    } else if (key == "alpha") {
      const double a = Number(v, field);
      if (!(a > 0.0 && a < 1.0)) Fail(field, fmt::format("expected alpha in (0, 1), got {}", a));
      item->alpha = a;
    } else if (key == "seed") {
      item->seed = static_cast<uint64_t>(Integer(v, field, 0, INT64_MAX));
      *seed_given = true;
    }
  }

 private:
  std::string source_;
  std::filesystem::path base_;
};

uint64_t Fnv1a64(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

void ReadVerifyBlock(const SpecReader& r, const Json& v, VerifyCampaign* c) {
  r.AllowOnly(v, "verify",
              {"gains", "runs", "steps", "seed", "shard_runs", "disturbance_bound", "bang_bang_share", "inputs",
               "observer", "no_episodes", "no_projection"});
  if (!v.contains("gains")) r.Fail("verify.gains", "expected the gain file of the campaign");
  c->gains = r.ExistingFile(v["gains"], "verify.gains");
  if (v.contains("runs")) c->options.runs = static_cast<int>(r.Integer(v["runs"], "verify.runs", 1, 100000000));
  if (v.contains("steps")) c->options.steps = static_cast<int>(r.Integer(v["steps"], "verify.steps", 0, 100000000));
  if (v.contains("seed")) c->options.seed = static_cast<uint64_t>(r.Integer(v["seed"], "verify.seed", 0, INT64_MAX));
  if (v.contains("shard_runs"))
    c->shard_runs = static_cast<int>(r.Integer(v["shard_runs"], "verify.shard_runs", 1, 100000000));
  if (v.contains("disturbance_bound")) {
    c->options.disturbance_bound = r.Number(v["disturbance_bound"], "verify.disturbance_bound");
    if (c->options.disturbance_bound < 0) r.Fail("verify.disturbance_bound", "expected a number >= 0");
  }
  if (v.contains("bang_bang_share")) {
    c->options.bang_bang_share = r.Number(v["bang_bang_share"], "verify.bang_bang_share");
    if (c->options.bang_bang_share < 0 || c->options.bang_bang_share > 1)
      r.Fail("verify.bang_bang_share", "expected a number in [0, 1]");
  }
  if (v.contains("inputs")) {
    c->inputs = r.String(v["inputs"], "verify.inputs");
    if (c->inputs != "generator" && c->inputs != "uniform") r.Fail("verify.inputs", "expected generator or uniform");
  }
  if (v.contains("observer")) {
    c->observer = r.String(v["observer"], "verify.observer");
    if (c->observer != "plain" && c->observer != "physical-box" && c->observer != "region-box")
      r.Fail("verify.observer", "expected plain, physical-box or region-box");
  }
  if (v.contains("no_episodes")) c->no_episodes = r.Bool(v["no_episodes"], "verify.no_episodes");
  if (v.contains("no_projection")) c->no_projection = r.Bool(v["no_projection"], "verify.no_projection");
}

const std::vector<std::string> kEstimatorKeys = {"observer", "open_loop", "interpolation", "hold_upstream",
                                                "asm",      "ukf_paper", "ukf_tuned",     "enkf"};

// The "design" block (docs/file-formats.md, "Sweep specs").
void ReadDesignBlock(const SpecReader& r, const Json& d, SweepDesignOptions* o) {
  r.AllowOnly(d, "design", {"mu1", "z_scale", "margin_factor", "witness_samples", "find_witnesses", "search",
                            "weights_from", "weights_horizon", "p_bandwidth", "gain_radius",
                            "solver_max_iterations"});
  if (d.contains("mu1")) o->mu1 = r.Number(d["mu1"], "design.mu1");
  if (d.contains("z_scale")) o->z_scale = r.Number(d["z_scale"], "design.z_scale");
  if (d.contains("margin_factor")) o->margin_factor = r.Number(d["margin_factor"], "design.margin_factor");
  if (d.contains("witness_samples"))
    o->witness_samples = static_cast<int>(r.Integer(d["witness_samples"], "design.witness_samples", 1, 100000000));
  if (d.contains("find_witnesses")) o->find_witnesses = r.Bool(d["find_witnesses"], "design.find_witnesses");
  if (d.contains("search")) o->search = r.Bool(d["search"], "design.search");
  if (d.contains("weights_from")) {
    o->weights_from = r.String(d["weights_from"], "design.weights_from");
    if (o->weights_from != "protocol")
      r.Fail("design.weights_from", "expected \"protocol\" (the scenario's training run), got " + d["weights_from"].dump());
  }
  if (d.contains("weights_horizon"))
    o->weights_horizon = static_cast<int>(r.Integer(d["weights_horizon"], "design.weights_horizon", 0, 100000));
  if (d.contains("p_bandwidth"))
    o->p_bandwidth = static_cast<int>(r.Integer(d["p_bandwidth"], "design.p_bandwidth", 0, 1000000));
  if (d.contains("gain_radius"))
    o->gain_radius = static_cast<int>(r.Integer(d["gain_radius"], "design.gain_radius", 0, 1000000));
  if (d.contains("solver_max_iterations"))
    o->solver_max_iterations =
        static_cast<int>(r.Integer(d["solver_max_iterations"], "design.solver_max_iterations", 1, 100000));
  if (!(o->mu1 > 0)) r.Fail("design.mu1", "expected a number > 0");
}

void ReadEstimateBlock(const SpecReader& r, const Json& v, SweepEstimateOptions* e) {
  r.AllowOnly(v, "estimate", {"run", "estimators", "projection", "runs", "steps", "seed", "claim_level_veh_per_km",
                                  "componentwise_window"});
  if (v.contains("run")) {
    e->run = r.String(v["run"], "estimate.run");
    if (e->run != "test" && e->run != "training" && e->run != "componentwise")
      r.Fail("estimate.run", "expected test, training or componentwise, got " + v["run"].dump());
  }
  const bool componentwise = e->run == "componentwise";
  for (const char* key : {"runs", "steps", "seed", "claim_level_veh_per_km", "componentwise_window"})
    if (v.contains(key) && !componentwise) r.Fail(std::string("estimate.") + key, "only with run \"componentwise\"");
  if (componentwise) {
    for (const char* key : {"estimators", "projection"})
      if (v.contains(key)) r.Fail(std::string("estimate.") + key, "not with run \"componentwise\" (the plain observer alone)");
    if (v.contains("runs")) e->runs = static_cast<int>(r.Integer(v["runs"], "estimate.runs", 1, 100000000));
    if (v.contains("steps")) e->steps = static_cast<int>(r.Integer(v["steps"], "estimate.steps", 0, 100000000));
    if (v.contains("seed")) e->seed = static_cast<uint64_t>(r.Integer(v["seed"], "estimate.seed", 0, INT64_MAX));
    if (v.contains("componentwise_window"))
      e->componentwise_window =
          static_cast<int>(r.Integer(v["componentwise_window"], "estimate.componentwise_window", 0, 100000));
    if (v.contains("claim_level_veh_per_km")) {
      e->claim_level_veh_per_km = r.Number(v["claim_level_veh_per_km"], "estimate.claim_level_veh_per_km");
      if (!(e->claim_level_veh_per_km > 0))
        r.Fail("estimate.claim_level_veh_per_km", "expected a number of veh/km > 0, got " + v["claim_level_veh_per_km"].dump());
    }
  }
  if (v.contains("estimators")) {
    const Json& list = v["estimators"];
    if (!list.is_array() || list.empty()) r.Fail("estimate.estimators", "expected a non-empty array of estimator names");
    e->estimators = {"observer"};
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string field = fmt::format("estimate.estimators[{}]", i);
      const std::string k = r.String(list[i], field);
      if (std::find(kEstimatorKeys.begin(), kEstimatorKeys.end(), k) == kEstimatorKeys.end())
        r.Fail(field, "expected one of observer, open_loop, interpolation, hold_upstream, asm, ukf_paper, ukf_tuned, "
                      "enkf, got " + list[i].dump());
      if (std::find(e->estimators.begin(), e->estimators.end(), k) != e->estimators.end()) {
        if (k == "observer") continue;
        r.Fail(field, "an estimator named once, got " + list[i].dump() + " again");
      }
      // Scored on the training run, a filter tuned on that run would be judged in sample.
      if (e->run == "training" && (k == "ukf_tuned" || k == "enkf"))
        r.Fail(field, "with run \"training\", no filter tuned on that run (ukf_tuned, enkf), got " + list[i].dump());
      e->estimators.push_back(k);
    }
  }
  if (v.contains("projection")) e->projection = r.Bool(v["projection"], "estimate.projection");
}

// The spec's options that are part of every item's key besides the item's own fields: a
// results file of other weights, structure or estimate options is another sweep's.
std::string CampaignKey(const SweepSpec& spec) {
  std::string campaign;
  if (!spec.design.weights_from.empty())
    campaign = fmt::format("weights={};H={};", spec.design.weights_from, spec.design.weights_horizon);
  if (spec.design.p_bandwidth >= 0 || spec.design.gain_radius >= 0)
    campaign += fmt::format("p_bandwidth={};gain_radius={};", spec.design.p_bandwidth, spec.design.gain_radius);
  if (spec.design.solver_max_iterations > 0)
    campaign += fmt::format("solver_max_iterations={};", spec.design.solver_max_iterations);
  if (spec.task == SweepTask::kEstimate) {
    campaign += fmt::format("estimate:run={};projection={};estimators=", spec.estimate.run, spec.estimate.projection);
    for (const std::string& k : spec.estimate.estimators) campaign += k + ",";
    if (spec.estimate.run == "componentwise")
      campaign += fmt::format(";runs={};steps={};seed={};claim_level={:.17g};window={}", spec.estimate.runs,
                              spec.estimate.steps, spec.estimate.seed, spec.estimate.claim_level_veh_per_km,
                              spec.estimate.componentwise_window);
  }
  return campaign;
}

}  // namespace

constexpr io::EnumName<SweepTask> kSweepTaskNames[] = {{SweepTask::kCertify, "certify"},
                                                       {SweepTask::kDesign, "design"},
                                                       {SweepTask::kVerify, "verify"},
                                                       {SweepTask::kEstimate, "estimate"}};

std::string ToString(SweepTask task) { return io::NameOf(task, kSweepTaskNames); }

bool FromString(const std::string& text, SweepTask* task) { return io::ValueOf(text, kSweepTaskNames, task); }

std::string SweepItem::Canonical() const {
  return fmt::format("scenario={};layout={};region={};formulation={};alpha={:.17g};seed={};first_run={};runs={};{}",
                     std::filesystem::path(scenario).filename().string(), layout,
                     region == "full" || region == "uncongested" ? region
                                                                 : std::filesystem::path(region).filename().string(),
                     formulation, alpha, seed, first_run, runs, campaign);
}

std::string SweepItem::Key() const { return fmt::format("{:016x}", Fnv1a64(Canonical())); }

std::vector<std::string> SweepSpec::Columns() const {
  if (task == SweepTask::kVerify)
    return {"item", "key", "status", "gains", "first_run", "runs", "steps", "seed", "worst_ratio", "worst_run",
            "worst_step", "violations", "runs_with_violation", "covered_steps", "uncovered_steps",
            "runs_left_region", "runs_true_state_left", "uncovered_worst_ratio", "uncovered_violations",
            "projected_steps", "projection_expansions", "message", "seconds"};
  std::vector<std::string> columns = {"item",  "key",  "status", "scenario",  "layout",   "num_sensors", "region",
                                      "formulation", "alpha", "seed", "mu", "witnesses", "gain_file"};
  if (task == SweepTask::kEstimate && estimate.run == "componentwise") {
    for (const char* c : {"run", "runs", "steps", "run_seed", "claim_level_veh_per_km", "componentwise_coverage",
                          "mean_bound_veh_per_km", "congested_steps", "congested_claim_steps", "componentwise_violations"})
      columns.push_back(c);
  } else if (task == SweepTask::kEstimate) {
    for (const char* c : {"run", "run_seed", "rmse", "sections_rmse", "free_rmse", "congested_rmse", "mae"})
      columns.push_back(c);
    for (const std::string& k : estimate.estimators)
      if (k != "observer") columns.push_back("rmse_" + k);
  }
  columns.push_back("message");
  columns.push_back("seconds");
  return columns;
}

SweepSpec ParseSweepSpec(const std::string& text, const std::string& source, const std::filesystem::path& base_dir) {
  SpecReader r(source, base_dir);
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw InputError(source, "", std::string("expected a JSON object: ") + e.what());
  }
  r.AllowOnly(j, "",
              {"task", "seed", "output", "gains_dir", "defaults", "grid", "items", "design", "verify", "estimate"});
  SweepSpec spec;
  spec.source = source;
  if (!j.contains("task")) r.Fail("task", "expected certify, design, verify or estimate");
  if (!FromString(r.String(j["task"], "task"), &spec.task))
    r.Fail("task", "expected certify, design, verify or estimate, got " + j["task"].dump());
  if (j.contains("estimate")) {
    if (spec.task != SweepTask::kEstimate) r.Fail("estimate", "only for task estimate");
    ReadEstimateBlock(r, j["estimate"], &spec.estimate);
  }
  if (j.contains("seed")) spec.seed = static_cast<uint64_t>(r.Integer(j["seed"], "seed", 0, INT64_MAX));
  if (j.contains("output")) spec.output = r.OutputPath(j["output"], "output");
  if (j.contains("gains_dir")) {
    if (spec.task != SweepTask::kDesign) r.Fail("gains_dir", "only for task design");
    spec.gains_dir = r.OutputPath(j["gains_dir"], "gains_dir");
  }
  if (j.contains("design")) ReadDesignBlock(r, j["design"], &spec.design);

  if (spec.task == SweepTask::kVerify) {
    for (const char* k : {"grid", "items", "defaults"})
      if (j.contains(k)) r.Fail(k, "not for task verify: its items are the shards of the 'verify' block");
    if (!j.contains("verify")) r.Fail("verify", "expected the verify block (gains, runs, shard_runs, ...)");
    ReadVerifyBlock(r, j["verify"], &spec.verify);
    if (!j["verify"].contains("seed")) spec.verify.options.seed = spec.seed;
    const SweepSpec shards = MakeVerifySweep(spec.verify);
    spec.items = shards.items;
    return spec;
  }
  if (j.contains("verify")) r.Fail("verify", "only for task verify");

  SweepItem defaults;
  bool default_seed = false;
  if (j.contains("defaults")) {
    r.AllowOnly(j["defaults"], "defaults", kItemKeys);
    for (auto it = j["defaults"].begin(); it != j["defaults"].end(); ++it)
      r.SetItemField(it.key(), it.value(), "defaults." + it.key(), &defaults, &default_seed);
  }
  // Grid: the cartesian product in the fixed key order of kItemKeys (the last varies fastest).
  std::vector<std::pair<SweepItem, bool>> expanded;
  if (j.contains("grid")) {
    const Json& g = j["grid"];
    r.AllowOnly(g, "grid", kItemKeys);
    if (g.empty()) r.Fail("grid", "expected at least one key with a non-empty list");
    expanded.push_back({defaults, default_seed});
    for (const std::string& key : kItemKeys) {
      if (!g.contains(key)) continue;
      const Json& values = g[key];
      if (!values.is_array() || values.empty()) r.Fail("grid." + key, "expected a non-empty array");
      std::vector<std::pair<SweepItem, bool>> next;
      for (const auto& base : expanded)
        for (size_t v = 0; v < values.size(); ++v) {
          auto item = base;
          r.SetItemField(key, values[v], fmt::format("grid.{}[{}]", key, v), &item.first, &item.second);
          next.push_back(item);
        }
      expanded.swap(next);
    }
  }
  if (j.contains("items")) {
    const Json& list = j["items"];
    if (!list.is_array() || list.empty()) r.Fail("items", "expected a non-empty array of item objects");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string field = fmt::format("items[{}]", i);
      r.AllowOnly(list[i], field, kItemKeys);
      std::pair<SweepItem, bool> item{defaults, default_seed};
      for (auto it = list[i].begin(); it != list[i].end(); ++it)
        r.SetItemField(it.key(), it.value(), field + "." + it.key(), &item.first, &item.second);
      expanded.push_back(item);
    }
  }
  if (expanded.empty()) r.Fail("grid", "expected a grid or an items list (the spec has no item)");
  const std::string campaign = CampaignKey(spec);
  for (size_t i = 0; i < expanded.size(); ++i) {
    SweepItem item = expanded[i].first;
    item.index = static_cast<int>(i);
    // The item's seed: given, or derived from the spec seed and the item's index.
    if (!expanded[i].second) item.seed = RunSeed(spec.seed, static_cast<int>(i));
    item.campaign = campaign;
    if (spec.design.gain_radius >= 0 && item.formulation == "printed")
      r.Fail("design.gain_radius", "expected the derived or multiplier formulation (the printed LMI has no dilated "
                                   "form), but item " + std::to_string(i) + " is printed");
    spec.items.push_back(item);
  }
  return spec;
}

SweepSpec LoadSweepSpec(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open the sweep spec");
  std::stringstream ss;
  ss << in.rdbuf();
  std::filesystem::path base = std::filesystem::path(path).parent_path();
  return ParseSweepSpec(ss.str(), path, base.empty() ? std::filesystem::path(".") : base);
}

SweepSpec MakeVerifySweep(const VerifyCampaign& campaign) {
  SweepSpec spec;
  spec.source = "verify";
  spec.task = SweepTask::kVerify;
  spec.seed = campaign.options.seed;
  spec.verify = campaign;
  const int total = campaign.options.runs;
  const int shard = std::max(1, campaign.shard_runs);
  const VerifyOptions& o = campaign.options;
  const std::string words =
      fmt::format("steps={};W={:.17g};bang={:.17g};inputs={};observer={};episodes={};projection={};demand={:.17g};"
                  "exit={:.17g}",
                  o.steps, o.disturbance_bound, o.bang_bang_share, campaign.inputs, campaign.observer,
                  !campaign.no_episodes, !campaign.no_projection, o.demand_max_fraction,
                  o.exit_capacity_min_fraction);
  for (int first = 0, index = 0; first < total; first += shard, ++index) {
    SweepItem item;
    item.index = index;
    item.scenario = campaign.gains;
    item.region = "full";
    item.formulation = "";
    item.alpha = 0.0;
    item.seed = campaign.options.seed;
    item.first_run = first;
    item.runs = std::min(shard, total - first);
    item.campaign = words;
    spec.items.push_back(item);
  }
  return spec;
}

}  // namespace rampart::sweep
