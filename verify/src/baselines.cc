// Baseline estimators on causal readings (include/rampart/verify/baselines.h,
// docs/verification.md "Baselines").
#include "rampart/verify/baselines.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "rampart/model/random.h"

namespace rampart::verify {
namespace {

void CheckSizes(const model::Network& net, const SensorGeometry& g, const Eigen::Ref<const Eigen::MatrixXd>& y,
                const Eigen::Ref<const Eigen::MatrixXd>& open_loop, const Eigen::Ref<const Eigen::VectorXd>& x0,
                const char* who) {
  const int n = net.NumStates();
  if (y.rows() != static_cast<int>(g.sensor_states.size()) || open_loop.rows() != n || open_loop.cols() != y.cols() ||
      x0.size() != n || (!g.reading_lag_s.empty() && g.reading_lag_s.size() != g.sensor_states.size()))
    throw std::invalid_argument(fmt::format("{}: y {} x {}, open loop {} x {}, x0 {}, {} sensors (n = {})", who,
                                            y.rows(), y.cols(), open_loop.rows(), open_loop.cols(), x0.size(),
                                            g.sensor_states.size(), n));
  for (int s : g.sensor_states)
    if (s < 0 || s >= n) throw std::invalid_argument(fmt::format("{}: sensor state {} out of range", who, s));
}

// Per-lane density of a state (ramps have one lane).
double Lanes(const model::Network& net, int state) { return state < net.num_sections ? net.Lanes(state) : 1.0; }

// The section detectors (sensor index, section), sorted by section.
std::vector<std::pair<int, int>> SectionDetectors(const model::Network& net, const SensorGeometry& g) {
  std::vector<std::pair<int, int>> d;
  for (size_t i = 0; i < g.sensor_states.size(); ++i)
    if (g.sensor_states[i] < net.num_sections) d.push_back({static_cast<int>(i), g.sensor_states[i]});
  std::sort(d.begin(), d.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  return d;
}

// Shared driver of the two held-reading baselines (`name` for size errors): with the
// section detectors `det` (the open loop when there are none), `section_value(det,
// latest_per_lane, i)` gives section i's per-lane density from the latest per-lane reading
// of each sensor.
template <typename SectionRule>
Eigen::MatrixXd HeldReadings(const char* name, const model::Network& net, const SensorGeometry& g,
                             const Eigen::Ref<const Eigen::MatrixXd>& y, const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                             const Eigen::Ref<const Eigen::VectorXd>& x0, const SectionRule& section_value) {
  CheckSizes(net, g, y, open_loop, x0, name);
  const std::vector<std::pair<int, int>> det = SectionDetectors(net, g);
  if (det.empty()) return open_loop;
  const int n = net.NumStates(), p = static_cast<int>(y.rows()), cols = static_cast<int>(y.cols());
  Eigen::VectorXd latest(p);
  for (int i = 0; i < p; ++i) latest[i] = x0[g.sensor_states[i]] / Lanes(net, g.sensor_states[i]);
  std::vector<int> sensor_of_state(n, -1);
  for (int i = 0; i < p; ++i) sensor_of_state[g.sensor_states[i]] = i;
  Eigen::MatrixXd out(n, cols);
  for (int k = 0; k < cols; ++k) {
    if (k == 0) {
      out.col(0) = x0;
    } else {
      for (int i = 0; i < p; ++i)
        if (!std::isnan(y(i, k - 1))) latest[i] = y(i, k - 1) / Lanes(net, g.sensor_states[i]);
      for (int s = 0; s < net.num_sections; ++s) out(s, k) = net.Lanes(s) * section_value(det, latest, s);
      for (int j = net.num_sections; j < n; ++j)
        out(j, k) = sensor_of_state[j] >= 0 ? latest[sensor_of_state[j]] : open_loop(j, k);
    }
  }
  return out;
}

using Detectors = std::vector<std::pair<int, int>>;

// Section s between two detectors: linear interpolation of their latest readings; before
// the first or after the last detector, that detector's.
double InterpolatedSection(const Detectors& det, const Eigen::VectorXd& latest, int s) {
  if (s <= det.front().second) return latest[det.front().first];
  if (s >= det.back().second) return latest[det.back().first];
  size_t d = 1;
  while (det[d].second < s) ++d;
  const auto& lo = det[d - 1];
  const auto& hi = det[d];
  const double w = static_cast<double>(s - lo.second) / (hi.second - lo.second);
  return (1.0 - w) * latest[lo.first] + w * latest[hi.first];
}

// Section s: the latest reading of the nearest detector upstream (the first detector's
// when there is none).
double UpstreamSection(const Detectors& det, const Eigen::VectorXd& latest, int s) {
  int best = det.front().first;
  for (const auto& d : det)
    if (d.second <= s) best = d.first;
  return latest[best];
}

}  // namespace

Eigen::MatrixXd InterpolateDetectors(const model::Network& net, const SensorGeometry& g,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y,
                                     const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                     const Eigen::Ref<const Eigen::VectorXd>& x0) {
  return HeldReadings("InterpolateDetectors", net, g, y, open_loop, x0, InterpolatedSection);
}

Eigen::MatrixXd HoldUpstreamDetector(const model::Network& net, const SensorGeometry& g,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y,
                                     const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                     const Eigen::Ref<const Eigen::VectorXd>& x0) {
  return HeldReadings("HoldUpstreamDetector", net, g, y, open_loop, x0, UpstreamSection);
}

bool AdaptiveSmoothingOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(sigma_m > 0.0) || !(tau_s > 0.0)) return fail("adaptive smoothing: sigma and tau must be > 0");
  if (!(c_free_m_per_s > 0.0) || !(c_cong_m_per_s < 0.0))
    return fail("adaptive smoothing: c_free must be > 0 and c_cong < 0");
  if (!(v_width_m_per_s > 0.0) || !(cutoff > 0.0)) return fail("adaptive smoothing: dV and the cutoff must be > 0");
  return true;
}

