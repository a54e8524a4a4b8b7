// The ACTM model (model/src/actm.cc): conservation, invariance, fixed points,
// wave speed, Jacobians, the min graph and its enclosure, edge cases.
#include "rampart/model/actm.h"

#include <Eigen/SVD>
#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <random>

#include "rampart/model/input_error.h"

namespace rm = rampart::model;

namespace {

// The paper's case study network (docs/paper-notes.md section 1): N = 10, every section with
// an on-ramp and an off-ramp.
rm::Network PaperNetwork() {
  rm::Network net;
  net.num_sections = 10;
  for (int i = 0; i < 10; ++i) {
    net.on_ramp_sections.push_back(i);
    net.off_ramp_sections.push_back(i);
  }
  return net;
}

// A random layout: each section gets an on-ramp / off-ramp with probability 1/2.
rm::Network RandomNetwork(std::mt19937_64& rng, int num_sections, bool random_lanes = false) {
  rm::Network net;
  net.num_sections = num_sections;
  std::bernoulli_distribution coin(0.5);
  for (int i = 0; i < num_sections; ++i) {
    if (coin(rng)) net.on_ramp_sections.push_back(i);
    if (coin(rng)) net.off_ramp_sections.push_back(i);
  }
  if (random_lanes) {
    std::uniform_int_distribution<int> lanes(1, 3);
    for (int i = 0; i < num_sections; ++i) net.lanes.push_back(lanes(rng));
  }
  return net;
}

/// The network of trial `trial` of a randomized case: the paper's first, then random ones
/// of 1 .. max_sections sections.
rm::Network TrialNetwork(std::mt19937_64& rng, int trial, int max_sections, bool random_lanes = false) {
  return trial == 0 ? PaperNetwork() : RandomNetwork(rng, 1 + trial % max_sections, random_lanes);
}

// Admissible inputs: u in [0, v_f rho_c], beta in [0, 1] (with exact 0 and 1 now
// and then), xi in [0, w_c].
rm::StepInputs RandomInputs(std::mt19937_64& rng, const rm::Network& net) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  rm::StepInputs in;
  in.u.resize(net.NumInputs());
  for (int k = 0; k < in.u.size(); ++k) in.u[k] = unit(rng) * net.fd.Capacity();
  in.beta.resize(net.NumOffRamps());
  for (int k = 0; k < in.beta.size(); ++k) {
    const double p = unit(rng);
    in.beta[k] = p < 0.1 ? 0.0 : (p < 0.2 ? 1.0 : unit(rng));
  }
  in.xi.resize(net.NumOnRamps());
  for (int k = 0; k < in.xi.size(); ++k) in.xi[k] = unit(rng) * net.fd.congestion_wave_speed;
  return in;
}

Eigen::VectorXd RandomState(std::mt19937_64& rng, const rm::Network& net, double fraction = 1.0) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd x(net.NumStates());
  for (int j = 0; j < x.size(); ++j) x[j] = unit(rng) * fraction * net.JamDensity(j);
  return x;
}

rm::StepInputs UniformInputs(const rm::Network& net, double f_in, double f_out, double ramp,
                             double beta, double xi) {
  rm::StepInputs in;
  in.u = Eigen::VectorXd::Constant(net.NumInputs(), ramp);
  in.u[0] = f_in;
  in.u[1] = f_out;
  in.beta = Eigen::VectorXd::Constant(net.NumOffRamps(), beta);
  in.xi = Eigen::VectorXd::Constant(net.NumOnRamps(), xi);
  return in;
}

