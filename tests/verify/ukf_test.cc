// The UKF baseline (docs/verification.md): exactness on linear models against a
// Kalman filter written out here, and survival of the paper's delicate weights.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "rampart/model/actm.h"
#include "rampart/model/random.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/metrics.h"
#include "rampart/verify/ukf.h"

namespace {

using rampart::verify::UnscentedKalmanFilter;

/// Textbook Kalman filter for x+ = A x + b + q, y = C x + r (the reference).
struct KalmanFilter {
  Eigen::MatrixXd A, C, Q, R, P;
  Eigen::VectorXd b, x;
  void Correct(const Eigen::VectorXd& y) {
    const Eigen::MatrixXd S = C * P * C.transpose() + R;
    const Eigen::MatrixXd K = P * C.transpose() * S.inverse();
    x += K * (y - C * x);
    P = P - K * S * K.transpose();
  }
  void Predict() {
    x = A * x + b;
    P = A * P * A.transpose() + Q;
  }
};

double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

/// The largest gaps between the UKF and the reference Kalman filter over a run: state
/// (max abs) and covariance (relative Frobenius), checked after every half step.
struct FilterGap {
  double x = 0.0, p = 0.0;
  void Update(const UnscentedKalmanFilter& ukf, const KalmanFilter& kf) {
    x = std::max(x, (ukf.state() - kf.x).cwiseAbs().maxCoeff());
    p = std::max(p, RelativeDifference(ukf.covariance(), kf.P));
  }
  /// One step of both filters: correct with y, then predict (the UKF through `process`).
  void Step(UnscentedKalmanFilter& ukf, KalmanFilter& kf, const Eigen::VectorXd& y,
            const UnscentedKalmanFilter::ProcessFunction& process) {
    ukf.Correct(y);
    kf.Correct(y);
    Update(ukf, kf);
    ukf.Predict(process);
    kf.Predict();
    Update(ukf, kf);
  }
};

}  // namespace

BOOST_AUTO_TEST_SUITE(ukf_test)

BOOST_AUTO_TEST_CASE(weights_of_the_paper_setting) {
  // docs/paper-notes.md section 4: n = 30, alpha = 0.01, kappa = -4: n + lambda = 0.0026 and the
  // centre weight lambda / (n + lambda) = 1 - 30 / 0.0026 = -11537.46.
  const Eigen::MatrixXd C = Eigen::MatrixXd::Identity(13, 30);
  UnscentedKalmanFilter ukf(C, UnscentedKalmanFilter::Options{});
  BOOST_CHECK_CLOSE(ukf.spread() * ukf.spread(), 0.0026, 1e-10);
  BOOST_CHECK_CLOSE(ukf.mean_weights()[0], 1.0 - 30.0 / 0.0026, 1e-10);
  BOOST_CHECK_CLOSE(ukf.covariance_weights()[0], 1.0 - 30.0 / 0.0026 + 1.0 - 1e-4 + 2.0, 1e-10);
  BOOST_CHECK_CLOSE(ukf.mean_weights().sum(), 1.0, 1e-9);
  BOOST_CHECK_CLOSE(ukf.mean_weights()[1], 1.0 / (2 * 0.0026), 1e-10);
}

