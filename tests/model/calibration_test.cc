// Triangular fundamental-diagram fit (include/rampart/model/calibration.h).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

#include <boost/test/unit_test.hpp>

#include "rampart/model/calibration.h"
#include "rampart/model/input_error.h"
#include "rampart/model/random.h"

namespace rm = rampart::model;
namespace fs = std::filesystem;

namespace {

// The reference diagram the synthetic data is made from (the values are chosen to be
// SUMO-like, not the paper's): rho_c = w_c rho_m / (v_f + w_c) = 5 * 0.15 / 30 = 0.025.
rm::FundamentalDiagram Reference() {
  return {.free_flow_speed = 25.0, .congestion_wave_speed = 5.0, .critical_density = 0.025, .jam_density = 0.15};
}

/// What ReadFlowDensityCsv says when it refuses `path` (the case fails when it accepts it).
std::string FlowDensityRefusal(const fs::path& path) {
  try {
    rm::ReadFlowDensityCsv(path.string());
  } catch (const rampart::InputError& e) {
    return e.what();
  }
  BOOST_FAIL("no error for " << path);
  return "";
}

void Synthetic(int K, double noise_std, std::uint64_t seed, Eigen::VectorXd* rho, Eigen::VectorXd* q) {
  const rm::FundamentalDiagram fd = Reference();
  rm::Random random(seed);
  rho->resize(K);
  q->resize(K);
  for (int k = 0; k < K; ++k) {
    (*rho)[k] = 0.14 * random.Uniform();
    (*q)[k] = rm::TriangularFlow(fd, (*rho)[k]) + noise_std * random.Normal();
  }
}

}  // namespace

BOOST_AUTO_TEST_SUITE(calibration_test)

BOOST_AUTO_TEST_CASE(exact_data_recovers_the_diagram) {
  Eigen::VectorXd rho, q;
  Synthetic(500, 0.0, 7, &rho, &q);
  const auto s = rm::TriangularDiagramFit::Fit(rho, q, {});
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_REQUIRE(s.is_success());
  // Noise-free samples of the reference: the least-squares optimum is the reference
  // itself; tolerance 1e-6 relative covers the golden-section resolution of rho_c.
  const rm::FundamentalDiagram ref = Reference();
  BOOST_TEST(s.diagram.free_flow_speed == ref.free_flow_speed, boost::test_tools::tolerance(1e-6));
  BOOST_TEST(s.diagram.congestion_wave_speed == ref.congestion_wave_speed,
             boost::test_tools::tolerance(1e-6));
  BOOST_TEST(s.diagram.critical_density == ref.critical_density, boost::test_tools::tolerance(1e-6));
  BOOST_TEST(s.diagram.jam_density == ref.jam_density, boost::test_tools::tolerance(1e-6));
  BOOST_TEST(s.rms_residual < 1e-7);
  BOOST_TEST(s.num_free + s.num_congested == 500);
  BOOST_TEST(s.residuals.size() == 500);
}

BOOST_AUTO_TEST_CASE(noisy_data_recovers_the_diagram_within_its_scatter) {
  Eigen::VectorXd rho, q;
  // 4000 samples with flow noise 0.03 veh/s (108 veh/h, about 17 % of capacity 0.625
  // veh/s), and 5 % of them replaced by outliers of +-0.2 veh/s.
  Synthetic(4000, 0.03, 11, &rho, &q);
  rm::Random random(3);
  for (int k = 0; k < q.size(); k += 20) q[k] += random.Uniform() < 0.5 ? 0.2 : -0.2;
  const auto s = rm::TriangularDiagramFit::Fit(rho, q, {});
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_REQUIRE(s.is_success());
  const rm::FundamentalDiagram ref = Reference();
  // Tolerances: a few standard errors of the least-squares estimates at this noise
  // (v_f is set by about 700 free samples in [0, 0.025], w_c by about 3300 congested).
  BOOST_TEST(s.diagram.free_flow_speed == ref.free_flow_speed, boost::test_tools::tolerance(0.03));
  BOOST_TEST(s.diagram.congestion_wave_speed == ref.congestion_wave_speed,
             boost::test_tools::tolerance(0.03));
  BOOST_TEST(s.diagram.critical_density == ref.critical_density, boost::test_tools::tolerance(0.04));
  BOOST_TEST(s.diagram.jam_density == ref.jam_density, boost::test_tools::tolerance(0.02));
  BOOST_TEST(s.diagram.Capacity() == ref.Capacity(), boost::test_tools::tolerance(0.02));
  // rms of the residuals is the noise: sqrt(0.03^2 + 0.05 * 0.2^2) = 0.0548.
  BOOST_TEST(s.rms_residual == 0.0548, boost::test_tools::tolerance(0.05));
}

