// Regions and matrices given as files, and the named regions (include/rampart/design/design.h:
// ReadMatrixFile, ReadRegionFile, MakeRegion; docs/file-formats.md, "region file").
#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/design/design.h"
#include "rampart/io/file.h"
#include "rampart/io/json.h"
#include "rampart/model/input_error.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

bool ParseKind(const std::string& s, model::BranchKind* kind) {
  using model::BranchKind;
  for (BranchKind k : {BranchKind::kFreeFlowDemand, BranchKind::kCapacity, BranchKind::kCongestedSupply,
                       BranchKind::kDownstreamSupply, BranchKind::kInput, BranchKind::kMergeShare,
                       BranchKind::kMergeCap})
    if (model::ToString(k) == s) {
      *kind = k;
      return true;
    }
  return false;
}

std::string KindList() {
  return "\"free-flow demand\", \"capacity\", \"congested supply\", \"downstream supply\", "
         "\"input\", \"merge share\", \"merge cap\"";
}
}  // namespace

MatrixXd ReadMatrixFile(const std::string& path, int n) {
  const std::string text = io::ReadFile(path, io::kDefaultMaxFileBytes, "a readable matrix file");
  std::vector<double> values;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '[') {
    const json j = io::ParseJson(text, path);
    if (!j.is_array() || static_cast<int>(j.size()) != n)
      throw InputError(path, "", fmt::format("{} rows", n), j.is_array() ? std::to_string(j.size()) : "no array");
    for (const json& row : j) {
      if (!row.is_array() || static_cast<int>(row.size()) != n)
        throw InputError(path, "", fmt::format("rows of {} numbers", n), row.dump().substr(0, 40));
      for (const json& v : row) {
        if (!v.is_number()) throw InputError(path, "", "numbers", v.dump());
        values.push_back(v.get<double>());
      }
    }
  } else {
    std::istringstream is(text);
    std::string tok;
    while (is >> tok) {
      try {
        size_t used = 0;
        values.push_back(std::stod(tok, &used));
        if (used != tok.size()) throw std::invalid_argument(tok);
      } catch (...) {
        throw InputError(path, "", "whitespace-separated numbers", "'" + tok + "'");
      }
    }
  }
  if (static_cast<int>(values.size()) != n * n)
    throw InputError(path, "", fmt::format("{} x {} = {} numbers", n, n, n * n), std::to_string(values.size()));
  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      A(i, j) = values[i * n + j];
      if (!std::isfinite(A(i, j))) throw InputError(path, fmt::format("({}, {})", i + 1, j + 1), "a finite number", "not finite");
    }
  return A;
}