BOOST_AUTO_TEST_CASE(options_are_validated) {
  UnscentedKalmanFilter::Options o;
  std::string error;
  BOOST_CHECK(o.IsValid(30, 13, &error));
  o.kappa = -30;  // n + kappa = 0: no spread
  BOOST_CHECK(!o.IsValid(30, 13, &error));
  BOOST_CHECK(error.find("kappa") != std::string::npos);
  o = {};
  o.measurement_noise_variance = 0.0;
  BOOST_CHECK(!o.IsValid(30, 13, &error));
  BOOST_CHECK_THROW(UnscentedKalmanFilter(Eigen::MatrixXd::Identity(2, 2), o), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(linear_model_agrees_with_kalman_filter) {
  // A random stable linear model, n = 6, p = 3, with the paper's sigma-point
  // constants (n + lambda = alpha^2 (n + kappa) = 2e-4: the same delicate weights).
  const int n = 6, p = 3;
  rampart::model::Random rng(7);
  Eigen::MatrixXd A(n, n), C = Eigen::MatrixXd::Zero(p, n);
  // Stable by Gershgorin: |a_ii| <= 0.75, sum_j!=i |a_ij| <= 5 * 0.04 = 0.2.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = 0.08 * (rng.Uniform() - 0.5);
  A.diagonal().array() += 0.7;
  C(0, 0) = C(1, 2) = C(2, 5) = 1.0;
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = 0.01 * rng.Uniform();
  UnscentedKalmanFilter::Options o;
  UnscentedKalmanFilter ukf(C, o);
  KalmanFilter kf{A, C, o.process_noise_variance * Eigen::MatrixXd::Identity(n, n),
                  o.measurement_noise_variance * Eigen::MatrixXd::Identity(p, p),
                  o.initial_covariance_variance * Eigen::MatrixXd::Identity(n, n), b,
                  Eigen::VectorXd::Constant(n, 0.5)};
  ukf.Initialize(kf.x);
  Eigen::VectorXd x_true = Eigen::VectorXd::Constant(n, 1.0);
  const auto process = [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) {
    out.noalias() = A * x;
    out += b;
  };
  FilterGap gap;
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd y = C * x_true;
    for (int i = 0; i < p; ++i) y[i] += 0.03 * rng.Normal();
    gap.Step(ukf, kf, y, process);
    x_true = A * x_true + b;
  }
  BOOST_TEST_MESSAGE("linear n=6: max |x_ukf - x_kf| = " << gap.x << ", max rel P diff = " << gap.p);
  BOOST_CHECK_LT(gap.x, 1e-8);
  BOOST_CHECK_LT(gap.p, 1e-8);
  BOOST_CHECK_EQUAL(ukf.summary().cholesky_failures, 0);
  BOOST_CHECK_EQUAL(ukf.summary().clamped_components, 0);
}

BOOST_AUTO_TEST_CASE(actm_free_flow_agrees_with_kalman_filter) {
  // The paper's network (n = 30, p = 13) through the real ACTM, kept in the
  // uncongested regime: every min keeps its free-flow branch, so F(x) = (I + J) x + c
  // is affine and the UKF must equal the Kalman filter of that affine model. Q is
  // small so that every sigma point stays inside the regime (checked below).
  const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  const rampart::model::ActmModel model(scenario.network);
  const int n = model.num_states();
  rampart::model::StepInputs in;
  in.beta = scenario.split_ratio;
  in.xi = scenario.xi;
  in.u = Eigen::VectorXd::Constant(model.num_inputs(), 0.1);
  in.u[0] = 0.25;  // f_in
  in.u[1] = 1.0;   // f_out: no downstream restriction
  for (int l = 0; l < model.network().NumOffRamps(); ++l)
    in.u[2 + model.network().NumOnRamps() + l] = 1.0;  // off-ramp exits open
  in.u.segment(2, model.network().NumOnRamps()).setConstant(0.02);
  const rampart::model::MinGraph graph = model.BuildMinGraph(in);
  rampart::model::Regime free;
  for (const auto& node : graph.nodes) free.active.push_back(node.free_flow_branch);
  const rampart::model::RegimeAffine affine = graph.Affine(free);

  const Eigen::MatrixXd C = scenario.sensors.OutputMatrix(scenario.network);
  UnscentedKalmanFilter::Options o;
  o.process_noise_variance = 1e-8;
  o.initial_covariance_variance = 1e-6;
  o.state_lower = Eigen::VectorXd::Zero(n);
  o.state_upper = model.network().JamDensities();
  o.clamp_sigma_points = false;  // projection would not change them here, but be explicit
  UnscentedKalmanFilter ukf(C, o);
  KalmanFilter kf{Eigen::MatrixXd::Identity(n, n) + affine.jacobian, C,
                  o.process_noise_variance * Eigen::MatrixXd::Identity(n, n),
                  o.measurement_noise_variance * Eigen::MatrixXd::Identity(C.rows(), C.rows()),
                  o.initial_covariance_variance * Eigen::MatrixXd::Identity(n, n), affine.offset,
                  Eigen::VectorXd::Constant(n, 0.008)};
  kf.x.segment(10, 20).setConstant(0.003);
  ukf.Initialize(kf.x);
  Eigen::VectorXd x_true = Eigen::VectorXd::Constant(n, 0.01);
  x_true.segment(10, 20).setConstant(0.002);
  int64_t outside = 0;
  rampart::model::Regime active;
  const auto process = [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) {
    model.Jacobian(x, in, &active);
    if (active.active != free.active) ++outside;
    model.Step(x, in, out);
  };
  rampart::model::Random rng(3);
  FilterGap gap;
  Eigen::VectorXd next(n);
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd y = C * x_true;
    for (int i = 0; i < y.size(); ++i) y[i] += 1e-4 * rng.Normal();
    gap.Step(ukf, kf, y, process);
    model.Step(x_true, in, next);
    x_true = next;
  }
  BOOST_TEST_MESSAGE("ACTM free flow n=30: max |x_ukf - x_kf| = " << gap.x << ", max rel P diff = "
                                                                   << gap.p << ", sigma points outside "
                                                                   << outside);
  BOOST_REQUIRE_EQUAL(outside, 0);  // the premise: the model is affine on every sigma point
  BOOST_CHECK_LT(gap.x, 1e-8);
  BOOST_CHECK_LT(gap.p, 1e-8);
  BOOST_CHECK_EQUAL(ukf.summary().clamped_components, 0);
}