// Smallest gap, over all nodes, between the active branch and the next smallest
// branch at x: FD steps much smaller than this cannot switch a branch.
double SwitchMargin(const rm::MinGraph& g, const Eigen::VectorXd& x) {
  Eigen::VectorXd v;
  g.EvaluateNodes(x, &v);
  double margin = std::numeric_limits<double>::infinity();
  for (int j = 0; j < g.NumNodes(); ++j) {
    std::vector<double> values;
    for (const auto& b : g.nodes[j].branches) {
      if (std::isinf(b.constant)) continue;
      double value = b.constant;
      for (const auto& [k, c] : b.x_coeffs) value += c * x[k];
      for (const auto& [k, c] : b.node_coeffs) value += c * v[k];
      values.push_back(value);
    }
    std::sort(values.begin(), values.end());
    if (values.size() >= 2) margin = std::min(margin, values[1] - values[0]);
  }
  return margin;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(actm_test)

BOOST_AUTO_TEST_CASE(paper_network_dimensions_and_names) {
  const rm::Network net = PaperNetwork();
  BOOST_TEST(net.NumStates() == 30);
  BOOST_TEST(net.NumInputs() == 22);
  BOOST_TEST(net.StateName(2) == "section 3");
  BOOST_TEST(net.StateName(11) == "on-ramp 2 (section 2)");
  BOOST_TEST(net.StateName(20) == "off-ramp 1 (section 1)");
  // Reference: by hand, v_f rho_c = 0.719334, w_c (rho_m - rho_c) = 0.722670:
  // (0.722670 - 0.719334) / 0.719334 = 0.004638.
  BOOST_TEST(net.ContinuityMismatch() == 0.004638, boost::test_tools::tolerance(1e-3));
}

BOOST_AUTO_TEST_CASE(network_validation_names_the_field) {
  rm::Network net = PaperNetwork();
  net.time_step = 10.0;  // v_f T / l = 1.44
  try {
    net.Validate("case.json");
    BOOST_FAIL("CFL violation accepted");
  } catch (const rampart::InputError& e) {
    const std::string what = e.what();
    BOOST_TEST(what.find("case.json: field 'time_step_s'") != std::string::npos);
    BOOST_TEST(what.find("CFL") != std::string::npos);
    BOOST_TEST(what.find("1.44") != std::string::npos);
  }
  net = PaperNetwork();
  net.cell_length = -200.0;
  BOOST_CHECK_THROW(net.Validate(), rampart::InputError);
  net = PaperNetwork();
  net.on_ramp_sections = {0, 10};
  BOOST_CHECK_THROW(net.Validate(), rampart::InputError);
  net = PaperNetwork();
  net.off_ramp_sections = {3, 3};
  BOOST_CHECK_THROW(net.Validate(), rampart::InputError);
  net = PaperNetwork();
  net.fd.critical_density = 0.2;
  BOOST_CHECK_THROW(net.Validate(), rampart::InputError);
  net = PaperNetwork();
  net.lanes = {1, 2};
  BOOST_CHECK_THROW(net.Validate(), rampart::InputError);

  const rm::ActmModel model(PaperNetwork());
  rm::StepInputs in = UniformInputs(model.network(), 0.3, 0.7, 0.1, 0.1, 3.0);
  BOOST_CHECK_NO_THROW(model.ValidateInputs(in));
  in.beta[2] = 1.5;
  BOOST_CHECK_THROW(model.ValidateInputs(in), rampart::InputError);
  in.beta[2] = 0.1;
  in.xi[0] = 7.0;  // > w_c
  BOOST_CHECK_THROW(model.ValidateInputs(in), rampart::InputError);
  in.xi[0] = 3.0;
  in.u[4] = std::nan("");
  BOOST_CHECK_THROW(model.ValidateInputs(in), rampart::InputError);
  in.u.resize(3);
  BOOST_CHECK_THROW(model.ValidateInputs(in), rampart::InputError);
}

// Change of l sum(rho) over all cells == T sum(net boundary flow), to 1e-12
// relative (reference: exact conservation of the scheme, paper eq. CTM_flow_conservation).
BOOST_AUTO_TEST_CASE(vehicle_conservation) {
  std::mt19937_64 rng(20261214);
  for (int trial = 0; trial < 40; ++trial) {
    const rm::Network net = TrialNetwork(rng, trial, 15, trial % 3 == 0);
    const rm::ActmModel model(net);
    Eigen::VectorXd x = RandomState(rng, net, 0.8);
    Eigen::VectorXd next(x.size());
    const double initial = net.cell_length * x.sum();
    double boundary = 0.0;    // T sum_k (inflow - outflow)
    double throughput = 0.0;  // scale for the relative test: vehicles moved in total
    for (int k = 0; k < 2000; ++k) {
      const rm::StepInputs in = RandomInputs(rng, net);
      const double flow = model.NetBoundaryFlow(x, in);
      boundary += net.time_step * flow;
      throughput += net.time_step * in.u.sum();
      model.Step(x, in, next);
      x.swap(next);
    }
    const double change = net.cell_length * x.sum() - initial;
    const double scale = std::max(initial, throughput);
    BOOST_TEST(std::abs(change - boundary) <= 1e-12 * scale,
               "trial " << trial << ": change " << change << " boundary " << boundary);
  }
}

// The box [0, rho_m]^n is invariant for admissible inputs (paper section II with
// CFL; the argument is in docs/model.md).
BOOST_AUTO_TEST_CASE(box_invariance_randomized) {
  for (int seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    const rm::Network net = RandomNetwork(rng, 1 + seed % 12, seed % 2 == 0);
    const rm::ActmModel model(net);
    const Eigen::VectorXd jam = net.JamDensities();
    Eigen::VectorXd x = RandomState(rng, net);
    // Start some runs at the corners of the box.
    if (seed % 5 == 0) x = jam;
    if (seed % 5 == 1) x.setZero();
    Eigen::VectorXd next(x.size());
    for (int k = 0; k < 300; ++k) {
      const rm::StepInputs in = RandomInputs(rng, net);
      model.Step(x, in, next);
      x.swap(next);
      for (int j = 0; j < x.size(); ++j) {
        if (!(x[j] >= 0.0 && x[j] <= jam[j] * (1.0 + 1e-15))) {
          BOOST_FAIL("seed " << seed << " step " << k << ": " << net.StateName(j) << " = " << x[j]
                             << " outside [0, " << jam[j] << "]");
        }
      }
    }
  }
}

// Uniform free flow with matching inflow is an equilibrium: f = 0 up to rounding.
BOOST_AUTO_TEST_CASE(uniform_free_flow_is_a_fixed_point) {
  {  // No ramps: q = v_f rho everywhere, f_in = v_f rho.
    rm::Network net;
    net.num_sections = 8;
    const rm::ActmModel model(net);
    const double rho = 0.015;  // < rho_c
    Eigen::VectorXd x = Eigen::VectorXd::Constant(8, rho);
    const rm::StepInputs in =
        UniformInputs(net, net.fd.free_flow_speed * rho, net.fd.Capacity(), 0.0, 0.0, 0.0);
    Eigen::VectorXd f(8);
    model.EvaluateF(x, in, f);
    BOOST_TEST(f.cwiseAbs().maxCoeff() == 0.0);
  }
  {  // Every section with both ramps: on-ramp feeds r = beta v_f rho, off-ramp takes beta o.
    const rm::Network net = PaperNetwork();
    const rm::ActmModel model(net);
    const double rho = 0.012, beta = 0.1, vf = net.fd.free_flow_speed;
    Eigen::VectorXd x(30);
    x.head(10).setConstant(rho);
    x.segment(10, 10).setConstant(beta * rho);  // v_f rhohat = beta v_f rho
    x.tail(10).setConstant(beta * rho);         // v_f rhocheck = s
    rm::StepInputs in = UniformInputs(net, (1 - beta) * vf * rho, net.fd.Capacity(), 0.0, beta,
                                      net.fd.congestion_wave_speed / 2);
    for (int j = 0; j < 10; ++j) in.u[2 + j] = beta * vf * rho;     // fhat = r
    for (int l = 0; l < 10; ++l) in.u[12 + l] = net.fd.Capacity();  // fcheck not binding
    Eigen::VectorXd f(30);
    model.EvaluateF(x, in, f);
    // Reference: 0 exactly in exact arithmetic; the tolerance is a few ulps of the flows.
    BOOST_TEST(f.cwiseAbs().maxCoeff() <= 1e-17);
  }
}

// A step between two congested densities travels upstream at w_c: in the congested
// branch the scheme is the upwind scheme of rho_t - w_c rho_x = 0 (docs/model.md), so
// section i (1-based) crosses the midpoint at t_i = (N - i + 1/2) l / w_c within one
// cell's travel time l / w_c.
BOOST_AUTO_TEST_CASE(congestion_wave_travels_upstream_at_wc) {
  rm::Network net;
  net.num_sections = 10;
  const rm::ActmModel model(net);
  const double wc = net.fd.congestion_wave_speed, rhom = net.fd.jam_density;
  const double rho_a = 0.06, rho_b = 0.11;  // both > rho_c: congested
  Eigen::VectorXd x = Eigen::VectorXd::Constant(10, rho_a);
  // Upstream inflow equals the congested flow of rho_a; downstream outflow drops to
  // the flow of rho_b at t = 0.
  const rm::StepInputs in =
      UniformInputs(net, wc * (rhom - rho_a), wc * (rhom - rho_b), 0.0, 0.0, 0.0);
  const double mid = 0.5 * (rho_a + rho_b);
  std::vector<double> crossing(10, -1.0);
  Eigen::VectorXd next(10);
  for (int k = 1; k <= 400; ++k) {
    model.Step(x, in, next);
    x.swap(next);
    for (int i = 0; i < 10; ++i)
      if (crossing[i] < 0 && x[i] >= mid) crossing[i] = k * net.time_step;
  }
  const double cell_time = net.cell_length / wc;  // 30 s
  for (int i = 0; i < 10; ++i) {
    const double expected = (10 - (i + 1) + 0.5) * cell_time;
    BOOST_TEST(crossing[i] > 0.0, "section " << i + 1 << " never congested");
    BOOST_TEST(
        std::abs(crossing[i] - expected) <= cell_time,
        "section " << i + 1 << ": crossing " << crossing[i] << " s, expected " << expected << " s");
  }
  // Upstream order: each crossing strictly after the downstream neighbour's.
  for (int i = 0; i + 1 < 10; ++i) BOOST_TEST(crossing[i] > crossing[i + 1]);
}

// The generic min-graph evaluation equals the hand-written kernel.
BOOST_AUTO_TEST_CASE(min_graph_equals_evaluate_f) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const rm::Network net = TrialNetwork(rng, trial, 9, trial % 4 == 0);
    const rm::ActmModel model(net);
    const rm::StepInputs in = RandomInputs(rng, net);
    const rm::MinGraph g = model.BuildMinGraph(in);
    const Eigen::VectorXd x = RandomState(rng, net);
    Eigen::VectorXd f(x.size());
    model.EvaluateF(x, in, f);
    const Eigen::VectorXd fg = g.EvaluateF(x);
    // Reference: the same sums in another order; 1e-15 is ~10 ulps of the flow terms.
    BOOST_TEST((f - fg).cwiseAbs().maxCoeff() <= 1e-15, "trial " << trial);
    // Node layout: one S per section, one r per on-ramp, ...
    BOOST_TEST(g.NumNodes() ==
               2 * net.num_sections + 2 * net.NumOnRamps() + 2 * net.NumOffRamps() + 1);
    for (const auto& node : g.nodes) BOOST_TEST(node.free_flow_branch == 0);
  }
}