Eigen::MatrixXd AdaptiveSmoothing(const model::Network& net, const SensorGeometry& g,
                                  const Eigen::Ref<const Eigen::MatrixXd>& y,
                                  const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                  const Eigen::Ref<const Eigen::VectorXd>& x0, const AdaptiveSmoothingOptions& o) {
  CheckSizes(net, g, y, open_loop, x0, "AdaptiveSmoothing");
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  const double T = net.time_step, l = net.cell_length;
  const auto det = SectionDetectors(net, g);
  // Ramps and the first column as the held-reading rule; sections are overwritten below.
  Eigen::MatrixXd out = HoldUpstreamDetector(net, g, y, open_loop, x0);
  if (det.empty()) return out;
  // Reading columns of each section detector.
  std::vector<std::vector<int>> columns(det.size());
  for (size_t d = 0; d < det.size(); ++d)
    for (int c = 0; c < y.cols(); ++c)
      if (!std::isnan(y(det[d].first, c))) columns[d].push_back(c);
  const model::FundamentalDiagram& fd = net.fd;
  // The diagram's speed q / rho per lane; with a capacity per cell (docs/model.md, "Capacity
  // per cell") section s's trapezoid, min(v_f, C_s / (a rho), w_c (rho_m / rho - 1)).
  auto speed = [&](double rho_per_lane, int s) {
    if (!net.capacities.empty() && rho_per_lane > 0.0)
      return std::max(0.0, std::min({fd.free_flow_speed, net.capacities[s] / (net.Lanes(s) * rho_per_lane),
                                     fd.congestion_wave_speed * (fd.jam_density / rho_per_lane - 1.0)}));
    if (rho_per_lane <= fd.critical_density) return fd.free_flow_speed;
    return std::max(0.0, fd.congestion_wave_speed * (fd.jam_density / rho_per_lane - 1.0));
  };
  const double reach = o.cutoff * o.sigma_m, window = o.cutoff * o.tau_s;
  for (int k = 1; k < y.cols(); ++k) {
    const double t = k * T;
    for (int s = 0; s < net.num_sections; ++s) {
      const double x = (s + 0.5) * l;
      double num[2] = {0, 0}, den[2] = {0, 0};
      for (size_t d = 0; d < det.size(); ++d) {
        const int sensor = det[d].first;
        const double xd = (det[d].second + 0.5) * l, dx = x - xd;
        if (std::fabs(dx) > reach) continue;
        const double lag = g.reading_lag_s.empty() ? 0.0 : g.reading_lag_s[sensor];
        const double lanes = net.Lanes(det[d].second);
        const double space = std::exp(-std::fabs(dx) / o.sigma_m);
        for (int f = 0; f < 2; ++f) {
          const double c = f == 0 ? o.c_free_m_per_s : o.c_cong_m_per_s;
          const double centre = t - dx / c;  // the reading time the kernel peaks at
          // Readings with |t_j - centre| <= window, t_j = column T - lag, column <= k - 1.
          const double lo_t = centre - window + lag, hi_t = centre + window + lag;
          const auto& cs = columns[d];
          auto it = std::lower_bound(cs.begin(), cs.end(), static_cast<int>(std::ceil(lo_t / T - 1e-9)));
          for (; it != cs.end() && *it <= k - 1 && *it * T <= hi_t + 1e-9; ++it) {
            const double tj = *it * T - lag;
            const double w = space * std::exp(-std::fabs(tj - centre) / o.tau_s);
            num[f] += w * y(sensor, *it) / lanes;
            den[f] += w;
          }
        }
      }
      const double fallback = open_loop(s, k) / net.Lanes(s);
      const double z_free = den[0] > 1e-12 ? num[0] / den[0] : (den[1] > 1e-12 ? num[1] / den[1] : fallback);
      const double z_cong = den[1] > 1e-12 ? num[1] / den[1] : z_free;
      const double v = std::min(speed(z_free, s), speed(z_cong, s));
      const double w = 0.5 * (1.0 + std::tanh((o.v_crossover_m_per_s - v) / o.v_width_m_per_s));
      out(s, k) = net.Lanes(s) * (w * z_cong + (1.0 - w) * z_free);
    }
  }
  return out;
}

