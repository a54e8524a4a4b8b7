// Loading a gain file for a run (include/rampart/design/gain_loader.h).
#include "rampart/design/gain_loader.h"

#include <filesystem>

#include <fmt/format.h>

#include "rampart/design/design.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

namespace rampart::design {
namespace {

/// The sensor layout whose output matrix is C, if C is one (unit rows in layout order).
std::optional<model::SensorLayout> LayoutOfOutputMatrix(const Eigen::MatrixXd& C, const model::Network& net,
                                                        const model::SensorLayout& like) {
  model::SensorLayout layout = like;
  layout.sections.clear();
  layout.on_ramps.clear();
  layout.off_ramps.clear();
  const int N = net.num_sections, ni = net.NumOnRamps();
  for (int r = 0; r < C.rows(); ++r) {
    Eigen::Index j = 0;
    if (C.row(r).maxCoeff(&j) != 1.0) return std::nullopt;
    const int s = static_cast<int>(j);
    (s < N ? layout.sections : s < N + ni ? layout.on_ramps : layout.off_ramps).push_back(s < N ? s : s < N + ni ? s - N : s - N - ni);
  }
  if (C.rows() == 0 || !(layout.OutputMatrix(net) - C).isZero(0.0)) return std::nullopt;
  return layout;
}

}  // namespace

model::Scenario EmbeddedScenario(const GainFile& gains, const std::string& path) {
  if (gains.scenario_json.empty()) return model::DefaultScenario();
  return model::ParseScenario(gains.scenario_json, path + ": scenario", std::filesystem::path(path).parent_path());
}

void CheckFits(const GainFile& g, const model::Network& net, const std::string& path) {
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
}

void CheckFits(const GainFile& g, const model::Scenario& scenario, const std::string& path, bool same_sensors) {
  const model::Network& net = scenario.network;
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

LoadedGains LoadGains(const std::string& path, const GainOverrides& overrides) {
  LoadedGains out;
  out.path = path;
  out.gains = ReadGainFile(path);
  model::Scenario embedded = EmbeddedScenario(out.gains, path);
  out.recheck = RecheckGains(out.gains, embedded, std::filesystem::path(path).parent_path());
  if (!out.recheck.is_certified()) {
    const std::string why = fmt::format("{}: {}", path, out.recheck.Verdict());
    if (!overrides.allow_uncertified)
      throw GainFileRefused(why + " (rampart check-gains " + path + " says more; --allow-uncertified runs it anyway)");
    out.warnings.push_back(why + "; run anyway (--allow-uncertified): no bound it reports is certified");
  }
  model::Scenario scenario;
  if (overrides.scenario.empty()) {
    scenario = std::move(embedded);
    // A design with --sensors embeds the scenario as read: run the gain file's layout.
    if (scenario.network.NumStates() == out.gains.C.cols())
      if (auto layout = LayoutOfOutputMatrix(out.gains.C, scenario.network, scenario.sensors)) scenario.sensors = *layout;
    CheckFits(out.gains, scenario, path, /*same_sensors=*/false);
  } else {
    scenario = model::LoadScenario(overrides.scenario);
    CheckFits(out.gains, scenario, path, /*same_sensors=*/true);
  }
  out.context = MakeDesignContext(std::move(scenario));
  out.model.emplace(out.context.scenario.network);
  return out;
}

}  // namespace rampart::design