// UpdateMinGraph gives exactly the graph BuildMinGraph builds, also when beta moves
// to and from 0 and 1.
BOOST_AUTO_TEST_CASE(update_min_graph_equals_build) {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 50; ++trial) {
    const rm::Network net = TrialNetwork(rng, trial, 9);
    const rm::ActmModel model(net);
    rm::MinGraph g = model.BuildMinGraph(RandomInputs(rng, net));
    for (int k = 0; k < 10; ++k) {
      const rm::StepInputs in = RandomInputs(rng, net);
      model.UpdateMinGraph(in, &g);
      const rm::MinGraph ref = model.BuildMinGraph(in);
      BOOST_TEST_REQUIRE(g.NumNodes() == ref.NumNodes());
      BOOST_TEST((g.output - ref.output).cwiseAbs().maxCoeff() == 0.0);
      for (int j = 0; j < g.NumNodes(); ++j) {
        const auto& a = g.nodes[j].branches;
        const auto& b = ref.nodes[j].branches;
        BOOST_TEST_REQUIRE(a.size() == b.size());
        for (size_t c = 0; c < a.size(); ++c) {
          BOOST_TEST(a[c].constant == b[c].constant);
          BOOST_TEST((a[c].x_coeffs == b[c].x_coeffs));
          BOOST_TEST((a[c].node_coeffs == b[c].node_coeffs));
          BOOST_TEST(a[c].description == b[c].description);
          BOOST_TEST((a[c].kind == b[c].kind));
        }
      }
    }
  }
}