bool EnsembleKalmanOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (ensemble_size < 2) return fail(fmt::format("EnKF ensemble size must be >= 2, got {}", ensemble_size));
  if (!(inflation >= 1.0) || !std::isfinite(inflation))
    return fail(fmt::format("EnKF inflation must be >= 1, got {}", inflation));
  if (!(process_noise_variance >= 0.0) || !(measurement_noise_variance > 0.0) || !(initial_spread_variance >= 0.0) ||
      !std::isfinite(process_noise_variance) || !std::isfinite(measurement_noise_variance) ||
      !std::isfinite(initial_spread_variance))
    return fail("EnKF variances must be finite, Q >= 0, R > 0, initial spread >= 0");
  return true;
}

EnsembleKalmanRun RunEnsembleKalman(const model::ActmModel& model, const EnsembleKalmanOptions& o,
                                    const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                                    const Eigen::Ref<const Eigen::MatrixXd>& y,
                                    const Eigen::Ref<const Eigen::VectorXd>& x0) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size()), K = static_cast<int>(y.cols()) - 1;
  const int N = o.ensemble_size;
  if (y.rows() != p || x0.size() != n || inputs.NumSteps() < K)
    throw std::invalid_argument(fmt::format("RunEnsembleKalman: y {} x {}, x0 {}, {} input steps (n = {}, p = {})",
                                            y.rows(), y.cols(), x0.size(), inputs.NumSteps(), n, p));
  const Eigen::VectorXd jam = model.network().JamDensities();
  model::Random random(o.seed);
  const double q = std::sqrt(o.process_noise_variance), r = std::sqrt(o.measurement_noise_variance);
  Eigen::MatrixXd X(n, N), anomalies(n, N), hx, ha, gain, innovations;
  for (int e = 0; e < N; ++e)
    for (int j = 0; j < n; ++j)
      X(j, e) = std::clamp(x0[j] + std::sqrt(o.initial_spread_variance) * random.Normal(), 0.0, jam[j]);
  EnsembleKalmanRun run;
  run.estimates.resize(n, K + 1);
  run.estimates.col(0) = x0;
  model::StepInputs step;
  Eigen::VectorXd next(n), mean(n);
  std::vector<int> rows;
  Eigen::LLT<Eigen::MatrixXd> llt;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < K; ++k) {
    rows.clear();
    for (int i = 0; i < p; ++i)
      if (!std::isnan(y(i, k))) rows.push_back(i);
    if (!rows.empty()) {
      ++run.analyses;
      const int s = static_cast<int>(rows.size());
      mean = X.rowwise().mean();
      anomalies = o.inflation * (X.colwise() - mean);
      X = anomalies.colwise() + mean;
      hx.resize(s, N);
      ha.resize(s, N);
      innovations.resize(s, N);
      for (int a = 0; a < s; ++a) {
        hx.row(a) = X.row(sensor_states[rows[a]]);
        ha.row(a) = anomalies.row(sensor_states[rows[a]]);
        for (int e = 0; e < N; ++e) innovations(a, e) = y(rows[a], k) + r * random.Normal() - hx(a, e);
      }
      Eigen::MatrixXd D = ha * ha.transpose();
      D.diagonal().array() += (N - 1) * o.measurement_noise_variance;
      llt.compute(D);
      gain = anomalies * ha.transpose();  // n x s; times D^-1 below
      X.noalias() += gain * llt.solve(innovations);
      for (int e = 0; e < N; ++e) X.col(e) = X.col(e).cwiseMax(0.0).cwiseMin(jam);
    }
    inputs.Get(k, &step);
    for (int e = 0; e < N; ++e) {
      model.Step(X.col(e), step, next);
      for (int j = 0; j < n; ++j) X(j, e) = std::clamp(next[j] + q * random.Normal(), 0.0, jam[j]);
    }
    run.estimates.col(k + 1) = X.rowwise().mean();
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

}  // namespace rampart::verify
