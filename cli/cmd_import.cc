// `rampart import sumo`: any SUMO corridor and its outputs into a scenario and data files
// (include/rampart/sumo/sumo_import.h, docs/sumo.md "Importing a SUMO network").
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/model/output.h"
#include "rampart/model/pems_import.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/sumo_import.h"

namespace rampart::cli {
namespace {

struct ImportCliOptions {
  model::SumoImportOptions import;
  model::StationImportOptions stations;
  std::string scenario;
  std::string mainline;
  std::string diagram = "calibrated";
  std::string cell_capacity = "calibrated";
  std::string out;
  bool quiet = false;
};

}  // namespace

void RegisterImport(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<ImportCliOptions>();
  CLI::App* imp = app.add_subcommand("import", "Import a corridor made elsewhere (docs/sumo.md, \"Importing\").");
  imp->require_subcommand(1);
  CLI::App* s = imp->add_subcommand(
      "sumo",
      "Turn any SUMO network with a mainline and ramps, and its outputs, into DIR: scenario.json, inputs.csv, "
      "states.csv and truth.csv (ground truth), measurements.csv, fd_samples.csv and import.json (what was "
      "merged and guessed). Exit 0, 2 on bad input (nothing written).");
  model::SumoImportOptions& io = o->import;
  s->add_option("--net", io.net_path, "the SUMO network (.net.xml)")->required()->check(CLI::ExistingFile);
  s->add_option("--edgedata", io.edgedata_path, "edgeData output: truth, counted inputs, split ratios, FD samples")
      ->check(CLI::ExistingFile);
  s->add_option("--detectors", io.detectors_path,
                "E1/E2 detector definitions (additional file); outputs from their 'file' attributes")
      ->check(CLI::ExistingFile);
  s->add_option("--detector-output", io.detector_output_paths, "detector output files (instead of 'file')")
      ->check(CLI::ExistingFile);
  s->add_option("--routes", io.routes_path, "routes file: boundary demands from its flows, vehicles and trips")
      ->check(CLI::ExistingFile);
  s->add_option("--mainline", o->mainline, "mainline edges in driving order, comma-separated (default: found)");
  s->add_option("--cell-length", io.target_cell_length_m, "target cell length in m (default 200)");
  s->add_option("--time-step", io.time_step_s, "T in s (default 1); data periods must be multiples of it");
  s->add_option("--effective-vehicle-length", io.effective_vehicle_length_m,
                "occupancy to density: rho = occupancy / (100 L) per lane, L in m (default 5)");
  s->add_option("--jam-spacing", io.jam_spacing_m,
                "an E1 lane reads at most 1 / S veh/m (a standing queue), S in m >= L (default 7.5: SUMO's car + minGap)");
  s->add_option("--split-period", io.split_period_s, "split ratios are counted over this many seconds (default 300)");
  s->add_option("--calibration-period", io.calibration_period_s, "Edie window of fd_samples.csv in s (default 60)");
  s->add_option("--noise-variance", io.noise_variance, "sensor noise variance of the scenario (default 1e-4)");
  s->add_option("--diagram", o->diagram,
                "calibrated (default: v_f, capacity, w_c and each queued on-ramp's xi from the edge data's samples) or guessed")
      ->check(CLI::IsMember({"calibrated", "guessed"}));
  s->add_option("--cell-capacity", o->cell_capacity,
                "calibrated (default, with the calibrated diagram: each cell's capacity from its own discharge samples "
                "where it has enough, else lane-scaled) or lane-scaled")
      ->check(CLI::IsMember({"calibrated", "lane-scaled"}));
  s->add_option("--free-flow-speed", io.free_flow_speed_m_per_s,
                "v_f in m/s (default: calibrated, else light-traffic speed or speed limit)");
  s->add_option("--capacity", io.capacity_veh_per_s_per_lane, "capacity per lane in veh/s (default: calibrated, else 0.5)");
  s->add_option("--congestion-wave-speed", io.congestion_wave_speed_m_per_s,
                "w_c in m/s (default: calibrated, else a continuous triangle)");
  s->add_option("--jam-density", io.jam_density_veh_per_m, "jam density per lane in veh/m (default 1/7.5)");
  s->add_option("--out", o->out, "output directory (created or replaced atomically)")->required();
  s->add_flag("--quiet", o->quiet, "print nothing but warnings on success");
  s->callback([o, &result]() {
    o->import.calibrate_diagram = o->diagram == "calibrated";
    o->import.calibrate_cell_capacities = o->cell_capacity == "calibrated";
    o->import.mainline.clear();
    std::stringstream list(o->mainline);
    for (std::string e; std::getline(list, e, ',');)
      if (!e.empty()) o->import.mainline.push_back(e);
    model::SumoImportSummary summary;
    model::WriteDirectoryAtomically(o->out, [&](const std::filesystem::path& dir) {
      summary = model::ImportSumo(o->import, dir);
    });
    for (const std::string& w : summary.warnings) std::cerr << "rampart: warning: " << w << "\n";
    if (!o->quiet) {
      std::cout << summary.BriefReport() << "\n";
      for (const std::string& m : summary.merged) std::cout << "  merged: " << m << "\n";
      for (const std::string& g : summary.guessed) std::cout << "  guessed: " << g << "\n";
    }
    result.exit_code = kExitSuccess;
  });

  CLI::App* st = imp->add_subcommand(
      "stations",
      "Turn a PeMS-style station CSV (per lane flow, occupancy, speed, observed %; station postmile and type; "
      "docs/file-formats.md \"Station CSV\") into DIR/measurements.csv for `estimate`, with DIR/scenario.json "
      "(the scenario with these sensors) and DIR/stations.json (what was dropped). Exit 0, 2 on bad input.");
  model::StationImportOptions& so = o->stations;
  st->add_option("--data", so.data_path, "the station CSV")->required()->check(CLI::ExistingFile);
  st->add_option("--scenario", o->scenario, "the corridor's scenario (its cells, lanes and T)")
      ->required()
      ->check(CLI::ExistingFile);
  st->add_option("--postmile-origin", so.postmile_origin, "postmile of the upstream end of section 1 (default 0)");
  st->add_flag("--postmiles-decrease", so.postmiles_decrease, "postmiles decrease downstream");
  st->add_option("--effective-vehicle-length", so.effective_vehicle_length_m,
                 "occupancy (a fraction) to density: rho = occupancy / L per lane, L in m (default 5)");
  st->add_option("--jam-spacing", so.jam_spacing_m,
                 "a lane reads at most 1 / S veh/m (a vehicle standing on the loop), S in m >= L (default 7.5)");
  st->add_option("--min-observed", so.min_observed_percent,
                 "a lane reading is healthy when lane_<n>_observed >= this percentage (default 50)");
  st->add_option("--out", o->out, "output directory (created or replaced atomically)")->required();
  st->add_flag("--quiet", o->quiet, "print nothing but warnings on success");
  st->callback([o, &result]() {
    const model::Scenario scenario = model::LoadScenario(o->scenario);
    model::StationImportSummary summary;
    model::WriteDirectoryAtomically(o->out, [&](const std::filesystem::path& dir) {
      summary = model::ImportStations(scenario, o->stations, dir);
    });
    for (const std::string& w : summary.warnings) std::cerr << "rampart: warning: " << w << "\n";
    if (!o->quiet) std::cout << summary.BriefReport() << "\n";
    result.exit_code = kExitSuccess;
  });
}

}  // namespace rampart::cli
