// Sensor lists and region files (docs/file-formats.md "Sensor list", "Region file").
#include <filesystem>
#include <fstream>

#include <boost/test/unit_test.hpp>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/model/scenario.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace fs = std::filesystem;

BOOST_AUTO_TEST_SUITE(context_test)

BOOST_AUTO_TEST_CASE(sensor_list_round_trip_and_errors) {
  const rm::Scenario s = rm::DefaultScenario();
  const std::string paper = "s2,s5,s10,on2,on4,on5,on7,on9,off1,off3,off6,off8,off10";
  const rm::SensorLayout layout = rd::ParseSensorList(" s10, s2,s5,on2,on4,on5,on7,on9,off1,off3,off6,off8,off10", s.network);
  BOOST_CHECK_EQUAL(rd::FormatSensorList(layout), paper);
  // The paper's layout is the scenario's (docs/paper-notes.md section 1).
  BOOST_CHECK(layout.StateIndices(s.network) == s.sensors.StateIndices(s.network));
  BOOST_CHECK_EQUAL(rd::StateToken(s.network, 0), "s1");
  BOOST_CHECK_EQUAL(rd::StateToken(s.network, 10), "on1");
  BOOST_CHECK_EQUAL(rd::StateToken(s.network, 29), "off10");
  for (const std::string bad : {"s0", "s11", "on11", "x3", "s2,s2", "", "s", "off1.5"})
    BOOST_CHECK_THROW(rd::ParseSensorList(bad, s.network), std::invalid_argument);
  rm::SensorLayout more = layout;
  rd::AddSensorForState(s.network, 10, &more);  // on-ramp 1
  BOOST_CHECK_EQUAL(rd::FormatSensorList(more), "s2,s5,s10,on1,on2,on4,on5,on7,on9,off1,off3,off6,off8,off10");
}

BOOST_AUTO_TEST_CASE(region_file_base_box_and_nodes) {
  const rm::Scenario s = rm::DefaultScenario();
  const rm::ActmModel model(s.network);
  const rd::DesignContext c = rd::MakeDesignContext(s);
  const fs::path path = fs::temp_directory_path() / ("rampart-region-" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"({"name": "ramp queues", "base": "uncongested",
      "upper": {"sections": 0.0249, "on_ramps": 0.1333, "off_ramps": 0.0249},
      "nodes": {"r_": ["free-flow demand", "merge share", "merge cap"]}})";
  const rm::Region r = rd::MakeRegionForProfile(path.string(), model, c);
  BOOST_CHECK_EQUAL(r.name, "ramp queues");
  BOOST_CHECK_EQUAL(r.upper(10), 0.1333);
  BOOST_CHECK_EQUAL(r.upper(0), 0.0249);
  const rm::MinGraph g = model.BuildMinGraph(c.inputs);
  // The merge of on-ramp 1 may take its cap; the outflow of section 1 stays free-flow.
  const int r1 = g.on_ramp_merge[0], o1 = g.section_outflow[0];
  BOOST_CHECK(r.allowed[r1][2]);
  BOOST_CHECK(r.allowed[o1][0]);
  for (size_t b = 1; b < r.allowed[o1].size(); ++b) BOOST_CHECK(!r.allowed[o1][b]);
  // Bad files are bad input naming the field.
  std::ofstream(path) << R"({"base": "sometimes"})";
  BOOST_CHECK_THROW(rd::MakeRegionForProfile(path.string(), model, c), std::invalid_argument);
  std::ofstream(path) << R"({"nodes": {"zz_": ["input"]}})";
  BOOST_CHECK_THROW(rd::MakeRegionForProfile(path.string(), model, c), std::invalid_argument);
  std::ofstream(path) << R"({"allowed_kinds": ["warp drive"]})";
  BOOST_CHECK_THROW(rd::MakeRegionForProfile(path.string(), model, c), std::invalid_argument);
  fs::remove(path);
}

BOOST_AUTO_TEST_SUITE_END()