model::Region ReadRegionFile(const std::string& path, const model::ActmModel& model,
                             const model::StepInputs& inputs) {
  const json j = io::ReadJsonFile(path, "a readable region file (JSON)");
  const io::JsonObject top(j, "", path, {"name", "description", "base", "lower", "upper", "allowed", "allowed_kinds", "nodes"});
  if (top.Has("description")) top.String("description");  // free text, only checked to be a string
  const int n = model.num_states();
  const std::string base = top.StringOr("base", "full");
  if (base != "full" && base != "uncongested")
    throw InputError(path, "base", "\"full\" or \"uncongested\"", base);
  // "uncongested": box [0, rho_c] and every node on its free-flow branch, then widened.
  model::Region r = base == "full" ? model.FullRegion() : model.UncongestedRegion(inputs);
  r.name = top.StringOr("name", path);
  // Every bound lies in [0, rho_m] of its state: densities outside it do not occur.
  const VectorXd jam = model.network().JamDensities();
  auto check = [&](const std::string& field, int state, double value) {
    if (!(value >= 0.0 && value <= jam(state)))
      throw InputError(path, field,
                       fmt::format("a density in [0, rho_m] = [0, {}] veh/m ({})", jam(state),
                                   model.network().StateName(state)),
                       fmt::format("{}", value));
    return value;
  };
  auto bound = [&](const char* field, VectorXd* v) {
    if (!top.Has(field)) return;
    const json& b = j[field];
    if (b.is_number()) {
      const double x = io::JsonNumber(b, path, field);
      for (int k = 0; k < n; ++k) (*v)(k) = check(field, k, x);
    } else if (b.is_array() && static_cast<int>(b.size()) == n) {
      for (int k = 0; k < n; ++k) {
        const std::string f = io::IndexField(field, k);
        (*v)(k) = check(f, k, io::JsonNumber(b[k], path, f));
      }
    } else if (b.is_object()) {
      // {"sections": x, "on_ramps": x, "off_ramps": x}, each a number.
      const io::JsonObject o(b, field, path, {"sections", "on_ramps", "off_ramps"});
      const model::Network& net = model.network();
      auto set = [&](const char* key, int from, int count) {
        if (!o.Has(key)) return;
        const double x = o.Number(key);
        for (int k = from; k < from + count; ++k) (*v)(k) = check(o.Field(key), k, x);
      };
      set("sections", 0, net.num_sections);
      set("on_ramps", net.num_sections, net.NumOnRamps());
      set("off_ramps", net.num_sections + net.NumOnRamps(), net.NumOffRamps());
    } else {
      throw InputError(path, field, fmt::format("a number, an array of {} numbers or an object", n),
                       io::DescribeJson(b));
    }
  };
  bound("lower", &r.lower);
  bound("upper", &r.upper);
  const model::MinGraph g = model.BuildMinGraph(inputs);
  auto parse_kinds = [&](const json& a, const std::string& field) {
    std::vector<model::BranchKind> kinds;
    if (!a.is_array()) throw InputError(path, field, "an array of branch kinds (" + KindList() + ")", a.dump());
    for (const json& k : a) {
      model::BranchKind kind;
      if (!k.is_string() || !ParseKind(k.get<std::string>(), &kind))
        throw InputError(path, field, "branch kinds among " + KindList(), k.dump());
      kinds.push_back(kind);
    }
    return kinds;
  };
  if (r.allowed.empty()) {
    r.allowed.assign(g.NumNodes(), {});
    for (int v = 0; v < g.NumNodes(); ++v) r.allowed[v].assign(g.nodes[v].branches.size(), true);
  }
  if (top.Has("allowed")) {
    // The exact table (node x branch, as in a gain file's region): replaces the base's.
    const json& a = j["allowed"];
    if (!a.is_array() || static_cast<int>(a.size()) != g.NumNodes())
      throw InputError(path, "allowed", fmt::format("an array of {} arrays of booleans (one per min node)", g.NumNodes()),
                       io::DescribeJson(a));
    for (int v = 0; v < g.NumNodes(); ++v) {
      const std::string f = io::IndexField("allowed", v);
      const json& row = a[v];
      if (!row.is_array() || row.size() != g.nodes[v].branches.size())
        throw InputError(path, f, fmt::format("{} booleans (the branches of {})", g.nodes[v].branches.size(), g.nodes[v].name),
                         io::DescribeJson(row));
      for (size_t b = 0; b < row.size(); ++b) {
        if (!row[b].is_boolean()) throw InputError(path, io::IndexField(f, static_cast<int>(b)), "true or false", row[b].dump());
        r.allowed[v][b] = row[b].get<bool>();
      }
    }
  }
  auto restrict = [&](int v, const std::vector<model::BranchKind>& kinds) {
    for (size_t b = 0; b < g.nodes[v].branches.size(); ++b)
      r.allowed[v][b] = std::find(kinds.begin(), kinds.end(), g.nodes[v].branches[b].kind) != kinds.end();
  };
  if (j.contains("allowed_kinds")) {
    const auto kinds = parse_kinds(j["allowed_kinds"], "allowed_kinds");
    for (int v = 0; v < g.NumNodes(); ++v) restrict(v, kinds);
  }
  if (j.contains("nodes")) {
    if (!j["nodes"].is_object()) throw InputError(path, "nodes", "an object {node name prefix: [kinds]}", j["nodes"].dump());
    for (const auto& [prefix, kinds_json] : j["nodes"].items()) {
      const auto kinds = parse_kinds(kinds_json, "nodes." + prefix);
      int matched = 0;
      for (int v = 0; v < g.NumNodes(); ++v)
        if (g.nodes[v].name.rfind(prefix, 0) == 0) {
          restrict(v, kinds);
          ++matched;
        }
      if (matched == 0) throw InputError(path, "nodes." + prefix, "a prefix of some node name (e.g. \"o_3 \")", "no match");
    }
  }
  for (int v = 0; v < g.NumNodes(); ++v) {
    bool any = false;
    for (size_t b = 0; b < g.nodes[v].branches.size(); ++b)
      any = any || (r.allowed[v][b] && std::isfinite(g.nodes[v].branches[b].constant));
    if (!any) throw InputError(path, "allowed", "at least one branch per node", "none for " + g.nodes[v].name);
  }
  return r;
}

std::string RegionFileText(const model::Region& region, const std::string& description) {
  json j = json::object();
  j["name"] = region.name;
  j["description"] = description;
  j["base"] = "full";
  j["lower"] = std::vector<double>(region.lower.data(), region.lower.data() + region.lower.size());
  j["upper"] = std::vector<double>(region.upper.data(), region.upper.data() + region.upper.size());
  if (!region.allowed.empty()) j["allowed"] = region.allowed;
  return j.dump(1) + "\n";
}

model::Region MakeRegion(const std::string& spec, const model::ActmModel& model,
                         const model::StepInputs& inputs) {
  model::Region r;
  if (spec == "full") {
    r = model.FullRegion();
  } else if (spec == "uncongested") {
    r = model.UncongestedRegion(inputs);
  } else {
    r = ReadRegionFile(spec, model, inputs);
  }
  // Tighten: a branch that cannot be active anywhere on the box (interval bounds of
  // the model's enclosure) is removed, so the multiplier geometry is that of the region.
  const model::JacobianEnclosure enc = model.EncloseJacobian(r, inputs);
  if (enc.region_empty) throw InputError("region '" + r.name + "'", "", "a nonempty region", "an empty one");
  if (static_cast<int>(enc.possibly_active.size()) == model.BuildMinGraph(inputs).NumNodes())
    r.allowed = enc.possibly_active;
  return r;
}
}  // namespace rampart::design