BOOST_AUTO_TEST_CASE(free_flow_only_data_has_no_congested_branch) {
  Eigen::VectorXd rho(50), q(50);
  for (int k = 0; k < 50; ++k) {
    rho[k] = 0.0004 * k;
    q[k] = 25.0 * rho[k];
  }
  const auto s = rm::TriangularDiagramFit::Fit(rho, q, {});
  BOOST_TEST(!s.is_success());
  BOOST_TEST(rm::ToString(s.status) == "no_congested_branch");
}

BOOST_AUTO_TEST_CASE(too_few_samples_and_nan_are_reported) {
  Eigen::VectorXd rho(5), q(5);
  rho << 0.01, 0.02, std::numeric_limits<double>::quiet_NaN(), 0.05, 0.08;
  q << 0.25, 0.5, 0.3, 0.45, 0.3;
  const auto s = rm::TriangularDiagramFit::Fit(rho, q, {});
  BOOST_TEST(rm::ToString(s.status) == "insufficient_data");
  BOOST_TEST(s.num_dropped == 1);
  BOOST_TEST(s.num_samples == 4);
}

BOOST_AUTO_TEST_CASE(csv_units_and_lanes) {
  const fs::path dir = fs::temp_directory_path() / ("rampart_calib_" + std::to_string(getpid()));
  fs::create_directories(dir);
  {
    std::ofstream(dir / "a.csv") << "# two-lane edge data\ndensity_veh_per_km,flow_veh_per_h\n"
                                 << "20,3600\n,100\n100,1800\n";
  }
  const rm::FlowDensitySamples s = rm::ReadFlowDensityCsv((dir / "a.csv").string(), 2.0);
  BOOST_REQUIRE(s.density.size() == 3);
  // 20 veh/km on 2 lanes = 0.01 veh/m per lane; 3600 veh/h on 2 lanes = 0.5 veh/s per lane.
  BOOST_TEST(s.density[0] == 0.01, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(s.flow[0] == 0.5, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(std::isnan(s.density[1]));
  { std::ofstream(dir / "b.csv") << "density,flow\n1,2\n"; }
  BOOST_TEST(FlowDensityRefusal(dir / "b.csv").find("density_veh_per_m or density_veh_per_km") != std::string::npos);
  { std::ofstream(dir / "c.csv") << "density_veh_per_m,flow_veh_per_s\n0.01,abc\n"; }
  BOOST_TEST(FlowDensityRefusal(dir / "c.csv").find("line 2, column 'flow_veh_per_s'") != std::string::npos);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(files_and_plot) {
  Eigen::VectorXd rho, q;
  Synthetic(800, 0.03, 5, &rho, &q);
  const auto s = rm::TriangularDiagramFit::Fit(rho, q, {});
  BOOST_REQUIRE(s.is_success());
  // RAMPART_CALIBRATION_PLOT_DIR keeps the files for looking at the plot.
  const char* keep = std::getenv("RAMPART_CALIBRATION_PLOT_DIR");
  const fs::path dir = keep ? fs::path(keep)
                            : fs::temp_directory_path() / ("rampart_plot_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::string message;
  const bool plotted = rm::WriteCalibrationFiles(dir.string(), rho, q, s, "synthetic", &message);
  BOOST_TEST(fs::exists(dir / "fit.json"));
  BOOST_TEST(fs::exists(dir / "fit.gp"));
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    BOOST_TEST(plotted, message);
    BOOST_TEST(fs::file_size(dir / "fit.png") > 1000u);
  } else {
    BOOST_TEST_MESSAGE("gnuplot absent: plot not checked");
  }
  if (!keep) fs::remove_all(dir);
}

BOOST_AUTO_TEST_SUITE_END()