// Analytic Jacobian vs central differences at points away from branch switches.
BOOST_AUTO_TEST_CASE(jacobian_matches_finite_differences) {
  std::mt19937_64 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 400 && checked < 100; ++trial) {
    const rm::Network net = trial % 3 == 0 ? PaperNetwork() : RandomNetwork(rng, 2 + trial % 7);
    const rm::ActmModel model(net);
    const rm::StepInputs in = RandomInputs(rng, net);
    const rm::MinGraph g = model.BuildMinGraph(in);
    const Eigen::VectorXd x = RandomState(rng, net);
    const double h = 1e-7;
    if (SwitchMargin(g, x) < 1e-4) continue;  // |branch change| <= ~7 h per unit step
    ++checked;
    const Eigen::MatrixXd jac = model.Jacobian(x, in);
    const int n = static_cast<int>(x.size());
    Eigen::VectorXd fp(n), fm(n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      model.EvaluateF(xp, in, fp);
      model.EvaluateF(xm, in, fm);
      const Eigen::VectorXd col = (fp - fm) / (2 * h);
      // f is affine near x, so the only error is rounding: ~1e-17 / 1e-7.
      BOOST_TEST((col - jac.col(j)).cwiseAbs().maxCoeff() <= 1e-8,
                 "trial " << trial << " col " << j);
    }
  }
  BOOST_TEST(checked >= 50);
}

