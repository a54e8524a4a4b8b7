// Scenario -> SUMO network, demand, detectors and outputs (include/rampart/sumo/sumo.h,
// docs/sumo.md).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/io/process.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/sumo/sumo.h"
#include "sumo_xml.h"

namespace rampart::model {
namespace {

// The edgeData output that records the ground truth (truth.add.xml); {} is the period T [s].
constexpr const char* kTruthEdgeDataXml =
    "<additional>\n  <edgeData id=\"truth\" file=\"edgedata.xml\" period=\"{:.6g}\" withInternal=\"false\" "
    "excludeEmpty=\"false\" writeAttributes=\"sampledSeconds departed arrived entered left speed\"/>\n"
    "</additional>\n";

// The SUMO configuration (sim.sumocfg); {} are the end time [s], the step length [s] and the seed.
constexpr const char* kSumoConfigXml =
    "<configuration>\n  <input>\n    <net-file value=\"net.net.xml\"/>\n"
    "    <route-files value=\"demand.rou.xml\"/>\n"
    "    <additional-files value=\"detectors.add.xml,truth.add.xml\"/>\n  </input>\n"
    "  <time>\n    <begin value=\"0\"/>\n    <end value=\"{:.6g}\"/>\n    <step-length value=\"{:.6g}\"/>\n  </time>\n"
    "  <processing>\n    <time-to-teleport value=\"-1\"/>\n  </processing>\n"
    "  <random_number>\n    <seed value=\"{}\"/>\n  </random_number>\n"
    "  <report>\n    <no-step-log value=\"true\"/>\n    <no-warnings value=\"false\"/>\n  </report>\n"
    "</configuration>\n";

namespace fs = std::filesystem;

bool IsExportPeriodMultiple(double period, double step) {
  const double r = period / step;
  return r >= 1.0 - 1e-9 && std::fabs(r - std::round(r)) < 1e-9 * std::max(1.0, r);
}

// Which 0-based section an edge or node name belongs to: "s<i>" or "s<i>-..." -> i - 1.
int SectionOfName(const std::string& id) {
  if (id.size() < 2 || id[0] != 's' || !std::isdigit(static_cast<unsigned char>(id[1]))) return -1;
  size_t j = 1;
  while (j < id.size() && std::isdigit(static_cast<unsigned char>(id[j]))) ++j;
  if (j != id.size() && id[j] != '-') return -1;
  return std::stoi(id.substr(1, j - 1)) - 1;
}

// Per-lane flow q [veh/s] of Krauss car following at speed v with reaction time tau = 1 s,
// vehicle length 5 m and minGap 2.5 m (SUMO defaults): q = v / (v tau + 7.5); inverted.
double SpeedForLaneFlow(double q) {
  const double tau = 1.0, space = 7.5;
  if (q * tau >= 1.0) return -1.0;
  return q * space / (1.0 - q * tau);
}

// One export, its stages in order (ExportSumo): the plain network and netconvert, the
// cells of the converted network, detectors, demand, bridge.json. Every stage writes its
// files; the summary collects counts and warnings.
struct SumoExportRun {
  struct Lane {
    std::string id;
    double length = 0.0;
  };
  struct EdgeInfo {
    std::string id, from, to;
    std::vector<Lane> lanes;
  };

  SumoExportRun(const Scenario& scenario_in, const fs::path& dir_in, const SumoExportOptions& options_in)
      : scenario(scenario_in), dir(dir_in), options(options_in), net(scenario_in.network) {}

  void WriteNetwork();
  void ReadConvertedNetwork();
  void WriteDetectors();
  void WriteDemand();
  void WriteBridge();

