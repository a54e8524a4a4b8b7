// Gain files: JSON round trip, the independent recheck (holds; fails when tampered),
// refusal to write an uncertified file, and the .mat round trip through scipy/octave.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "rampart/design/design.h"
#include "rampart/design/gain_file.h"
#include "design/small_network.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace fs = std::filesystem;
using Eigen::MatrixXd;

namespace {

/// A certified multiplier design on N = 3 (uncongested region, one sensor on section 3)
/// and one derived design with every state measured.
rd::GainFile Design(rd::Formulation f) {
  const rm::Network net = rampart::testing::SmallNetwork();
  const rm::ActmModel model(net);
  const rm::StepInputs in = rampart::testing::SmallInputs(net);
  const bool multiplier = f == rd::Formulation::kMultiplier;
  const rm::Region region = rd::MakeRegion(multiplier ? "uncongested" : "full", model, in);
  rd::ProblemOptions po;
  po.lipschitz_samples = 100;
  const std::vector<int> measured = multiplier ? std::vector<int>{2} : std::vector<int>{0, 1, 2, 3, 4};
  const rd::ObserverProblem d = rd::MakeObserverProblem(model, in, rd::SensorMatrix(5, measured), region, po, nullptr);
  rd::DesignOptions o;
  o.formulation = f;
  rd::GainFile g;
  const rd::DesignSummary s = rd::SolveTheoremOne(d, o, &g);
  BOOST_REQUIRE_MESSAGE(s.is_certified(), s.FullReport());
  g.region = region;
  g.scenario_json = "{\"name\": \"three cells\"}";
  g.sensor_names = {"y1 (section 3)"};
  return g;
}

fs::path TempDir() {
  const fs::path d = fs::temp_directory_path() / ("rampart-gain-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(gain_file_test)

BOOST_AUTO_TEST_CASE(json_round_trip_and_recheck) {
  const fs::path dir = TempDir();
  for (rd::Formulation f : {rd::Formulation::kMultiplier, rd::Formulation::kDerived}) {
    const rd::GainFile g = Design(f);
    BOOST_CHECK(g.certificate.holds);
    // The recheck is relative to the scale of P: with the paper's mu1 = 1e4, P is ~1e-6.
    BOOST_CHECK_CLOSE(g.mu, std::sqrt(g.mu0 * g.mu1 + g.mu2), 1e-10);
    const fs::path path = dir / ("gains-" + rd::ToString(f) + ".json");
    rd::WriteGainFile(g, path.string());
    const rd::GainFile r = rd::ReadGainFile(path.string());
    BOOST_CHECK_EQUAL(r.formulation, rd::ToString(f));
    BOOST_CHECK_EQUAL(r.region.name, g.region.name);
    // %.17g JSON doubles round trip exactly (nlohmann_json).
    BOOST_CHECK((r.L - g.L).cwiseAbs().maxCoeff() == 0.0);
    BOOST_CHECK((r.P - g.P).cwiseAbs().maxCoeff() == 0.0);
    BOOST_CHECK_EQUAL(r.mu, g.mu);
    BOOST_CHECK_EQUAL(r.multipliers.size(), g.multipliers.size());
    const rd::Certificate c = rd::RecheckCertificate(r);
    BOOST_CHECK(c.holds);
    BOOST_REQUIRE_EQUAL(c.blocks.size(), 2u);
    for (const auto& b : c.blocks) BOOST_CHECK_LE(b.max_eigenvalue, -c.required_margin);
    BOOST_CHECK_CLOSE(c.required_margin, 1e-6 * c.p_min_eigenvalue, 1e-9);

    // Tampering with one entry of L breaks the certificate, and the writer refuses it.
    rd::GainFile t = r;
    t.L(0, 0) += 5.0;
    BOOST_CHECK(!rd::RecheckCertificate(t).holds);
    const fs::path bad = dir / "tampered.json";
    BOOST_CHECK_THROW(rd::WriteGainFile(t, bad.string()), std::runtime_error);
    BOOST_CHECK(!fs::exists(bad));
    // So does claiming a smaller mu than certified.
    rd::GainFile m = r;
    m.mu0 *= 0.5;
    m.mu = std::sqrt(m.mu0 * m.mu1 + m.mu2);
    BOOST_CHECK(!rd::RecheckCertificate(m).holds);
  }
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(malformed_file_is_bad_input) {
  const fs::path dir = TempDir();
  const fs::path path = dir / "bad.json";
  std::ofstream(path) << "{\"format\": \"rampart-gains\", \"version\": 1, \"formulation\": \"derived\", \"C\": [[1, 0]]}";
  BOOST_CHECK_THROW(rd::ReadGainFile(path.string()), std::invalid_argument);
  std::ofstream(path) << "not json";
  BOOST_CHECK_THROW(rd::ReadGainFile(path.string()), std::invalid_argument);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(mat_round_trip_with_scipy_and_octave) {
  const fs::path dir = TempDir();
  const rd::GainFile g = Design(rd::Formulation::kMultiplier);
  const fs::path mat = dir / "gains.mat";
  rd::WriteGainMat(g, mat.string());
  BOOST_REQUIRE(fs::exists(mat));
  const fs::path out = dir / "scipy.txt";
  if (std::system("/usr/bin/python3 -c 'import scipy.io' > /dev/null 2>&1") == 0) {
    const std::string cmd =
        "/usr/bin/python3 -c \"import scipy.io as s; d = s.loadmat('" + mat.string() +
        "'); L = d['L']; print(L.shape[0], L.shape[1]); print('%.17g' % L[0, 0]); print('%.17g' % d['mu'][0, 0]); "
        "print(d['formulation'][0]); print('%.17g' % d['P'][-1, -1])\" > " + out.string();
    BOOST_REQUIRE_EQUAL(std::system(cmd.c_str()), 0);
    std::ifstream in(out);
    int rows = 0, cols = 0;
    double l00 = 0, mu = 0, plast = 0;
    std::string formulation;
    in >> rows >> cols >> l00 >> mu >> formulation >> plast;
    BOOST_CHECK_EQUAL(rows, g.L.rows());
    BOOST_CHECK_EQUAL(cols, g.L.cols());
    BOOST_CHECK_EQUAL(l00, g.L(0, 0));
    BOOST_CHECK_EQUAL(mu, g.mu);
    BOOST_CHECK_EQUAL(formulation, "multiplier");
    BOOST_CHECK_EQUAL(plast, g.P(g.P.rows() - 1, g.P.cols() - 1));
  } else {
    BOOST_TEST_MESSAGE("python3 with scipy is not installed: skipping the scipy.io.loadmat check");
  }
  if (std::system("command -v octave > /dev/null 2>&1") == 0) {
    const std::string cmd = "octave --no-gui --quiet --eval \"load('" + mat.string() +
                            "'); printf('%.17g\\n', mu); printf('%d\\n', rows(L));\" > " + out.string();
    BOOST_REQUIRE_EQUAL(std::system(cmd.c_str()), 0);
    std::ifstream in(out);
    double mu = 0;
    int rows = 0;
    in >> mu >> rows;
    BOOST_CHECK_EQUAL(mu, g.mu);
    BOOST_CHECK_EQUAL(rows, g.L.rows());
  } else {
    BOOST_TEST_MESSAGE("octave is not installed: skipping the Octave load check");
  }
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_SUITE_END()