// Affine form of a regime: f(x) = J x + offset at the point, and the point satisfies
// its regime's inequalities.
BOOST_AUTO_TEST_CASE(regime_affine_form_and_inequalities) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 100; ++trial) {
    const rm::Network net = TrialNetwork(rng, trial, 8);
    const rm::ActmModel model(net);
    const rm::StepInputs in = RandomInputs(rng, net);
    const Eigen::VectorXd x = RandomState(rng, net);
    rm::Regime regime;
    const Eigen::MatrixXd jac = model.Jacobian(x, in, &regime);
    const rm::RegimeAffine aff = model.Affine(regime, in);
    BOOST_TEST((aff.jacobian - jac).cwiseAbs().maxCoeff() <= 1e-15);
    Eigen::VectorXd f(x.size());
    model.EvaluateF(x, in, f);
    BOOST_TEST((aff.jacobian * x + aff.offset - f).cwiseAbs().maxCoeff() <= 1e-14);
    const Eigen::VectorXd slack = aff.bounds - aff.inequalities * x;
    BOOST_TEST(slack.size() == static_cast<int>(aff.row_node_branch.size()));
    if (slack.size() > 0) BOOST_TEST(slack.minCoeff() >= -1e-14);
  }
  // An omitted branch (beta = 0) cannot be made active.
  const rm::ActmModel model(PaperNetwork());
  rm::StepInputs in = UniformInputs(model.network(), 0.3, 0.7, 0.1, 0.0, 3.0);
  const rm::MinGraph g = model.BuildMinGraph(in);
  rm::Regime regime;
  regime.active.assign(g.NumNodes(), 0);
  regime.active[g.section_outflow[0]] = 2;  // Scheck_1 / beta_1, omitted at beta = 0
  BOOST_CHECK_THROW(model.Affine(regime, in), std::invalid_argument);
}