  const Scenario& scenario;
  const fs::path& dir;
  const SumoExportOptions& options;
  const Network& net;
  const int N = net.num_sections, NI = net.NumOnRamps(), NO = net.NumOffRamps();
  const double l = net.cell_length, T = net.time_step, vf = net.fd.free_flow_speed;
  const int K = scenario.steps;
  const InputProfile profile = scenario.BuildInputProfile();
  const int n = net.NumStates();
  const int Ps = static_cast<int>(std::lround(options.demand_period_seconds / T));
  const int periods = (K + Ps - 1) / Ps;
  SumoExportSummary summary;
  // What netconvert made: normal edges with their lanes, the edges of each cell, the last
  // piece of each section.
  std::vector<EdgeInfo> edges;
  std::vector<std::vector<std::string>> cell_edges;
  std::vector<int> last_piece;
  std::map<std::string, int> edge_index;
  nlohmann::ordered_json sensors = nlohmann::ordered_json::array();
};

}  // namespace

bool SumoExportOptions::IsValid(double time_step, std::string* error) const {
  if (!IsExportPeriodMultiple(demand_period_seconds, time_step)) {
    if (error) *error = fmt::format("demand period {} s is not a positive multiple of T = {} s",
                                    demand_period_seconds, time_step);
    return false;
  }
  if (!IsExportPeriodMultiple(detector_period_seconds, time_step)) {
    if (error) *error = fmt::format("detector period {} s is not a positive multiple of T = {} s",
                                    detector_period_seconds, time_step);
    return false;
  }
  return true;
}

std::string SumoExportSummary::BriefReport() const {
  return fmt::format("SUMO files in {}: {} flows ({:.0f} vehicles expected), {} induction loops{}",
                     directory.string(), num_flows, expected_vehicles, num_detectors,
                     warnings.empty() ? std::string() : fmt::format("; {} warning(s)", warnings.size()));
}

void SumoExportRun::WriteNetwork() {
  // --- Plain XML network. Mainline nodes n0..nN along x; ramps below/above the line.
  std::string nod = "<nodes>\n";
  nod += fmt::format("  <node id=\"in\" x=\"{:.2f}\" y=\"0\"/>\n", -l);
  for (int i = 0; i <= N; ++i) nod += fmt::format("  <node id=\"n{}\" x=\"{:.2f}\" y=\"0\"/>\n", i, i * l);
  nod += fmt::format("  <node id=\"out\" x=\"{:.2f}\" y=\"0\"/>\n", (N + 1) * l);
  for (int j = 0; j < NI; ++j) {
    const int i = net.on_ramp_sections[j];
    nod += fmt::format("  <node id=\"on{}_src\" x=\"{:.2f}\" y=\"{:.2f}\"/>\n", j + 1, i * l - 0.95 * l, -0.3 * l);
  }
  for (int k = 0; k < NO; ++k) {
    const int i = net.off_ramp_sections[k];
    nod += fmt::format("  <node id=\"off{}_dst\" x=\"{:.2f}\" y=\"{:.2f}\"/>\n", k + 1, (i + 1) * l + 0.95 * l, -0.3 * l);
  }
  nod += "</nodes>\n";
  std::string edg = "<edges>\n";
  auto edge = [&](const std::string& id, const std::string& from, const std::string& to, int lanes) {
    edg += fmt::format(
        "  <edge id=\"{}\" from=\"{}\" to=\"{}\" numLanes=\"{}\" speed=\"{:.4f}\" length=\"{:.2f}\"/>\n", id,
        from, to, lanes, vf, l);
  };
  edge("entry", "in", "n0", net.Lanes(0));
  for (int i = 0; i < N; ++i) edge(fmt::format("s{}", i + 1), fmt::format("n{}", i), fmt::format("n{}", i + 1), net.Lanes(i));
  edge("exit", fmt::format("n{}", N), "out", net.Lanes(N - 1));
  for (int j = 0; j < NI; ++j)
    edge(fmt::format("on{}", j + 1), fmt::format("on{}_src", j + 1), fmt::format("n{}", net.on_ramp_sections[j]), 1);
  for (int k = 0; k < NO; ++k)
    edge(fmt::format("off{}", k + 1), fmt::format("n{}", net.off_ramp_sections[k] + 1), fmt::format("off{}_dst", k + 1), 1);
  edg += "</edges>\n";
  WriteFileAtomically(dir / "net.nod.xml", nod);
  WriteFileAtomically(dir / "net.edg.xml", edg);
  io::RunOptions run;
  run.working_directory = dir;
  run.output = io::Stream::kFile;
  run.output_file = "netconvert.log";
  run.errors = io::Stream::kSameAsOutput;
  if (!io::RunProgram({options.netconvert, "--node-files", "net.nod.xml", "--edge-files", "net.edg.xml",
                       "--ramps.guess", "true", "--no-turnarounds", "true", "-o", "net.net.xml"},
                      run)
           .succeeded())
    throw std::runtime_error(fmt::format("netconvert failed (see {})", (dir / "netconvert.log").string()));
}

void SumoExportRun::ReadConvertedNetwork() {
  // --- Cells from the converted network: section pieces, ramp edges, junction internals.
  const std::string net_path = (dir / "net.net.xml").string();
  const std::vector<sumo_xml::Tag> tags = sumo_xml::Scan(sumo_xml::ReadFile(net_path), net_path);
  std::vector<std::string> internal_nodes;  // node of each internal edge, parallel to `internal`
  std::vector<std::string> internal;
  bool in_normal_edge = false;
  for (const sumo_xml::Tag& t : tags) {
    if (t.name == "edge") {
      const auto f = t.attrs.find("function");
      const std::string& id = sumo_xml::Text(t, "id", net_path);
      if (f != t.attrs.end() && f->second == "internal") {
        const size_t us = id.rfind('_');
        internal.push_back(id);
        internal_nodes.push_back(id.substr(1, us == std::string::npos ? std::string::npos : us - 1));
        in_normal_edge = false;
      } else {
        edges.push_back({id, sumo_xml::Text(t, "from", net_path), sumo_xml::Text(t, "to", net_path), {}});
        in_normal_edge = !t.self_closing;
      }
    } else if (t.name == "/edge") {
      in_normal_edge = false;
    } else if (t.name == "lane" && in_normal_edge) {
      edges.back().lanes.push_back({sumo_xml::Text(t, "id", net_path), sumo_xml::Number(t, "length", net_path)});
    }
  }
  cell_edges.resize(n);
  last_piece.assign(N, -1);
  for (size_t e = 0; e < edges.size(); ++e) {
    const EdgeInfo& info = edges[e];
    edge_index[info.id] = static_cast<int>(e);
    const int s = SectionOfName(info.id);
    if (s >= 0 && s < N) {
      cell_edges[s].push_back(info.id);
      if (info.to == fmt::format("n{}", s + 1)) last_piece[s] = static_cast<int>(e);
    }
  }
  for (int j = 0; j < NI; ++j) cell_edges[net.OnRampStateIndex(j)].push_back(fmt::format("on{}", j + 1));
  for (int k = 0; k < NO; ++k) cell_edges[net.OffRampStateIndex(k)].push_back(fmt::format("off{}", k + 1));
  // A junction's internal edges belong to the section that starts there (node n_i ->
  // section i, 0-based; n_N -> section N - 1); a netconvert split node "s<i>-..." to section i.
  for (size_t e = 0; e < internal.size(); ++e) {
    const std::string& node = internal_nodes[e];
    int s = -1;
    if (node.size() > 1 && node[0] == 'n' && std::all_of(node.begin() + 1, node.end(), ::isdigit))
      s = std::min(std::stoi(node.substr(1)), N - 1);
    else
      s = SectionOfName(node);
    if (s >= 0 && s < N) cell_edges[s].push_back(internal[e]);
  }
  for (int i = 0; i < N; ++i)
    if (last_piece[i] < 0)
      throw std::runtime_error(fmt::format("net.net.xml: no edge of section {} ends at node n{}", i + 1, i + 1));
  for (const char* id : {"entry", "exit"})
    if (!edge_index.count(id)) throw std::runtime_error(fmt::format("net.net.xml: edge '{}' missing", id));
}

void SumoExportRun::WriteDetectors() {
  // --- Detectors: E1 loops on every lane of the measured cell, mid-lane (section: on its
  // last piece, downstream of any acceleration lane).
  const std::vector<int> sensor_states = scenario.sensors.StateIndices(net);
  std::string det = "<additional>\n";
  for (size_t k = 0; k < sensor_states.size(); ++k) {
    const int state = sensor_states[k];
    std::string edge_id;
    if (state < N) edge_id = edges[last_piece[state]].id;
    else if (state < N + NI) edge_id = fmt::format("on{}", state - N + 1);
    else edge_id = fmt::format("off{}", state - N - NI + 1);
    const EdgeInfo& info = edges.at(edge_index.at(edge_id));
    nlohmann::ordered_json loops = nlohmann::ordered_json::array();
    for (const Lane& lane : info.lanes) {
      const std::string id = fmt::format("y{}_{}", k + 1, lane.id);
      det += fmt::format("  <inductionLoop id=\"{}\" lane=\"{}\" pos=\"{:.2f}\" period=\"{:.6g}\" file=\"detectors.xml\"/>\n",
                         id, lane.id, 0.5 * lane.length, options.detector_period_seconds);
      loops.push_back(id);
      ++summary.num_detectors;
    }
    sensors.push_back({{"sensor", static_cast<int>(k) + 1},
                       {"name", scenario.sensors.SensorName(net, static_cast<int>(k))},
                       {"state", state + 1},
                       {"edge", edge_id},
                       {"loops", loops}});
  }
  // --- Downstream capacity f_out below section N's capacity: a speed limit on exit
  // whose Krauss capacity matches (docs/sumo.md: approximate).
  const double capacity_N = net.Lanes(N - 1) * net.fd.Capacity();
  std::string vss;
  double last_speed = -2.0;
  bool limited = false;
  for (int p = 0; p < periods; ++p) {
    const int k0 = p * Ps, k1 = std::min(K, k0 + Ps);
    const double f_out = profile.u.row(1).segment(k0, k1 - k0).mean();
    double speed = vf;
    if (f_out < 0.999 * capacity_N) {
      const double v = SpeedForLaneFlow(f_out / net.Lanes(N - 1));
      if (v > 0.0 && v < vf) {
        speed = std::max(0.5, v);
        limited = true;
      }
    }
    if (std::fabs(speed - last_speed) > 1e-9) {
      vss += fmt::format("    <step time=\"{:.6g}\" speed=\"{:.4f}\"/>\n", k0 * T, speed);
      last_speed = speed;
    }
  }
  if (limited) {
    std::string lanes;
    for (const Lane& lane : edges[edge_index.at("exit")].lanes) lanes += (lanes.empty() ? "" : " ") + lane.id;
    det += fmt::format("  <variableSpeedSign id=\"exit_capacity\" lanes=\"{}\">\n{}  </variableSpeedSign>\n", lanes, vss);
    summary.warnings.push_back(
        "f_out below the capacity of section N is approximated by a speed limit on the exit edge "
        "(Krauss capacity v / (v + 7.5 m) per lane)");
  }
  det += "</additional>\n";
  WriteFileAtomically(dir / "detectors.add.xml", det);
  WriteFileAtomically(dir / "truth.add.xml", fmt::format(kTruthEdgeDataXml, T));
}

void SumoExportRun::WriteDemand() {
  // --- Demand: per demand period, each origin's mean demand split over destinations.
  std::string rou = "<routes>\n  <vType id=\"car\" vClass=\"passenger\"/>\n";
  struct Origin {
    std::string edge;
    int section;
    int input;  // row of u
  };
  std::vector<Origin> origins = {{"entry", 0, 0}};
  for (int j = 0; j < NI; ++j) origins.push_back({fmt::format("on{}", j + 1), net.on_ramp_sections[j], 2 + j});
  std::vector<std::string> flows;
  for (int p = 0; p < periods; ++p) {
    const int k0 = p * Ps, k1 = std::min(K, k0 + Ps);
    const double begin = k0 * T, end = k1 * T;
    for (size_t o = 0; o < origins.size(); ++o) {
      const double demand = profile.u.row(origins[o].input).segment(k0, k1 - k0).mean();
      double survive = 1.0;
      std::vector<std::pair<std::string, double>> dest;
      for (int k = 0; k < NO; ++k) {
        if (net.off_ramp_sections[k] < origins[o].section) continue;
        const double beta = profile.beta.row(k).segment(k0, k1 - k0).mean();
        dest.push_back({fmt::format("off{}", k + 1), survive * beta});
        survive *= 1.0 - beta;
      }
      dest.push_back({"exit", survive});
      for (const auto& [to, prob] : dest) {
        const double rate = demand * prob;  // veh/s
        if (!(rate > 1e-9)) continue;
        const std::string arrivals = options.poisson_arrivals ? fmt::format("period=\"exp({:.9g})\"", rate)
                                                              : fmt::format("vehsPerHour=\"{:.9g}\"", 3600.0 * rate);
        rou += fmt::format(
            "  <flow id=\"{}_{}_{}\" type=\"car\" from=\"{}\" to=\"{}\" begin=\"{:.6g}\" end=\"{:.6g}\" {} "
            "departLane=\"best\" departSpeed=\"max\"/>\n",
            origins[o].edge, to, p, origins[o].edge, to, begin, end, arrivals);
        ++summary.num_flows;
        summary.expected_vehicles += rate * (end - begin);
      }
    }
  }
  rou += "</routes>\n";
  // SUMO wants flows sorted by begin time; they are (period-major order).
  WriteFileAtomically(dir / "demand.rou.xml", rou);
  WriteFileAtomically(dir / "sim.sumocfg", fmt::format(kSumoConfigXml, K * T, T, options.sumo_seed));
}

void SumoExportRun::WriteBridge() {
  if (scenario.initial_state.size() == n && scenario.initial_state.cwiseAbs().maxCoeff() > 0.0)
    summary.warnings.push_back("SUMO starts empty: the scenario's initial_state is not reproduced");
  summary.warnings.push_back("the on-ramp parameter xi and the off-ramp exit capacities fcheck are not "
                             "reproduced: SUMO's merge and lane-change models decide ramp flows, off-ramps drain freely");

  nlohmann::ordered_json bridge;
  bridge["format"] = "rampart-sumo-bridge";
  bridge["format_version"] = 1;
  bridge["steps"] = K;
  bridge["time_step_s"] = T;
  bridge["cell_length_m"] = l;
  bridge["demand_period_s"] = options.demand_period_seconds;
  bridge["detector_period_s"] = options.detector_period_seconds;
  bridge["entry_edge"] = "entry";
  bridge["exit_edge"] = "exit";
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (int j = 0; j < n; ++j) cells.push_back({{"state", j + 1}, {"name", net.StateName(j)}, {"edges", cell_edges[j]}});
  bridge["cells"] = cells;
  nlohmann::ordered_json last = nlohmann::ordered_json::array();
  for (int i = 0; i < N; ++i) last.push_back(edges[last_piece[i]].id);
  bridge["section_last_edges"] = last;
  bridge["sensors"] = sensors;
  bridge["warnings"] = summary.warnings;
  // The scenario's own f_out, fcheck and xi per step: convert writes them into inputs.csv
  // (SUMO has no counterpart to measure).
  nlohmann::ordered_json fixed;
  auto steps_of = [&](const Eigen::MatrixXd& m, int r) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (int k = 0; k < K; ++k) a.push_back(m(r, k));
    return a;
  };
  fixed["f_out"] = steps_of(profile.u, 1);
  for (int k = 0; k < NO; ++k) fixed[fmt::format("fcheck_{}", k + 1)] = steps_of(profile.u, 2 + NI + k);
  for (int j = 0; j < NI; ++j) fixed[fmt::format("xi_{}", j + 1)] = steps_of(profile.xi, j);
  for (int k = 0; k < NO; ++k) fixed[fmt::format("beta_{}", k + 1)] = steps_of(profile.beta, k);
  bridge["scenario_inputs"] = fixed;
  bridge["scenario_source"] = scenario.source;
  // Relative input CSV paths in scenario_json resolve against the scenario file's folder.
  std::error_code ec;
  bridge["scenario_base_dir"] =
      fs::is_regular_file(scenario.source, ec) ? fs::absolute(scenario.source).parent_path().string() : std::string();
  bridge["scenario_json"] = scenario.json_text;
  WriteFileAtomically(dir / "bridge.json", bridge.dump(2) + "\n");
  summary.files = {"net.nod.xml", "net.edg.xml", "net.net.xml", "detectors.add.xml", "truth.add.xml",
                   "demand.rou.xml", "sim.sumocfg", "bridge.json"};
}

