// Corridor scenarios: the paper preset reproduces the embedded case study, the layout
// rules give the documented counts, and bad specs are refused.
#include "rampart/model/corridor.h"

#include <boost/test/unit_test.hpp>
#include <string>

#include "rampart/model/input_error.h"
#include "rampart/model/simulator.h"

namespace rm = rampart::model;

BOOST_AUTO_TEST_SUITE(corridor_test)

// Reference: examples/paper_case_study/scenario.json (the embedded default scenario).
BOOST_AUTO_TEST_CASE(paper_preset_is_the_case_study) {
  const rm::Scenario a = rm::GenerateCorridor(rm::PaperCorridorSpec());
  const rm::Scenario b = rm::DefaultScenario();
  BOOST_TEST(a.network.num_sections == b.network.num_sections);
  BOOST_TEST(a.network.on_ramp_sections == b.network.on_ramp_sections);
  BOOST_TEST(a.network.off_ramp_sections == b.network.off_ramp_sections);
  BOOST_TEST(a.sensors.sections == b.sensors.sections);
  BOOST_TEST(a.sensors.on_ramps == b.sensors.on_ramps);
  BOOST_TEST(a.sensors.off_ramps == b.sensors.off_ramps);
  BOOST_TEST(a.network.fd.free_flow_speed == b.network.fd.free_flow_speed);
  BOOST_TEST(a.network.fd.jam_density == b.network.fd.jam_density);
  BOOST_TEST(a.steps == b.steps);
  BOOST_TEST(a.seed == b.seed);
  BOOST_TEST((a.split_ratio - b.split_ratio).norm() == 0.0);
  BOOST_TEST((a.xi - b.xi).norm() == 0.0);
  BOOST_TEST((a.initial_state - b.initial_state).norm() == 0.0);
  BOOST_TEST(a.noise_variance == b.noise_variance);
  BOOST_TEST_REQUIRE(a.generator.bottlenecks.size() == 1u);
  BOOST_TEST(a.generator.bottlenecks[0].start_seconds == 700.0);
  BOOST_TEST(a.generator.bottlenecks[0].end_seconds == 1100.0);
  BOOST_TEST(a.generator.bottlenecks[0].capacity_veh_per_s == 0.25);
  BOOST_TEST_REQUIRE(a.generator.demand_peaks.size() == 1u);
  BOOST_TEST(a.generator.demand_peaks[0].start_seconds == 2000.0);
  BOOST_TEST(a.generator.demand_peaks[0].factor == 1.5);
  // Same generator, same seed: the same inputs, step for step.
  const rm::InputProfile pa = a.BuildInputProfile(), pb = b.BuildInputProfile();
  BOOST_TEST((pa.u - pb.u).norm() == 0.0);
}

// N = 100, ramps at sections 3, 6, ..., 99 (33 pairs): n = 166, the example.
BOOST_AUTO_TEST_CASE(rules_give_the_documented_layout) {
  rm::CorridorSpec spec{.num_sections = 100, .ramp_every = 3, .sensor_every = 4};
  const rm::Scenario s = rm::GenerateCorridor(spec);
  BOOST_TEST(s.network.NumStates() == 166);
  BOOST_TEST(s.network.on_ramp_sections.front() == 2);
  BOOST_TEST(s.network.on_ramp_sections.back() == 98);
  BOOST_TEST(s.sensors.sections.size() == 25u);  // 4, 8, ..., 100
  BOOST_TEST(s.sensors.sections.back() == 99);
  BOOST_TEST(s.sensors.NumSensors() == 25 + 2 * 33);

  spec.ramp_sensors = rm::RampSensors::kAlternate;
  spec.sensor_every = 7;  // 7, 14, ..., 98, and 100
  const rm::Scenario t = rm::GenerateCorridor(spec);
  BOOST_TEST(t.sensors.sections.size() == 15u);
  BOOST_TEST(t.sensors.sections.back() == 99);
  BOOST_TEST(t.sensors.on_ramps.size() == 17u);
  BOOST_TEST(t.sensors.off_ramps.size() == 16u);
}

BOOST_AUTO_TEST_CASE(lane_drop_and_simulation) {
  const rm::Scenario s =
      rm::GenerateCorridor({.num_sections = 12, .ramp_every = 4, .lanes = 3, .lane_drop_section = 9, .steps = 400});
  BOOST_TEST_REQUIRE(s.network.lanes.size() == 12u);
  BOOST_TEST(s.network.lanes[7] == 3);
  BOOST_TEST(s.network.lanes[8] == 2);
  BOOST_TEST(s.generator.mainline_demand_veh_per_s == 3 * 0.4);
  BOOST_TEST(s.generator.bottlenecks[0].capacity_veh_per_s == 2 * 0.25);
  const rm::Simulation sim = rm::Simulate(s);
  for (int k = 0; k < sim.states.cols(); ++k)
    for (int j = 0; j < s.network.NumStates(); ++j) {
      BOOST_TEST(sim.states(j, k) >= 0.0);
      BOOST_TEST(sim.states(j, k) <= s.network.JamDensity(j));
    }
}

BOOST_AUTO_TEST_CASE(bad_specs_are_refused) {
  auto message = [](rm::CorridorSpec spec) -> std::string {
    try {
      rm::CorridorScenarioJson(spec);
    } catch (const rampart::InputError& e) {
      return e.what();
    }
    return "";
  };
  rm::CorridorSpec spec;
  spec.num_sections = 0;
  BOOST_TEST(message(spec).find("--sections") != std::string::npos);
  spec = {};
  spec.lane_drop_section = 3;  // one lane only
  BOOST_TEST(message(spec).find("--lane-drop") != std::string::npos);
  spec = {};
  spec.sensor_every = 0;
  BOOST_TEST(message(spec).find("--sensor-every") != std::string::npos);
  BOOST_CHECK_THROW(rm::ParseRampSensors("some", "--ramp-sensors"), rampart::InputError);
}

BOOST_AUTO_TEST_SUITE_END()