// The enclosure contains every sampled Jacobian in its box; its spectral-norm bound
// is >= the exact 2-norm of the max-abs matrix (Eigen SVD) and >= every sample's.
BOOST_AUTO_TEST_CASE(enclosure_contains_sampled_jacobians, *boost::unit_test::label("heavy")) {
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 12; ++trial) {
    const rm::Network net =
        trial < 3 ? PaperNetwork() : RandomNetwork(rng, 2 + trial % 6, trial % 2 == 0);
    const rm::ActmModel model(net);
    rm::StepInputs in = RandomInputs(rng, net);
    if (trial == 0) in = UniformInputs(net, 0.5, 0.7, 0.1, 0.1, net.fd.congestion_wave_speed / 2);
    // Inputs under which the uncongested region is well populated: off-ramp exits and
    // merges not binding, moderate inflow.
    rm::StepInputs free_in = in;
    free_in.u[0] = 0.2 * net.fd.Capacity();
    free_in.u.tail(net.NumOffRamps()).setConstant(net.fd.Capacity());
    free_in.xi.setConstant(net.fd.congestion_wave_speed);
    rm::Region user = model.FullRegion();
    user.name = "user";
    user.lower = RandomState(rng, net, 0.5);
    user.upper = user.lower + RandomState(rng, net, 0.5);
    const std::vector<std::pair<rm::Region, rm::StepInputs>> cases = {
        {model.FullRegion(), in}, {model.UncongestedRegion(free_in), free_in}, {user, in}};
    for (const auto& [region, region_in] : cases) {
      const rm::StepInputs& in = region_in;
      // The uncongested region is sampled in the lower half of its box.
      const double reach = region.name == "uncongested" ? 0.5 : 1.0;
      const rm::JacobianEnclosure enc = model.EncloseJacobian(region, in);
      if (enc.region_empty) continue;
      const Eigen::MatrixXd m = enc.lower.cwiseAbs().cwiseMax(enc.upper.cwiseAbs());
      const double exact = Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues()[0];
      const double bound = enc.SpectralNormUpperBound();
      BOOST_TEST(bound >= exact);
      BOOST_TEST(bound <= exact * (1 + 1e-6), "bound " << bound << " exact " << exact);
      int samples = 0;
      for (int s = 0; s < 3000 && samples < 300; ++s) {
        Eigen::VectorXd x(net.NumStates());
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        for (int j = 0; j < x.size(); ++j)
          x[j] = region.lower[j] + reach * unit(rng) * (region.upper[j] - region.lower[j]);
        if (!model.InRegion(region, x, in)) continue;
        ++samples;
        const Eigen::MatrixXd jac = model.Jacobian(x, in);
        BOOST_TEST(((jac - enc.lower).minCoeff() >= 0.0 && (enc.upper - jac).minCoeff() >= 0.0),
                   "region " << region.name << " trial " << trial);
        const double norm = Eigen::JacobiSVD<Eigen::MatrixXd>(jac).singularValues()[0];
        BOOST_TEST(norm <= bound);
      }
      BOOST_TEST(samples > 0, "region " << region.name << " trial " << trial);
    }
  }
}