SumoExportSummary ExportSumo(const Scenario& scenario, const fs::path& dir,
                             const SumoExportOptions& options) {
  const Network& net = scenario.network;
  std::string error;
  if (!options.IsValid(net.time_step, &error)) throw InputError("sumo export options", "", error);
  if (!net.UniformLengths())
    throw InputError(scenario.source, "network.cell_length_m",
                     "one length for every section and ramp (export builds uniform cells; an imported "
                     "corridor already has its SUMO network)",
                     "per-cell lengths");
  if (!net.capacities.empty())
    throw InputError(scenario.source, "network.capacity_veh_per_s",
                     "no per-cell capacities (export builds cells of one diagram; an imported corridor "
                     "already has its SUMO network)",
                     "per-cell capacities");
  SumoExportRun run(scenario, dir, options);
  run.summary.directory = dir;
  run.WriteNetwork();
  run.ReadConvertedNetwork();
  run.WriteDetectors();
  run.WriteDemand();
  run.WriteBridge();
  return run.summary;
}

bool RunSumo(const fs::path& dir, const std::string& sumo_program, std::string* message) {
  if (!io::FindOnPath(sumo_program)) {
    if (message) *message = sumo_program + " not found";
    return false;
  }
  io::RunOptions run;
  run.working_directory = dir;
  run.output = io::Stream::kFile;
  run.output_file = "sumo.log";
  run.errors = io::Stream::kSameAsOutput;
  if (!io::RunProgram({sumo_program, "-c", "sim.sumocfg"}, run).succeeded()) {
    if (message) *message = fmt::format("sumo failed (see {})", (dir / "sumo.log").string());
    return false;
  }
  return true;
}

}  // namespace rampart::model
