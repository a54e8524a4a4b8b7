// Shared by tests/cli/sweep_test.cc and sweep_mpi_test.cc: a small scenario, a sweep
// spec over it, and helpers to compare result files without their timing column.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_sandbox.h"

namespace rampart::testing::sweep {

// N = 3, one on-ramp and one off-ramp on section 2 (n = 5): items take well under a second.
inline constexpr const char* kScenario = R"({
  "format_version": 1, "name": "sweep_small",
  "network": {"num_sections": 3, "cell_length_m": 200, "time_step_s": 1,
              "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
              "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
              "on_ramp_sections": [2], "off_ramp_sections": [2]},
  "split_ratio": 0.1, "on_ramp_xi_m_per_s": 3.33335,
  "sensors": {"sections": [1, 3], "on_ramps": [1], "off_ramps": [1], "noise_variance": 0.001},
  "initial_state": {"sections_veh_per_m": 0.012, "on_ramps_veh_per_m": 0.002, "off_ramps_veh_per_m": 0.002},
  "steps": 200, "seed": 1,
  "inputs": {"generator": {"mainline_demand_veh_per_s": 0.4, "on_ramp_demand_veh_per_s": 0.05,
             "off_ramp_exit_capacity_veh_per_s": 0.5, "relative_variation": 0.15, "correlation_time_s": 60}}
})";

// kScenario with an estimation protocol (training seed 2, test seed 1).
inline std::string ProtocolScenario() {
  std::string s = kScenario;
  const std::string at = R"("steps": 200, "seed": 1,)";
  s.replace(s.find(at), at.size(), std::string(at) + R"( "estimation": {"inputs": "measured",
    "demand_noise_relative": 0.1, "demand_bias_relative": 0.05, "split_ratios": "nominal",
    "process_disturbance_veh_per_m": 0.0002, "measurement_noise_std_veh_per_m": 0.001,
    "sensor_periods_s": [20, 20, 30, 60], "training_seed": 2},)");
  return s;
}

// 3 layouts x 2 regions x 2 alphas = 12 items, then one item whose layout names a
// section the network does not have (reported in its row).
inline std::string Spec(const std::string& extra_items = "") {
  return std::string(R"({"task": "certify", "seed": 5, "output": "results.csv",
    "defaults": {"scenario": "small.json", "formulation": "multiplier"},
    "design": {"find_witnesses": false},
    "grid": {"layout": ["s1,s2,s3,on1,off1", "s1,s3,on1,off1", "s2,on1"], "region": ["full", "uncongested"],
             "alpha": [0.05, 0.2]})") +
         extra_items + "}";
}

// Each (spec, field): `rampart sweep` exits 2 naming the field, and writes no results.
inline void ExpectRefusedBeforeAnyWork(Sandbox& box, const std::vector<std::pair<std::string, std::string>>& cases) {
  for (const auto& [spec, field] : cases) {
    WriteText(box.dir / "bad.json", spec);
    const auto r = box.Run("sweep bad.json");
    BOOST_TEST(r.exit_code == 2, spec << ": " << r.err);
    BOOST_TEST(Contains(r.err, "field '" + field + "'"), spec << ": " << r.err);
    BOOST_TEST(!box.Exists("r.csv"));
    BOOST_TEST(!box.Exists("r.txt"));
  }
}

// The rows without their last cell (seconds, the only column that differs between runs).
inline std::vector<std::string> RowsWithoutTiming(const std::string& csv) {
  std::vector<std::string> rows;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) rows.push_back(line.substr(0, line.rfind(',')));
  return rows;
}

inline int CountLines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// A verify report without its per-run records and timing (the sharded path keeps totals only).
inline nlohmann::json Totals(const std::string& report) {
  nlohmann::json j = nlohmann::json::parse(report);
  j.erase("runs");
  j.erase("timing");
  return j;
}

/// Runs a shell command (not prefixed with the CLI) in the sandbox.
inline CliResult RunCommand(const Sandbox& box, const std::string& command) { return box.RunShell(command); }

/// Starts `command` in the sandbox, waits until `results` has at least `lines` lines
/// (or 120 s), sends `signal`, waits for the end. Returns the lines then in `results`.
inline int KillWhenLines(const Sandbox& box, const std::string& command, const std::string& results, int lines,
                         int signal) {
  const std::string cmd = "cd '" + box.dir.string() + "' && exec " + command + " >killed.txt 2>&1";
  const pid_t pid = ::fork();
  BOOST_TEST_REQUIRE(pid >= 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto start = std::chrono::steady_clock::now();
  while (CountLines(ReadText(box.dir / results)) < lines &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, signal);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return CountLines(ReadText(box.dir / results));
}

/// The verify run both sharded-verify cases compare (threads and outputs appended).
inline constexpr const char* kShardedVerify = "verify --gains gains.json --runs 30 --steps 120 --seed 3 --no-episodes ";

/// Certifies gains.json for kScenario in `box`, runs kShardedVerify once on 2 threads into
/// whole.json and returns that report's totals (the case stops when either fails).
inline nlohmann::json CertifyAndVerifyWhole(const Sandbox& box) {
  WriteText(box.dir / "small.json", kScenario);
  const auto design =
      box.Run("certify --scenario small.json --sensors s1,s2,s3,on1,off1 --region uncongested --out gains.json");
  BOOST_TEST_REQUIRE(design.exit_code == 0, design.out + design.err);
  const auto whole = box.Run(std::string(kShardedVerify) + "--threads 2 --json whole.json");
  BOOST_TEST_REQUIRE(whole.exit_code == 0, whole.out + whole.err);
  return Totals(ReadText(box.dir / "whole.json"));
}

inline std::string Quoted(const std::string& s) { return "'" + s + "'"; }

inline bool HaveMpirun() { return std::system("command -v mpirun >/dev/null 2>&1") == 0; }
inline constexpr const char* kMpirun = "mpirun -np 2 --allow-run-as-root --oversubscribe ";

}  // namespace rampart::testing::sweep