BOOST_AUTO_TEST_CASE(survives_paper_weights_on_3000_steps) {
  // The paper's case study with the paper's UKF settings (docs/paper-notes.md section 4).
  const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  const rampart::model::ActmModel model(scenario.network);
  const rampart::model::Simulation sim = rampart::model::Simulate(scenario);
  const int n = model.num_states(), K = sim.NumSteps();
  BOOST_REQUIRE_EQUAL(K, 3000);
  const Eigen::MatrixXd C = scenario.sensors.OutputMatrix(scenario.network);
  UnscentedKalmanFilter::Options o;  // paper defaults
  o.state_lower = Eigen::VectorXd::Zero(n);
  o.state_upper = model.network().JamDensities();
  UnscentedKalmanFilter ukf(C, o);
  ukf.Initialize(Eigen::VectorXd::Zero(n));
  rampart::model::StepInputs in;
  const auto process = [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) {
    model.Step(x, in, out);
  };
  Eigen::MatrixXd errors(n, K);
  double min_eig = 0.0;
  for (int k = 0; k < K; ++k) {
    ukf.Correct(sim.measurements.col(k));
    sim.inputs.Get(k, &in);
    ukf.Predict(process);
    errors.col(k) = sim.states.col(k + 1) - ukf.state();
    BOOST_REQUIRE(ukf.state().allFinite());
    BOOST_REQUIRE(ukf.covariance().allFinite());
    BOOST_REQUIRE((ukf.state().array() >= 0.0).all());
    BOOST_REQUIRE((ukf.state().array() <= o.state_upper.array()).all());
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ukf.covariance(), Eigen::EigenvaluesOnly);
  min_eig = eig.eigenvalues().minCoeff();
  const double rmse = rampart::verify::PaperRmse(errors);
  BOOST_TEST_MESSAGE("paper case UKF: " << ukf.summary().BriefReport() << "; RMSE " << rmse
                                        << ", min eig(P) " << min_eig);
  BOOST_CHECK_EQUAL(ukf.summary().corrections, 3000);
  BOOST_CHECK_EQUAL(ukf.summary().predictions, 3000);
  BOOST_CHECK(std::isfinite(rmse));
  // The covariance stays symmetric positive semidefinite (to rounding of its scale).
  BOOST_CHECK_LE((ukf.covariance() - ukf.covariance().transpose()).cwiseAbs().maxCoeff(),
                 1e-12 * ukf.covariance().cwiseAbs().maxCoeff());
  BOOST_CHECK_GE(min_eig, -1e-12 * ukf.covariance().cwiseAbs().maxCoeff());
}

BOOST_AUTO_TEST_CASE(indefinite_covariance_is_repaired_and_counted) {
  // P0 with a negative eigenvalue: the Cholesky factorisation fails, the filter
  // retries with jitter, then clips eigenvalues, counts both and carries on.
  const int n = 4;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, n);
  C(0, 0) = C(1, 3) = 1.0;
  UnscentedKalmanFilter::Options o;
  o.kappa = 0.0;
  UnscentedKalmanFilter ukf(C, o);
  Eigen::MatrixXd P0 = 1e-3 * Eigen::MatrixXd::Identity(n, n);
  P0(1, 1) = -5e-3;  // far below what jitter of 1e-12 .. 1e-5 times the scale fixes
  ukf.Initialize(Eigen::VectorXd::Constant(n, 0.1), P0);
  ukf.Correct(Eigen::VectorXd::Constant(2, 0.1));
  BOOST_CHECK_EQUAL(ukf.summary().cholesky_failures, 1);
  BOOST_CHECK_EQUAL(ukf.summary().jitter_retries, o.max_jitter_attempts);
  BOOST_CHECK_EQUAL(ukf.summary().eigenvalue_repairs, 1);
  BOOST_CHECK(ukf.state().allFinite());
  // A mildly indefinite P0 (-1e-18 on a 1e-3 scale) is fixed by a small jitter.
  UnscentedKalmanFilter ukf2(C, o);
  P0(1, 1) = -1e-18;
  ukf2.Initialize(Eigen::VectorXd::Constant(n, 0.1), P0);
  ukf2.Predict([](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) { out = 0.9 * x; });
  BOOST_CHECK_EQUAL(ukf2.summary().cholesky_failures, 1);
  BOOST_CHECK_EQUAL(ukf2.summary().eigenvalue_repairs, 0);
  BOOST_CHECK_GT(ukf2.summary().max_jitter, 0.0);
  BOOST_CHECK_LE(ukf2.summary().max_jitter, 1e-12);
}

BOOST_AUTO_TEST_SUITE_END()
