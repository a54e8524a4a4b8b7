// The observer against the baselines engineers run (docs/case-study.md, "Estimation
// under an honest protocol"): RMSE, free / congested split, MAE and time per step of
// every estimator measured in the same run, with the ratios of the targets
// (issue 12: UKF / observer >= 100, EnKF / observer >= 10 per step).
//
// Usage:
//   estimation_bench GAINS.json
//       the embedded paper case study under its honest protocol (training seed 2,
//       test seed 1), GAINS designed for it (`rampart design`, or the demo's gains.json);
//       then the same design weighted by the training run (noise_weights.h) and its row
//   estimation_bench --replay SCENARIO.json GAINS.json TRAIN_DIR TEST_DIR PERIOD_S
//       two runs of another simulator (e.g. `rampart sumo run` with two SUMO seeds):
//       each DIR holds measurements.csv (per step), inputs.csv and states.csv; the
//       readings are aggregated causally over PERIOD_S, the UKF tuned on TRAIN_DIR and
//       every estimator scored on TEST_DIR.
#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <string>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/noise_weights.h"
#include "rampart/model/multirate.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/model/weights_horizon.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/replay.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace rv = rampart::verify;

namespace {

void PrintRatios(const std::vector<rv::EstimatorResult>& results) {
  const rv::EstimatorResult* obs = nullptr;
  for (const auto& r : results)
    if (r.key == "observer") obs = &r;
  if (!obs) return;
  for (const auto& r : results)
    if (r.key != "observer")
      std::cout << fmt::format("  time per step {} / observer: {:.1f}\n", r.name,
                               r.microseconds_per_step / std::max(obs->microseconds_per_step, 1e-9));
}

struct Replay {
  rm::InputProfile inputs;
  Eigen::MatrixXd readings, truth;
};

Replay Load(const rm::Scenario& s, const std::string& dir, const rm::SensorSchedule& schedule) {
  rv::MeasurementReadOptions read;
  const rv::MeasurementSeries m = rv::ReadMeasurementCsv(dir + "/measurements.csv", s.network, s.sensors, read);
  Replay r;
  const int K = m.last_step;
  r.readings = rm::AggregateCausal(m.y, schedule);
  r.inputs = rv::ReadInputCsvWithUnits(dir + "/inputs.csv", s.network, K, s.split_ratio, s.xi);
  r.truth = rv::ReadStatesCsv(dir + "/states.csv", s.network);
  r.truth.conservativeResize(Eigen::NoChange, K + 1);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 2) {
      const rm::Scenario scenario = rm::DefaultScenario();
      const rampart::design::GainFile gains = rampart::design::ReadGainFile(argv[1]);
      rv::EstimationStudyOptions o;
      const rv::EstimationStudy s = rv::RunEstimationStudy(scenario, &gains, o, &std::cerr);
      std::cout << s.FullReport();
      PrintRatios(s.results);
      o.projection = true;
      o.estimators = {"observer"};
      const rv::EstimationStudy p = rv::RunEstimationStudy(scenario, &gains, o, nullptr);
      std::cout << "  with --projection:\n" << p.Table();
      // The design that uses the data (docs/lmi-derivations.md, "Weights from data"):
      // GAINS' formulation and region, Bw and Dw weighted by the training run, H = the
      // longest sensor period (`rampart design --weights-from protocol`).
      const rd::DesignContext context = rd::MakeDesignContext(scenario);
      rd::DesignRequest request;
      request.region = rd::MakeRegionForProfile(gains.region.name, rm::ActmModel(scenario.network), context);
      rd::FromString(gains.formulation, &request.design.formulation);
      rd::NoiseWeightOptions wo;
      wo.horizon_steps = rm::ProtocolWeightsHorizon(scenario);
      request.problem.weights = rd::NoiseWeightsFromProtocol(scenario, wo);
      std::cout << "  " << request.problem.weights.Report(scenario.network);
      const rd::DesignOutcome weighted = rd::RunDesign(context, request);
      if (!weighted.summary.is_certified()) {
        std::cout << "  weighted design: " << weighted.summary.BriefReport() << "\n";
        return 0;
      }
      o.projection = false;
      const rv::EstimationStudy w = rv::RunEstimationStudy(scenario, &weighted.gains, o, nullptr);
      std::cout << fmt::format("  weighted design (H = {}): mu = {:.4f}\n", wo.horizon_steps, weighted.gains.mu)
                << w.Table();
      const rv::EstimatorResult* u = s.Find("ukf_tuned");
      const rv::EstimatorResult* e = s.Find("enkf");
      const rv::EstimatorResult& wr = w.results.front();
      if (u && e)
        std::cout << fmt::format(
            "  weighted observer / tuned UKF: RMSE {:.4f} / {:.4f}, free {:.4f} / {:.4f}, congested {:.4f} / {:.4f}; "
            "time per step tuned UKF / observer {:.0f}, EnKF / observer {:.0f}\n",
            wr.metrics.rmse, u->metrics.rmse, wr.metrics.free_rmse, u->metrics.free_rmse, wr.metrics.congested_rmse,
            u->metrics.congested_rmse, u->microseconds_per_step / std::max(wr.microseconds_per_step, 1e-9),
            e->microseconds_per_step / std::max(wr.microseconds_per_step, 1e-9));
      return 0;
    }
    if (argc == 7 && std::string(argv[1]) == "--replay") {
      const rm::Scenario scenario = rm::LoadScenario(argv[2]);
      const rampart::design::GainFile gains = rampart::design::ReadGainFile(argv[3]);
      const int p = scenario.sensors.NumSensors();
      rm::SensorSchedule schedule;
      schedule.period_steps =
          rm::PeriodsInSteps(std::vector<double>(p, std::stod(argv[6])), scenario.network.time_step, "PERIOD_S", "PERIOD_S");
      const Replay train = Load(scenario, argv[4], schedule), test = Load(scenario, argv[5], schedule);
      const rm::ActmModel model(scenario.network);
      rv::SensorGeometry g = rv::GeometryOf(scenario, schedule, false);
      rv::EstimationStudyOptions o;
      const Eigen::VectorXd x0 = 0.5 * scenario.network.CriticalDensities();
      rv::EstimationStudy s;
      s.scenario_name = scenario.name;
      s.protocol = fmt::format("replay: train {}, test {}, readings every {} s (causal)", argv[4], argv[5], argv[6]);
      s.num_states = model.num_states();
      s.num_sensors = p;
      s.steps = static_cast<int>(test.readings.cols()) - 1;
      s.tuning = rv::TuneUkf(model, g, {train.inputs, train.readings, train.truth, x0}, o, &std::cerr);
      s.results = rv::RunEstimators(model, g, {test.inputs, test.readings, test.truth, x0}, &gains, o, &s.tuning, &std::cerr);
      std::cout << s.FullReport();
      PrintRatios(s.results);
      o.projection = true;
      o.estimators = {"observer"};
      const auto projected = rv::RunEstimators(model, g, {test.inputs, test.readings, test.truth, x0}, &gains, o, nullptr, nullptr);
      std::cout << fmt::format("  with --projection: observer RMSE {:.4f}, free {:.4f}, congested {:.4f}\n",
                               projected[0].metrics.rmse, projected[0].metrics.free_rmse, projected[0].metrics.congested_rmse);
      return 0;
    }
    std::cerr << "usage: estimation_bench GAINS.json | estimation_bench --replay SCENARIO GAINS TRAIN_DIR TEST_DIR PERIOD_S\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "estimation_bench: " << e.what() << "\n";
    return 2;
  }
}
