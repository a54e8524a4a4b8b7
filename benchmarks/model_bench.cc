// Model throughput: steps per second and ns per cell-step of ActmModel::Step for
// N = 10, 100, 1000 sections, each with an on-ramp and an off-ramp (the paper's
// layout, n = 3N cells), against two peers measured in the same run:
//   - "paper transcription": the paper's equations written directly (demand with
//     the (1 - beta) / beta factors, supply, then q and s = beta / (1 - beta) q),
//     with std::vector temporaries allocated each step;
//   - "generic min graph": MinGraph::EvaluateF, the data-driven evaluation used as
//     the reference in tests (dense output matrix).
// Usage: model_bench [min_seconds_per_case]
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"

namespace rm = rampart::model;

namespace {

rm::Network Layout(int n) {
  rm::Network net;
  net.num_sections = n;
  for (int i = 0; i < n; ++i) {
    net.on_ramp_sections.push_back(i);
    net.off_ramp_sections.push_back(i);
  }
  return net;
}

// The paper's section II equations, transcribed (every section has both ramps, beta in (0, 1)).
void PaperStep(const rm::Network& net, const Eigen::VectorXd& x, const rm::StepInputs& in,
               Eigen::VectorXd& next) {
  const int n = net.num_sections;
  const double vf = net.fd.free_flow_speed, wc = net.fd.congestion_wave_speed;
  const double rc = net.fd.critical_density, rm_ = net.fd.jam_density,
               c = net.time_step / net.cell_length;
  std::vector<double> delta(n), sigma(n + 1), r(n), q(n + 1), s(n), rhat(n), scheck(n);
  for (int i = 0; i < n; ++i) {
    const double xi = in.xi[i];
    r[i] = std::min({vf * x[n + i], xi * (rm_ - x[i]), xi / wc * vf * rc});
    const double b = in.beta[i], bb = 1 - b;
    const double sc = std::min(wc * (rm_ - x[2 * n + i]), vf * rc);
    delta[i] = std::min({bb * vf * x[i], bb * vf * rc, bb / b * sc});
    sigma[i] = std::min(wc * (rm_ - x[i]) - r[i], vf * rc - r[i]);
    rhat[i] = std::min({wc * (rm_ - x[n + i]), vf * rc, in.u[2 + i]});
    scheck[i] = std::min({vf * x[2 * n + i], vf * rc, in.u[2 + n + i]});
  }
  sigma[n] = in.u[1];
  q[0] = std::min(in.u[0], sigma[0]);
  for (int i = 0; i < n; ++i) {
    q[i + 1] = std::min(delta[i], sigma[i + 1]);
    s[i] = in.beta[i] / (1 - in.beta[i]) * q[i + 1];
  }
  for (int i = 0; i < n; ++i) {
    next[i] = x[i] + c * (q[i] + r[i] - q[i + 1] - s[i]);
    next[n + i] = x[n + i] + c * (rhat[i] - r[i]);
    next[2 * n + i] = x[2 * n + i] + c * (s[i] - scheck[i]);
  }
}

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  const double min_seconds = argc > 1 ? std::atof(argv[1]) : 0.5;
  std::printf("ACTM step throughput (every section with an on- and an off-ramp, n = 3N cells)\n");
  std::printf("%6s %6s | %14s %12s | %12s %8s | %12s %8s | %10s\n", "N", "n", "steps/s",
              "ns/cell-step", "paper ns/c-s", "ratio", "graph ns/c-s", "ratio", "max |diff|");
  for (int sections : {10, 100, 1000}) {
    const rm::Network net = Layout(sections);
    const rm::ActmModel model(net);
    const int n = net.NumStates();
    // 1000 distinct steps of generated inputs (free flow and congestion), cycled.
    rm::ProfileGeneratorSpec spec;
    spec.bottlenecks.push_back({200.0, 700.0, 0.25});
    const int distinct = 1000;
    const rm::InputProfile profile = rm::GenerateInputProfile(
        net, spec, Eigen::VectorXd::Constant(sections, 0.1),
        Eigen::VectorXd::Constant(sections, net.fd.congestion_wave_speed / 2), distinct, 1);
    std::vector<rm::StepInputs> steps(distinct);
    for (int k = 0; k < distinct; ++k) profile.Get(k, &steps[k]);
    const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(n, 0.01);

    // Fast kernel.
    Eigen::VectorXd x = x0, next(n);
    long long done = 0;
    auto start = std::chrono::steady_clock::now();
    double elapsed = 0;
    do {
      for (int k = 0; k < distinct; ++k) {
        model.Step(x, steps[k], next);
        x.swap(next);
      }
      done += distinct;
      elapsed = Seconds(start);
    } while (elapsed < min_seconds);
    const double fast_ns = 1e9 * elapsed / (static_cast<double>(done) * n);
    const double steps_per_second = done / elapsed;

    // Paper transcription.
    Eigen::VectorXd y = x0, ynext(n);
    done = 0;
    start = std::chrono::steady_clock::now();
    do {
      for (int k = 0; k < distinct; ++k) {
        PaperStep(net, y, steps[k], ynext);
        y.swap(ynext);
      }
      done += distinct;
      elapsed = Seconds(start);
    } while (elapsed < min_seconds);
    const double paper_ns = 1e9 * elapsed / (static_cast<double>(done) * n);

    // Agreement of the two over one pass from the same start (beta = 0.1 here).
    x = x0;
    y = x0;
    double diff = 0;
    for (int k = 0; k < distinct; ++k) {
      model.Step(x, steps[k], next);
      PaperStep(net, y, steps[k], ynext);
      x.swap(next);
      y.swap(ynext);
      diff = std::max(diff, (x - y).cwiseAbs().maxCoeff());
    }

    // Generic min graph (one graph per distinct input; built outside the timing).
    const int graph_steps = sections >= 1000 ? 20 : (sections >= 100 ? 200 : distinct);
    std::vector<rm::MinGraph> graphs;
    for (int k = 0; k < graph_steps; ++k) graphs.push_back(model.BuildMinGraph(steps[k]));
    Eigen::VectorXd z = x0;
    done = 0;
    start = std::chrono::steady_clock::now();
    do {
      for (int k = 0; k < graph_steps; ++k) z += graphs[k].EvaluateF(z);
      done += graph_steps;
      elapsed = Seconds(start);
    } while (elapsed < min_seconds);
    const double graph_ns = 1e9 * elapsed / (static_cast<double>(done) * n);

    std::printf("%6d %6d | %14.0f %12.2f | %12.2f %8.1f | %12.1f %8.0f | %10.1e\n", sections, n,
                steps_per_second, fast_ns, paper_ns, paper_ns / fast_ns, graph_ns,
                graph_ns / fast_ns, diff);
  }
  std::printf("ratio = peer time / ActmModel::Step time; target < 20 ns per cell-step.\n");
  return 0;
}
