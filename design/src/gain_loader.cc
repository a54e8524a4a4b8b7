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
