// Gain rows fitted to training runs (include/rampart/verify/fitted_gain_design.h): one fit
// against the normal equations written out here from the procedure's definition (an
// independent computation on the same open-loop replay), the fit lowering the training
// RMSE of a drifting open loop, and the refusals.
#include "rampart/verify/fitted_gain_design.h"

#include <Eigen/Dense>
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../three_cells_protocol.h"
#include "rampart/model/actm.h"
#include "rampart/model/gain_file.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/replay.h"

namespace rv = rampart::verify;
namespace rm = rampart::model;

namespace {

/// The paper-diagram three cells with demands 30 % off (the open loop drifts), 400 steps;
/// readings every 20-60 s.
rm::Scenario FittedRowsScenario() {
  nlohmann::json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["steps"] = 400;
  j["estimation"]["demand_bias_relative"] = 0.3;
  j["inputs"]["generator"]["mainline_demand_veh_per_s"] = 0.6;
  return rm::ParseScenario(j.dump(), "fitted.json");
}

rv::TrainingRun FittedRowsRun(const rm::Scenario& s, std::uint64_t seed) {
  const rm::ProtocolRun run = rm::SimulateProtocol(s, seed);
  return {"seed " + std::to_string(seed),
          run.estimator_inputs,
          run.readings,
          run.truth.states,
          0.5 * s.network.CriticalDensities(),
          rv::GeometryOf(s, run.schedule, false)};
}

/// L0 = 0 (the open loop) and a region bound of 0.4 rho_c, so most steps have congested sections.
rm::GainFile FittedRowsGains(const rm::Scenario& s, int p) {
  rm::GainFile g;
  const int n = s.network.NumStates();
  g.L = Eigen::MatrixXd::Zero(n, p);
  g.region.name = "uncongested";
  g.region.lower = Eigen::VectorXd::Zero(n);
  g.region.upper = Eigen::VectorXd::Constant(n, 0.4 * s.network.CriticalDensities()[0]);
  return g;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(fitted_gain_design_test)

// One fit (iterations = 1) on the open loop's replay: every fitted row must be
// (sum nu nu' + lambda I)^-1 (sum nu d + lambda L0_i'), the sums over the correction steps
// whose pattern at that section is the row's, d = x[k+1]_i - F(xhat[k])_i.
BOOST_AUTO_TEST_CASE(one_fit_solves_the_regularised_normal_equations) {
  const rm::Scenario s = FittedRowsScenario();
  const rm::ActmModel model(s.network);
  const rv::TrainingRun run = FittedRowsRun(s, 11);
  const int p = static_cast<int>(run.readings.rows()), n = s.network.NumStates(),
            N = s.network.num_sections;
  const rm::GainFile g = FittedRowsGains(s, p);
  rv::FittedGainOptions o;
  o.regularisation = 1e-3;
  o.iterations = 1;
  o.min_pattern_steps = 3;
  const rm::GainSchedule fit = rv::FitGainRows(model, g, {run}, o);
  BOOST_TEST_REQUIRE(fit.fitted());
  const rv::ReplayRun open =
      rv::ReplayObserver(model, g.L, run.geometry.sensor_states, run.inputs, run.readings, run.x0);
  std::map<std::pair<int, int>, std::pair<Eigen::MatrixXd, Eigen::VectorXd>> sums;
  std::map<std::pair<int, int>, int> steps;
  rm::StepInputs in;
  Eigen::VectorXd f(n), nu(p);
  for (int k = 0; k + 1 < open.estimates.cols(); ++k) {
    bool any = false;
    for (int j = 0; j < p; ++j) {
      const bool arrived = !std::isnan(run.readings(j, k));
      nu[j] = arrived ? run.readings(j, k) - open.estimates(run.geometry.sensor_states[j], k) : 0.0;
      any = any || arrived;
    }
    if (!any) continue;
    run.inputs.Get(k, &in);
    model.Step(open.estimates.col(k), in, f);
    for (int i = 1; i <= N; ++i) {
      int pattern = 0;  // bit j: section i - 1 + j above the threshold
      for (int j = 0; j < 3; ++j) {
        const int c = i - 1 + j;
        if (c >= 1 && c <= N && open.estimates(c - 1, k) > g.region.upper[c - 1]) pattern |= 1 << j;
      }
      if (pattern == 0) continue;
      auto& [nn, nd] = sums[{i, pattern}];
      if (nn.size() == 0) {
        nn = Eigen::MatrixXd::Zero(p, p);
        nd = Eigen::VectorXd::Zero(p);
      }
      nn += nu * nu.transpose();
      nd += nu * (run.truth(i - 1, k + 1) - f[i - 1]);
      ++steps[{i, pattern}];
    }
  }
  int expected_rows = 0;
  for (const auto& [key, count] : steps) expected_rows += count >= o.min_pattern_steps;
  BOOST_TEST(static_cast<int>(fit.row_gains.size()) == expected_rows);
  for (const rm::GainSchedule::RowGain& r : fit.row_gains) {
    const auto& [nn, nd] = sums.at({r.section, r.pattern});
    const Eigen::VectorXd l =
        (nn + o.regularisation * Eigen::MatrixXd::Identity(p, p)).ldlt().solve(nd);
    BOOST_TEST(r.training_steps == steps.at({r.section, r.pattern}));
    BOOST_TEST((r.l.transpose() - l).cwiseAbs().maxCoeff() <=
                   1e-9 * std::max(1.0, l.cwiseAbs().maxCoeff()),
               "section " << r.section << ", pattern " << r.pattern << ": " << r.l << " vs "
                          << l.transpose());
  }
}

// The open loop drifts (demands 30 % off): rows fitted on one run and the observer re-run
// with them must track that run better than L0 = 0, and the fit kept is the best iteration.
BOOST_AUTO_TEST_CASE(fitted_rows_beat_the_drifting_open_loop_on_their_run) {
  const rm::Scenario s = FittedRowsScenario();
  const rm::ActmModel model(s.network);
  const rv::TrainingRun run = FittedRowsRun(s, 12);
  const rm::GainFile g = FittedRowsGains(s, static_cast<int>(run.readings.rows()));
  rv::FittedGainOptions o;
  o.regularisation = 1e-4;
  o.min_pattern_steps = 3;
  std::vector<std::string> notes;
  const rm::GainSchedule fit = rv::FitGainRows(model, g, {run}, o, &notes);
  BOOST_TEST_REQUIRE(fit.fitted());
  BOOST_TEST(notes.size() == 4u);  // L0 and three fits
  const rm::GainSelector selector(g.L, g.region.upper, fit);
  const auto rmse = [&](const rm::GainSelector* sel) {
    const rv::ReplayRun r = rv::ReplayObserver(model, g.L, run.geometry.sensor_states, run.inputs,
                                               run.readings, run.x0, nullptr, sel);
    return rv::ComputeMetrics(s.network, run.truth, r.estimates).rmse;
  };
  const double open = rmse(nullptr), fitted = rmse(&selector);
  BOOST_TEST(fitted < 0.8 * open, "fitted " << fitted << ", open loop " << open);
}

BOOST_AUTO_TEST_CASE(invalid_options_and_runs_are_refused) {
  const rm::Scenario s = FittedRowsScenario();
  const rm::ActmModel model(s.network);
  const rv::TrainingRun run = FittedRowsRun(s, 13);
  const rm::GainFile g = FittedRowsGains(s, static_cast<int>(run.readings.rows()));
  rv::FittedGainOptions o;
  std::string error;
  o.regularisation = 0.0;
  BOOST_TEST(!o.IsValid(&error));
  BOOST_TEST(error.find("regularisation") != std::string::npos);
  BOOST_CHECK_THROW(rv::FitGainRows(model, g, {run}, o), std::invalid_argument);
  o = {};
  o.neighbourhood_radius = 3;
  BOOST_CHECK_THROW(rv::FitGainRows(model, g, {run}, o), std::invalid_argument);
  BOOST_CHECK_THROW(rv::FitGainRows(model, g, {}, rv::FittedGainOptions{}), std::invalid_argument);
  rm::GainFile wrong = g;
  wrong.L = Eigen::MatrixXd::Zero(g.L.rows(), g.L.cols() + 1);
  BOOST_CHECK_THROW(rv::FitGainRows(model, wrong, {run}, rv::FittedGainOptions{}),
                    std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()