// The uncongested region: only free-flow branches, so every Jacobian in it is the
// same; a free-flow state is in it and a congested one is not.
BOOST_AUTO_TEST_CASE(uncongested_region) {
  const rm::Network net = PaperNetwork();
  const rm::ActmModel model(net);
  rm::StepInputs in = UniformInputs(net, 0.4, 0.7, 0.05, 0.1, net.fd.congestion_wave_speed / 2);
  in.u.tail(10).setConstant(net.fd.Capacity());  // off-ramp exits not binding
  const rm::Region region = model.UncongestedRegion(in);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(30, 0.01);
  BOOST_TEST(model.InRegion(region, x, in));
  const rm::JacobianEnclosure enc = model.EncloseJacobian(region, in);
  BOOST_TEST(!enc.region_empty);
  const Eigen::MatrixXd jac = model.Jacobian(x, in);
  // Reference: free flow makes f linear with entries (T / l) v_f (1 - beta) etc.; the
  // enclosure is then a point up to the outward rounding.
  BOOST_TEST((enc.upper - enc.lower).cwiseAbs().maxCoeff() <= 1e-12);
  BOOST_TEST((jac - enc.lower).cwiseAbs().maxCoeff() <= 1e-12);
  const double c = net.time_step / net.cell_length * net.fd.free_flow_speed;
  BOOST_TEST(jac(0, 0) == -c, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(jac(1, 0) == 0.9 * c, boost::test_tools::tolerance(1e-14));
  x[3] = 0.08;  // congested section 4
  BOOST_TEST(!model.InRegion(region, x, in));
  BOOST_TEST(model.InRegion(model.FullRegion(), x, in));
}

// beta = 0: nothing enters the off-ramp. beta = 1: nothing continues downstream.
BOOST_AUTO_TEST_CASE(edge_case_split_ratios) {
  const rm::Network net = PaperNetwork();
  const rm::ActmModel model(net);
  const double c = net.time_step / net.cell_length, vf = net.fd.free_flow_speed;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(30, 0.01);
  rm::StepInputs in = UniformInputs(net, 0.2, 0.7, 0.1, 0.0, 3.0);
  in.u.tail(10).setConstant(0.05);  // fcheck
  Eigen::VectorXd f(30);
  model.EvaluateF(x, in, f);
  for (int l = 0; l < 10; ++l)  // off-ramp: inflow 0, outflow min(v_f 0.01, cap, 0.05)
    BOOST_TEST(f[20 + l] == -c * std::min(vf * 0.01, 0.05), boost::test_tools::tolerance(1e-14));
  // beta = 1 at section 3: section 4 receives no mainline flow.
  in.beta.setConstant(0.2);
  in.beta[2] = 1.0;
  const rm::MinGraph g = model.BuildMinGraph(in);
  Eigen::VectorXd v;
  g.EvaluateNodes(x, &v);
  model.EvaluateF(x, in, f);
  const double r4 = v[g.on_ramp_merge[3]], o4 = v[g.section_outflow[3]];
  BOOST_TEST(f[3] == c * (r4 - o4), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(f[22] == c * (v[g.section_outflow[2]] - v[g.off_ramp_outflow[2]]),
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(std::isinf(g.nodes[g.section_outflow[2]].branches[3].constant));
  // Conservation still holds at the edge values.
  Eigen::VectorXd next(30);
  model.Step(x, in, next);
  BOOST_TEST(
      net.cell_length * (next.sum() - x.sum()) == net.time_step * model.NetBoundaryFlow(x, in),
      boost::test_tools::tolerance(1e-12));
}

// Empty ramps merge nothing; a network without ramps works; at jam density with
// f_out = 0 nothing moves.
BOOST_AUTO_TEST_CASE(edge_case_empty_ramps_and_jam) {
  const rm::Network net = PaperNetwork();
  const rm::ActmModel model(net);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(30, 0.01);
  x.segment(10, 10).setZero();  // empty on-ramps
  rm::StepInputs in = UniformInputs(net, 0.2, 0.7, 0.0, 0.1, 3.0);
  const rm::MinGraph g = model.BuildMinGraph(in);
  Eigen::VectorXd v;
  g.EvaluateNodes(x, &v);
  for (int j = 0; j < 10; ++j) BOOST_TEST(v[g.on_ramp_merge[j]] == 0.0);
  Eigen::VectorXd f(30);
  model.EvaluateF(x, in, f);
  for (int j = 0; j < 10; ++j) BOOST_TEST(f[10 + j] == 0.0);  // fhat = 0 and r = 0

  rm::Network plain;
  plain.num_sections = 3;
  const rm::ActmModel bare(plain);
  BOOST_TEST(bare.num_states() == 3);
  BOOST_TEST(bare.num_inputs() == 2);
  Eigen::VectorXd xb = Eigen::VectorXd::Constant(3, plain.fd.jam_density);
  rm::StepInputs jam_in = UniformInputs(plain, 0.5, 0.0, 0.0, 0.0, 0.0);
  Eigen::VectorXd fb(3);
  bare.EvaluateF(xb, jam_in, fb);
  BOOST_TEST(fb.cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST(bare.NetBoundaryFlow(xb, jam_in) == 0.0);
  // Opening f_out lets the last section discharge at its congested supply... of the
  // exit: q_N = min(capacity, f_out).
  jam_in.u[1] = 0.3;
  bare.EvaluateF(xb, jam_in, fb);
  BOOST_TEST(fb[2] == -plain.time_step / plain.cell_length * 0.3,
             boost::test_tools::tolerance(1e-14));
  BOOST_TEST(fb[1] == 0.0);
}

// Lanes scale capacity and jam density of a section.
BOOST_AUTO_TEST_CASE(lanes_scale_capacity) {
  rm::Network net;
  net.num_sections = 2;
  net.lanes = {2, 1};
  const rm::ActmModel model(net);
  BOOST_TEST(net.JamDensity(0) == 2 * net.fd.jam_density);
  Eigen::VectorXd x(2);
  x << 0.04, 0.0;  // above one-lane rho_c but free flow for two lanes
  rm::StepInputs in = UniformInputs(net, 0.0, 10.0, 0.0, 0.0, 0.0);
  Eigen::VectorXd f(2);
  model.EvaluateF(x, in, f);
  // o_1 = min(v_f 0.04, 2 v_f rho_c, S_2 = v_f rho_c (one lane)) = v_f rho_c.
  BOOST_TEST(f[1] == net.time_step / net.cell_length * net.fd.Capacity(),
             boost::test_tools::tolerance(1e-14));
}

// A selectable: F = A x + f is the same dynamics for any A, f and J shift by I - A.
BOOST_AUTO_TEST_CASE(selectable_state_matrix) {
  std::mt19937_64 rng(23);
  const rm::Network net = PaperNetwork();
  const rm::ActmModel identity(net);
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(30, 30) * 0.5;
  a(3, 4) = 0.2;
  const rm::ActmModel shifted(net, a);
  BOOST_TEST(!shifted.state_matrix_is_identity());
  BOOST_TEST(identity.state_matrix_is_identity());
  const rm::StepInputs in = RandomInputs(rng, net);
  const Eigen::VectorXd x = RandomState(rng, net);
  Eigen::VectorXd n1(30), n2(30), f1(30), f2(30);
  identity.Step(x, in, n1);
  shifted.Step(x, in, n2);
  BOOST_TEST((n1 - n2).cwiseAbs().maxCoeff() <= 1e-16);
  shifted.EvaluateF(x, in, f2);
  BOOST_TEST((a * x + f2 - n2).cwiseAbs().maxCoeff() <= 1e-15);
  const Eigen::MatrixXd diff =
      shifted.Jacobian(x, in) - identity.Jacobian(x, in) - (Eigen::MatrixXd::Identity(30, 30) - a);
  BOOST_TEST(diff.cwiseAbs().maxCoeff() <= 1e-15);
  BOOST_TEST((shifted.BuildMinGraph(in).EvaluateF(x) - f2).cwiseAbs().maxCoeff() <= 1e-15);
  BOOST_CHECK_THROW(rm::ActmModel(net, Eigen::MatrixXd::Identity(3, 3)), rampart::InputError);
}

BOOST_AUTO_TEST_SUITE_END()
