// One import of a SUMO corridor in stages, internal to rampart::sumo: the reading stages
// are in sumo_import.cc, the files in sumo_import_files.cc (docs/sumo.md, "Importing a SUMO
// network").
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/run_diagram.h"
#include "rampart/sumo/sumo_import.h"
#include "sumo_corridor.h"

namespace rampart::model::sumo_corridor {

// One import, its stages in order (ImportSumo): what each reads or guesses goes into the
// summary in this order, and nothing is written before the files stages.
struct SumoImportRun {
  SumoImportRun(const SumoImportOptions& options, const std::filesystem::path& out_dir_in)
      : o(options), out_dir(out_dir_in), T(options.time_step_s), net(ReadNet(options.net_path)),
        c(BuildCorridor(net, options, &summary)) {}

  void ReadEdgeDataPeriods();
  void GuessFreeFlowSpeed();
  void CalibrateDiagram();
  void BuildNetwork();
  void CalibrateMergeShares();
  // The calibration's options from the import's (the diagram and the merge shares use the same).
  RunDiagramCalibration::Options CalibrationOptions() const;
  void ReadDetectorDefinitions();
  void MapDetectorsToStates();
  void ReadDetectorOutputs();
  void CountSteps();
  void BuildSensorReadings();
  void CountEdgeData();
  void AssignCellCapacities(bool calibrate);
  void ReadRouteDemands();
  void CompareModelWithSumo();
  std::string MatrixCsv(const std::vector<std::string>& header, const Eigen::MatrixXd& m, int stride,
                        const std::string& comment) const;
  void WriteDataFiles();
  void WriteScenarioFile();
  void WriteImportReport();

  const SumoImportOptions& o;
  const std::filesystem::path& out_dir;
  SumoImportSummary summary;
  const double T;
  const Net net;
  const Corridor c;
  const int N = static_cast<int>(c.cells.size()), NI = static_cast<int>(c.on.size()),
            NO = static_cast<int>(c.off.size());
  // Edge data: intervals of Pk steps, K steps in all.
  std::vector<EdgeInterval> ed;
  int K = 0, Pk = 0;
  double vf_guess = 0.0;
  std::string vf_source;
  RunDiagramCalibration::Summary calibration;  // status kInsufficientData unless calibrated
  // The per-lane Edie samples of the calibration (rows: cells, on-ramps, off-ramps).
  Eigen::MatrixXd sample_density, sample_flow;
  // The merge share xi per on-ramp: calibrated from the samples or DefaultXi.
  std::vector<RunDiagramCalibration::MergeShare> merge_shares;
  Eigen::VectorXd xi;
  // Per mainline cell: its capacity's rule and discharge samples (import.json "capacities").
  struct CellCapacityRecord {
    std::string source;  // "calibrated", "calibrated, cut to lanes v_f rho_c" or "lane-scaled"
    int discharge_samples = 0;
  };
  std::vector<CellCapacityRecord> cell_capacity_records;
  // The network of the scenario and which edges (pieces) each of its n states holds.
  Network nw;
  int n = 0;
  std::vector<std::vector<Piece>> state_pieces;
  double t0 = 0.0;
  // Detectors and their readings, per detector id.
  std::vector<Detector> dets;
  std::map<std::string, std::vector<Reading>> readings;
  // Sensors: the p measured states and their readings per step.
  SensorLayout layout;
  int p = 0;
  Eigen::MatrixXd y;
  int missing = 0;
  // Truth and inputs.
  Eigen::MatrixXd truth, distance;
  InputProfile profile;
  Eigen::VectorXd split_default;
  // Per step: SUMO's vehicles in the cells, the model's, the model's upstream queues.
  Eigen::MatrixXd count_series;
};

}  // namespace rampart::model::sumo_corridor
