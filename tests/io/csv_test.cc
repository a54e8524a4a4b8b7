// The io layer's CSV reader and the time-column rules shared by inputs,
// measurements and truth.
#include "rampart/io/csv.h"

#include <cmath>

#include "io_test_util.h"

namespace io = rampart::io;
using rampart::testing::Has;
using rampart::testing::InputErrorOf;

BOOST_AUTO_TEST_SUITE(csv_test)

BOOST_AUTO_TEST_CASE(units_and_cells) {
  const io::CsvTable t = io::ParseCsvTable("# units: f_in=veh/h, time_s = s\ntime_s,f_in\n0, 3600\n\n1,NaN\n", "in.csv");
  BOOST_TEST(t.units.at("f_in") == "veh/h");
  BOOST_TEST(t.units.at("time_s") == "s");
  BOOST_TEST(t.rows.size() == 2u);
  BOOST_TEST(t.line_numbers[1] == 5);
  BOOST_TEST(t.Number(0, 1) == 3600.0);
  BOOST_TEST(std::isnan(t.Number(1, 1)));
  BOOST_TEST(Has(InputErrorOf([] { io::ParseCsvTable("a,b\n1\n", "x.csv"); }), "x.csv: field 'line 2': expected 2 cells"));
  BOOST_TEST(Has(InputErrorOf([] { io::ParseCsvTable("a,a\n", "x.csv"); }), "unique column names"));
  const io::CsvTable w = io::ParseCsvTable("a\n1e999\nx\n", "w.csv");
  BOOST_TEST(Has(InputErrorOf([&] { w.Number(0, 0); }), "w.csv: field 'line 2, column 'a'': expected a number, got '1e999'"));
}

// A wide header (tens of thousands of names, as a 64 KiB file holds): a repeated name is
// found wherever it is (the names are checked with a set, not pairwise), and distinct
// names are accepted.
BOOST_AUTO_TEST_CASE(wide_header) {
  std::string header;
  for (int c = 0; c < 20000; ++c) header += (c ? "," : "") + std::to_string(c);
  const io::CsvTable t = io::ParseCsvTable(header + "\n", "wide.csv");
  BOOST_TEST(t.header.size() == 20000u);
  BOOST_TEST(t.Column("19999") == 19999);
  BOOST_TEST(Has(InputErrorOf([&] { io::ParseCsvTable(header + ",17\n", "wide.csv"); }),
                 "wide.csv: field 'line 1 (header)': expected unique column names, got '17' twice"));
}

BOOST_AUTO_TEST_CASE(time_columns) {
  io::TimeColumnRules rules;
  rules.period_s = 2.0;
  rules.required = true;
  auto steps = [&](const std::string& text) { return io::RowSteps(io::ParseCsvTable(text, "m.csv"), rules); };
  BOOST_TEST((steps("time_s,y\n0,1\n4,1\n") == std::vector<std::int64_t>{0, 2}));
  BOOST_TEST((steps("step,time_s,y\n0,0,1\n1,2,1\n") == std::vector<std::int64_t>{0, 1}));
  BOOST_TEST(Has(InputErrorOf([&] { steps("y\n1\n"); }), "m.csv: field 'header': expected a 'time_s' or 'step' column"));
  BOOST_TEST(Has(InputErrorOf([&] { steps("time_s,y\n0,1\n3,1\n"); }), "field 'line 3, column 'time_s'': expected a time on the scenario's step grid"));
  BOOST_TEST(Has(InputErrorOf([&] { steps("time_s,y\n4,1\n2,1\n"); }), "field 'line 3': expected a time after the previous row's 4 s"));
  BOOST_TEST(Has(InputErrorOf([&] { steps("time_s,y\n2,1\n2,1\n"); }), "increasing time"));
  // step and time_s disagree (a shifted step column).
  BOOST_TEST(Has(InputErrorOf([&] { steps("step,time_s,y\n7,0,1\n"); }), "field 'line 2, column 'step'': expected step 0 (time_s / T), got 7"));
  BOOST_TEST(Has(InputErrorOf([&] { steps("# units: time_s=min\ntime_s,y\n0,1\n"); }), "units of 'time_s'"));
  // A far-off time stamp is refused before anything is allocated for it.
  rules.max_step = 100;
  rules.horizon_name = "the scenario's inputs";
  BOOST_TEST(Has(InputErrorOf([&] { steps("time_s,y\n0,1\n1e8,1\n"); }), "expected a time within the scenario's inputs (100 steps"));
  BOOST_TEST(Has(InputErrorOf([&] { steps("step,y\n0,1\n1e300,1\n"); }), "expected a step within the scenario's inputs"));
  // Consecutive rows (inputs): row r is step r.
  rules = io::TimeColumnRules{};
  rules.consecutive = true;
  BOOST_TEST((steps("f\n1\n2\n") == std::vector<std::int64_t>{0, 1}));
  BOOST_TEST(Has(InputErrorOf([&] { steps("step,f\n0,1\n2,1\n"); }), "field 'line 3, column 'step'': expected step 1 at 1 s (row 2 is step 1), got step 2"));
}

BOOST_AUTO_TEST_SUITE_END()
