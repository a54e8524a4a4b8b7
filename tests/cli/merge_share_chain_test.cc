// The sumo convert -> calibrate chain fits each on-ramp's merge share xi from the run's
// ramp samples (docs/decisions.md, "Merge shares in the sumo convert chain"), through the
// program itself (RAMPART_CLI) on SUMO outputs written by hand (no SUMO needed): a queue
// stands on the on-ramp for the whole run and merges at a known rate. Before, convert
// wrote the scenario's xi into inputs.csv (as if measured) and calibrate fitted only the
// diagram, so the chain kept the scenario's xi whatever the ramp did.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_sandbox.h"
#include "cli/sumo_bridge_fixture.h"
#include "../three_cells_protocol.h"

namespace rt = rampart::testing;
using json = nlohmann::json;

namespace {

// The three-section corridor of the protocol tests (one lane, an on-ramp at section 2, an
// off-ramp at section 3: n = 5 states), sensors on sections 1 and 3, K = 180 steps of 1 s
// (three 60 s calibration windows).
std::string ChainScenario() {
  json j = rt::ThreeCellsProtocolScenario();
  j.erase("estimation");
  j["format_version"] = 1;
  j["initial_state"] = {{"sections_veh_per_m", 0}, {"on_ramps_veh_per_m", 0}, {"off_ramps_veh_per_m", 0}};
  j["sensors"] = {{"sections", {1, 3}}, {"noise_variance", 1e-5}};
  j["steps"] = 180;
  return j.dump();
}

constexpr int kChainSteps = 180;
// The run: 24 cars stand on the 200 m ramp (0.12 veh/m), creeping so that the ramp's Edie
// flow is 0.1 veh/s; the merge section holds 10 cars (0.05 veh/m).
constexpr double kChainRampVehicles = 24.0, kChainRampFlow = 0.1, kChainMergeVehicles = 10.0;

json ChainBridge() {
  // The scenario's xi, 2.5 m/s at every step: what convert wrote into inputs.csv before.
  const std::vector<double> ones(kChainSteps, 1.0);
  return rt::HandBridge(ChainScenario(), kChainSteps, 30, {"s1", "s2", "s3", "on1", "off1"}, 3, {"l1", "l3"},
                        {{"f_out", ones}, {"fcheck_1", ones}, {"beta_1", std::vector<double>(kChainSteps, 0.1)},
                         {"xi_1", std::vector<double>(kChainSteps, 2.5)}});
}

std::string ChainEdgeData() {
  std::string x = "<meandata>\n";
  const double ramp_speed = kChainRampFlow * 200.0 / kChainRampVehicles;  // Edie: q = TTD / (l tau)
  for (int k = 0; k < kChainSteps; ++k) {
    x += fmt::format("  <interval begin=\"{}\" end=\"{}\" id=\"truth\">\n", k, k + 1);
    for (const char* e : {"s1", "s3"})
      x += fmt::format("    <edge id=\"{}\" sampledSeconds=\"4\" speed=\"25\" left=\"1\" entered=\"1\"/>\n", e);
    x += fmt::format("    <edge id=\"s2\" sampledSeconds=\"{}\" speed=\"5\" left=\"1\" entered=\"1\"/>\n", kChainMergeVehicles);
    x += "    <edge id=\"off1\" sampledSeconds=\"1\" speed=\"20\" entered=\"0\" arrived=\"0\"/>\n";
    x += fmt::format("    <edge id=\"on1\" sampledSeconds=\"{}\" speed=\"{}\" departed=\"0\"/>\n", kChainRampVehicles,
                     ramp_speed);
    x += "  </interval>\n";
  }
  return x + "</meandata>\n";
}

std::string ChainDetectors() {
  std::string x = "<detector>\n";
  for (int q = 0; q < kChainSteps / 30; ++q)
    for (const char* loop : {"l1", "l3"})
      x += fmt::format("  <interval begin=\"{}\" end=\"{}\" id=\"{}\" occupancy=\"10\" flow=\"1000\"/>\n", 30 * q,
                       30 * q + 30, loop);
  return x + "</detector>\n";
}

// Exact samples of a triangle (v_f 25 m/s, rho_c 0.02, rho_m 0.14 veh/m per lane), both branches.
std::string ChainDiagramSamples() {
  std::string x = "density_veh_per_m,flow_veh_per_s\n";
  for (int k = 1; k < 60; ++k) {
    const double rho = 0.14 * k / 60.0;
    x += fmt::format("{:.12g},{:.12g}\n", rho, std::min(25.0 * rho, 0.5 / 0.12 * (0.14 - rho)));
  }
  return x;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(merge_share_chain_test)

BOOST_AUTO_TEST_CASE(convert_then_calibrate_fits_the_ramp_queue_merge_share) {
  rt::Sandbox box;
  rt::WriteSumoOutputs(box, "sumo", ChainBridge(), ChainEdgeData(), ChainDetectors());
  rt::WriteText(box.dir / "scenario.json", ChainScenario());
  rt::WriteText(box.dir / "fd.csv", ChainDiagramSamples());
  rt::RunOk(box, "sumo convert --sumo-dir sumo --out run --quiet");

  // The inputs carry no xi: it is a model parameter, not a measured input.
  const std::string inputs = rt::ReadText(box.dir / "run/inputs.csv");
  BOOST_TEST(!rt::Contains(inputs.substr(0, inputs.find('\n')), "xi_1"), inputs.substr(0, 200));
  const std::string ramp = rt::ReadText(box.dir / "run/ramp_samples.csv");
  BOOST_TEST(rt::Contains(ramp, "1,2,1,0,0.12,0.1,0.05"), ramp);

  rt::RunOk(box, "calibrate --data fd.csv --ramp-data run/ramp_samples.csv --scenario scenario.json --out cal --quiet");
  // The fitted triangle: C = 0.5 veh/s, w_c = 0.5 / 0.12; the queued ramp merges
  // r = xi a min(rho_m - rho, C / w_c) = xi (0.14 - 0.05), so xi = 0.1 / 0.09.
  const json s = json::parse(rt::ReadText(box.dir / "cal/scenario.json"));
  BOOST_REQUIRE(s.at("on_ramp_xi_m_per_s").is_array());
  BOOST_TEST(s["on_ramp_xi_m_per_s"][0].get<double>() == 0.1 / 0.09, boost::test_tools::tolerance(1e-4));
  const json fit = json::parse(rt::ReadText(box.dir / "cal/fit.json"));
  BOOST_REQUIRE(fit.at("merge_shares").size() == 1u);
  BOOST_TEST(fit["merge_shares"][0].at("source") == "calibrated");
  BOOST_TEST(fit["merge_shares"][0].at("queued_windows") == 3);

  // The estimators take the run's inputs (no xi) with the calibrated scenario (its xi).
  rt::RunOk(box, "estimate --filter ukf --scenario cal/scenario.json --measurements run/measurements.csv "
             "--inputs run/inputs.csv --truth run/states.csv --out est --quiet");

  // A ramp that never queued keeps the scenario's xi (here its default w_c / 2).
  std::string free_ramp = "on_ramp,section,section_lanes,window_begin_s,ramp_density_veh_per_m,ramp_flow_veh_per_s,"
                          "section_density_veh_per_m\n";
  for (int w = 0; w < 3; ++w) free_ramp += fmt::format("1,2,1,{},0.004,0.1,0.01\n", 60 * w);
  rt::WriteText(box.dir / "free.csv", free_ramp);
  rt::RunOk(box, "calibrate --data fd.csv --ramp-data free.csv --scenario scenario.json --out cal2 --quiet");
  const json s2 = json::parse(rt::ReadText(box.dir / "cal2/scenario.json"));
  BOOST_TEST(s2.at("on_ramp_xi_m_per_s")[0].get<double>() == 0.25 / 0.12, boost::test_tools::tolerance(1e-4));
  BOOST_TEST(json::parse(rt::ReadText(box.dir / "cal2/fit.json"))["merge_shares"][0].at("source") == "scenario");

  // Ramp samples that do not fit the scenario are bad input, nothing written.
  rt::WriteText(box.dir / "wrong.csv", free_ramp.substr(0, free_ramp.find('\n') + 1) + "1,3,1,0,0.1,0.1,0.01\n");
  const int entries = box.Entries();
  rt::ExpectBadInput(box, "calibrate --data fd.csv --ramp-data wrong.csv --scenario scenario.json --out cal3",
                 {"wrong.csv", "column 'section'", "section 2"}, entries);
}

BOOST_AUTO_TEST_SUITE_END()
