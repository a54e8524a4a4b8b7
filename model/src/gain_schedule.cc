// A gain scheduled on the estimate's regime: the lifted steady-state Kalman gain, the
// run-time selection and the file's `schedule` object (include/rampart/model/gain_schedule.h).
#include "rampart/model/gain_schedule.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "gain_schedule_json.h"
#include "rampart/model/input_error.h"

namespace rampart::model {

bool SteadyStateKalmanGain(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::MatrixXd>& C,
                           double q, double r, int H, Eigen::MatrixXd* L) {
  const int n = static_cast<int>(J.rows()), p = static_cast<int>(C.rows());
  if (J.cols() != n || C.cols() != n || H < 1 || !(q > 0.0) || !(r > 0.0)) return false;
  // The lifted pair over one correction interval (docs/decisions.md, "A gain scheduled on
  // the regime"): Phi = J^H, Q_H = q sum_{i < H} J^i J^i'.
  Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(n, n), qh = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < H; ++i) {
    qh.noalias() += q * phi * phi.transpose();
    phi = J * phi;
  }
  const Eigen::MatrixXd R = r * Eigen::MatrixXd::Identity(p, p);
  Eigen::MatrixXd P = qh, gain(n, p), previous = Eigen::MatrixXd::Zero(n, p);
  constexpr int kMaxIterations = 20000;
  constexpr double kRelativeChange = 1e-10;
  for (int it = 0; it < kMaxIterations; ++it) {
    const Eigen::MatrixXd S = C * P * C.transpose() + R;
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::MatrixXd K = llt.solve(C * P).transpose();  // P C' S^-1 (S, P symmetric)
    gain.noalias() = J * K;
    if (!gain.allFinite()) return false;
    const double scale = std::max(gain.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
    if (it > 0 && (gain - previous).cwiseAbs().maxCoeff() <= kRelativeChange * scale) {
      *L = gain;
      return true;
    }
    previous = gain;
    const Eigen::MatrixXd posterior = P - K * C * P;
    P = phi * posterior * phi.transpose() + qh;
    P = 0.5 * (P + P.transpose());
  }
  return false;
}

bool ScheduledClassGain(const GainSchedule& s, const GainSchedule::Class& c, const Eigen::MatrixXd& L0,
                        const Eigen::MatrixXd& C, Eigen::MatrixXd* L) {
  Eigen::MatrixXd kalman;
  if (!SteadyStateKalmanGain(c.jacobian, C, s.process_noise_variance, s.measurement_noise_variance,
                             s.correction_interval_steps, &kalman))
    return false;
  if (s.kalman_rows_margin < 0 || c.congested_sections.empty()) {
    *L = kalman;
    return true;
  }
  *L = L0;
  // The queue's tail: its most upstream congested section and m sections on either side.
  const int tail = c.congested_sections.front();
  const int first = std::max(1, tail - s.kalman_rows_margin);
  const int last = std::min(s.num_sections, tail + s.kalman_rows_margin);
  for (int i = first; i <= last; ++i) L->row(i - 1) = kalman.row(i - 1);
  return true;
}

std::uint64_t ScheduleKey(const std::vector<int>& congested_sections) {
  std::uint64_t key = 0;
  for (int s : congested_sections) key |= std::uint64_t{1} << (s - 1);
  return key;
}

Eigen::VectorXd ScheduleKeyThresholds(const Eigen::VectorXd& upper, const Eigen::VectorXd& jam, double fraction,
                                      int sections) {
  return upper.head(sections) + fraction * (jam.head(sections) - upper.head(sections));
}

int LocalPattern(std::uint64_t key, int section, int radius, int sections) {
  int pattern = 0;
  for (int j = 0; j <= 2 * radius; ++j) {
    const int neighbour = section - radius + j;
    if (neighbour >= 1 && neighbour <= sections && (key >> (neighbour - 1) & 1)) pattern |= 1 << j;
  }
  return pattern;
}

GainSelector::GainSelector(const Eigen::MatrixXd& L0, const Eigen::VectorXd& upper, const GainSchedule& schedule)
    : l0_(L0),
      schedule_(schedule),
      thresholds_(schedule.key_thresholds.size() == schedule.num_sections
                      ? schedule.key_thresholds
                      : Eigen::VectorXd(upper.head(schedule.present() ? schedule.num_sections : 0))) {
  for (const GainSchedule::Class& c : schedule.classes) keys_.push_back(ScheduleKey(c.congested_sections));
  if (schedule.fitted()) {
    const int patterns = 1 << (2 * schedule.neighbourhood_radius + 1);
    row_index_.assign(static_cast<size_t>(schedule.num_sections) * patterns, -1);
    for (size_t r = 0; r < schedule.row_gains.size(); ++r) {
      const GainSchedule::RowGain& g = schedule.row_gains[r];
      if (g.section < 1 || g.section > schedule.num_sections || g.pattern < 1 || g.pattern >= patterns ||
          g.l.size() != L0.cols())
        throw std::invalid_argument("GainSelector: a row gain outside the schedule's sections or patterns");
      row_index_[static_cast<size_t>(g.section - 1) * patterns + g.pattern] = static_cast<int>(r);
    }
  }
}

const Eigen::MatrixXd& GainSelector::Select(const Eigen::Ref<const Eigen::VectorXd>& xhat, Eigen::MatrixXd* workspace,
                                            int* chosen) const {
  std::uint64_t key = 0;
  for (int i = 0; i < thresholds_.size(); ++i)
    if (xhat[i] > thresholds_[i]) key |= std::uint64_t{1} << i;
  if (!row_index_.empty()) {
    // The fitted form: each section's row from its local pattern (pattern 0: L0's row).
    if (workspace == nullptr) throw std::invalid_argument("GainSelector::Select: the fitted form needs a workspace");
    int used = 0;
    if (key != 0) {
      const int radius = schedule_.neighbourhood_radius, patterns = 1 << (2 * radius + 1);
      for (int i = 1; i <= schedule_.num_sections; ++i) {
        const int pattern = LocalPattern(key, i, radius, schedule_.num_sections);
        const int r = pattern == 0 ? -1 : row_index_[static_cast<size_t>(i - 1) * patterns + pattern];
        if (r < 0) continue;
        if (used++ == 0) *workspace = l0_;
        workspace->row(i - 1) = schedule_.row_gains[r].l;
      }
    }
    if (chosen) *chosen = used - 1;
    return used > 0 ? *workspace : l0_;
  }
  int best = -1, best_distance = 65;
  if (key != 0) {
    for (int c = 0; c < static_cast<int>(keys_.size()); ++c) {
      const int d = std::popcount(key ^ keys_[c]);
      if (d < best_distance) {
        best_distance = d;
        best = c;
        if (d == 0) break;
      }
    }
  }
  if (chosen) *chosen = best;
  return best < 0 ? l0_ : schedule_.classes[best].L;
}

namespace {

using nlohmann::json;

const json& Field(const std::string& path, const json& object, const std::string& prefix, const std::string& name) {
  if (!object.contains(name)) throw InputError(path, prefix + name, "a value", "nothing (field missing)");
  return object.at(name);
}

double PositiveNumber(const std::string& path, const json& object, const std::string& prefix, const std::string& name) {
  const json& v = Field(path, object, prefix, name);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || !(v.get<double>() > 0.0))
    throw InputError(path, prefix + name, "a finite number > 0", v.dump().substr(0, 40));
  return v.get<double>();
}


// The fitted form's fields (`row_gains`; model/gain_schedule.h), after the common ones.
GainSchedule ParseFittedRows(const std::string& path, const json& v, int p, GainSchedule s) {
  const std::string f = "schedule.";
  if (v.contains("classes"))
    throw InputError(path, f + "classes", "no classes beside row_gains (one form per schedule)", "classes");
  const json& radius = Field(path, v, f, "neighbourhood_radius");
  if (!radius.is_number_integer() || radius.get<long long>() < 0 || radius.get<long long>() > 2)
    throw InputError(path, f + "neighbourhood_radius", "an integer in 0..2", radius.dump().substr(0, 40));
  s.neighbourhood_radius = radius.get<int>();
  if (v.contains("regularisation")) {
    const json& x = v["regularisation"];
    if (!x.is_number() || !std::isfinite(x.get<double>()) || x.get<double>() < 0.0)
      throw InputError(path, f + "regularisation", "a finite number >= 0", x.dump().substr(0, 40));
    s.regularisation = x.get<double>();
  }
  if (v.contains("fit_iterations")) {
    const json& x = v["fit_iterations"];
    if (!x.is_number_integer() || x.get<long long>() < 0 || x.get<long long>() > 1000)
      throw InputError(path, f + "fit_iterations", "an integer in 0..1000", x.dump().substr(0, 40));
    s.fit_iterations = x.get<int>();
  }
  const int patterns = 1 << (2 * s.neighbourhood_radius + 1);
  const json& rows = v["row_gains"];
  if (!rows.is_array() || rows.empty())
    throw InputError(path, f + "row_gains", "a nonempty array of fitted rows", rows.dump().substr(0, 40));
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::string prefix = fmt::format("{}row_gains[{}].", f, r + 1);
    const json& jr = rows[r];
    if (!jr.is_object()) throw InputError(path, prefix, "an object", jr.dump().substr(0, 40));
    GainSchedule::RowGain g;
    const json& section = Field(path, jr, prefix, "section");
    if (!section.is_number_integer() || section.get<long long>() < 1 || section.get<long long>() > s.num_sections)
      throw InputError(path, prefix + "section", fmt::format("a section number in 1..{}", s.num_sections),
                       section.dump().substr(0, 40));
    g.section = section.get<int>();
    const json& pattern = Field(path, jr, prefix, "pattern");
    if (!pattern.is_number_integer() || pattern.get<long long>() < 1 || pattern.get<long long>() >= patterns)
      throw InputError(path, prefix + "pattern",
                       fmt::format("an integer in 1..{} (pattern 0, free flow, is L0's)", patterns - 1),
                       pattern.dump().substr(0, 40));
    g.pattern = pattern.get<int>();
    if (r > 0) {
      const GainSchedule::RowGain& before = s.row_gains.back();
      if (g.section < before.section || (g.section == before.section && g.pattern <= before.pattern))
        throw InputError(path, prefix + "pattern", "(section, pattern) increasing, after the previous row's",
                         fmt::format("section {}, pattern {}", g.section, g.pattern));
    }
    if (jr.contains("training_steps")) {
      if (!jr["training_steps"].is_number_integer() || jr["training_steps"].get<long long>() < 0)
        throw InputError(path, prefix + "training_steps", "an integer >= 0", jr["training_steps"].dump().substr(0, 40));
      g.training_steps = jr["training_steps"].get<std::int64_t>();
    }
    const json& l = Field(path, jr, prefix, "l");
    if (!l.is_array() || static_cast<int>(l.size()) != p)
      throw InputError(path, prefix + "l", fmt::format("{} numbers (one per sensor)", p), l.dump().substr(0, 40));
    g.l.resize(p);
    for (int j = 0; j < p; ++j) {
      if (!l[j].is_number() || !std::isfinite(l[j].get<double>()))
        throw InputError(path, fmt::format("{}l[{}]", prefix, j + 1), "a finite number", l[j].dump().substr(0, 40));
      g.l[j] = l[j].get<double>();
    }
    s.row_gains.push_back(std::move(g));
  }
  return s;
}


}  // namespace

json GainMatrixToJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

namespace {

// The fields both forms share.
void CommonScheduleJson(const GainSchedule& s, json* j) {
  (*j)["procedure"] = s.procedure;
  (*j)["num_sections"] = s.num_sections;
  (*j)["key_threshold_fraction"] = s.key_threshold_fraction;
  if (s.key_thresholds.size() > 0)
    (*j)["key_thresholds_veh_per_m"] =
        std::vector<double>(s.key_thresholds.data(), s.key_thresholds.data() + s.key_thresholds.size());
  (*j)["training_runs"] = s.training_runs;
}

json FittedScheduleToJson(const GainSchedule& s) {
  json j;
  j["rule"] =
      "row i of L is L0's (the certified L) unless the file has a row gain for section i and its local pattern (bit "
      "j: section i - r + j of the estimate above its key threshold, r the neighbourhood radius); pattern 0 is always "
      "L0's (docs/file-formats.md, \"gain file\", schedule)";
  CommonScheduleJson(s, &j);
  j["neighbourhood_radius"] = s.neighbourhood_radius;
  j["regularisation"] = s.regularisation;
  j["fit_iterations"] = s.fit_iterations;
  json rows = json::array();
  for (const GainSchedule::RowGain& g : s.row_gains)
    rows.push_back({{"section", g.section},
                    {"pattern", g.pattern},
                    {"training_steps", g.training_steps},
                    {"l", std::vector<double>(g.l.data(), g.l.data() + g.l.size())}});
  j["row_gains"] = rows;
  return j;
}

}  // namespace

json GainScheduleToJson(const GainSchedule& s) {
  if (s.fitted()) return FittedScheduleToJson(s);
  json j;
  j["rule"] =
      "L0 (the certified L) when no section of the estimate is above the region's upper bound; else the gain of "
      "the class nearest to the estimate's congested sections in Hamming distance (ties: the first); L0 when "
      "there is none (docs/file-formats.md, \"gain file\", schedule)";
  CommonScheduleJson(s, &j);
  j["process_noise_variance"] = s.process_noise_variance;
  j["measurement_noise_variance"] = s.measurement_noise_variance;
  j["correction_interval_steps"] = s.correction_interval_steps;
  j["kalman_rows_margin"] = s.kalman_rows_margin;
  json classes = json::array();
  for (const GainSchedule::Class& c : s.classes)
    classes.push_back({{"congested_sections", c.congested_sections},
                       {"training_steps", c.training_steps},
                       {"jacobian", GainMatrixToJson(c.jacobian)},
                       {"L", GainMatrixToJson(c.L)}});
  j["classes"] = classes;
  return j;
}

void AddGainScheduleMat(const GainSchedule& s, Mat5Writer* w) {
  if (s.fitted()) {
    const int m = static_cast<int>(s.row_gains.size()), p = static_cast<int>(s.row_gains.front().l.size());
    Eigen::MatrixXd keys(m, 2), rows(m, p);
    for (int r = 0; r < m; ++r) {
      keys(r, 0) = s.row_gains[r].section;
      keys(r, 1) = s.row_gains[r].pattern;
      rows.row(r) = s.row_gains[r].l;
    }
    w->AddMatrix("schedule_row_keys", keys);
    w->AddMatrix("schedule_row_gains", rows);
    w->AddScalar("schedule_neighbourhood_radius", s.neighbourhood_radius);
    if (s.key_thresholds.size() > 0) w->AddMatrix("schedule_key_thresholds", s.key_thresholds);
    return;
  }
  const int m = static_cast<int>(s.classes.size());
  const int n = static_cast<int>(s.classes.front().L.rows()), p = static_cast<int>(s.classes.front().L.cols());
  Eigen::MatrixXd congested = Eigen::MatrixXd::Zero(m, s.num_sections), gains(n, p * m);
  for (int c = 0; c < m; ++c) {
    for (int i : s.classes[c].congested_sections) congested(c, i - 1) = 1.0;
    gains.middleCols(c * p, p) = s.classes[c].L;
  }
  w->AddMatrix("schedule_congested", congested);
  w->AddMatrix("schedule_L", gains);
  w->AddScalar("schedule_q", s.process_noise_variance);
  w->AddScalar("schedule_r", s.measurement_noise_variance);
  w->AddScalar("schedule_interval_steps", s.correction_interval_steps);
  w->AddScalar("schedule_kalman_rows_margin", s.kalman_rows_margin);
  if (s.key_thresholds.size() > 0) w->AddMatrix("schedule_key_thresholds", s.key_thresholds);
}

GainSchedule ParseGainSchedule(const std::string& path, const json& v, int n, int p) {
  if (!v.is_object()) throw InputError(path, "schedule", "an object", v.dump().substr(0, 40));
  const std::string f = "schedule.";
  GainSchedule s;
  const json& sections = Field(path, v, f, "num_sections");
  if (!sections.is_number_integer() || sections.get<long long>() < 1 || sections.get<long long>() > std::min(n, 64))
    throw InputError(path, f + "num_sections", fmt::format("an integer in 1..{} (the sections, at most 64)", std::min(n, 64)),
                     sections.dump().substr(0, 40));
  s.num_sections = sections.get<int>();
  if (v.contains("procedure")) {
    if (!v["procedure"].is_string()) throw InputError(path, f + "procedure", "a string", v["procedure"].dump().substr(0, 40));
    s.procedure = v["procedure"].get<std::string>();
  }
  if (v.contains("training_runs")) {
    const json& t = v["training_runs"];
    if (!t.is_array()) throw InputError(path, f + "training_runs", "an array of strings", t.dump().substr(0, 40));
    for (size_t i = 0; i < t.size(); ++i) {
      if (!t[i].is_string())
        throw InputError(path, fmt::format("{}training_runs[{}]", f, i + 1), "a string", t[i].dump().substr(0, 40));
      s.training_runs.push_back(t[i].get<std::string>());
    }
  }
  if (v.contains("key_threshold_fraction")) {
    const json& x = v["key_threshold_fraction"];
    if (!x.is_number() || !(x.get<double>() >= 0.0 && x.get<double>() < 1.0))
      throw InputError(path, f + "key_threshold_fraction", "a number in [0, 1)", x.dump().substr(0, 40));
    s.key_threshold_fraction = x.get<double>();
  }
  if (v.contains("key_thresholds_veh_per_m")) {
    const json& t = v["key_thresholds_veh_per_m"];
    if (!t.is_array() || static_cast<int>(t.size()) != s.num_sections)
      throw InputError(path, f + "key_thresholds_veh_per_m", fmt::format("{} numbers (one per section)", s.num_sections),
                       t.dump().substr(0, 40));
    s.key_thresholds.resize(s.num_sections);
    for (int i = 0; i < s.num_sections; ++i) {
      if (!t[i].is_number() || !std::isfinite(t[i].get<double>()))
        throw InputError(path, fmt::format("{}key_thresholds_veh_per_m[{}]", f, i + 1), "a finite number",
                         t[i].dump().substr(0, 40));
      s.key_thresholds[i] = t[i].get<double>();
    }
  }
  if (v.contains("row_gains")) return ParseFittedRows(path, v, p, std::move(s));
  s.process_noise_variance = PositiveNumber(path, v, f, "process_noise_variance");
  s.measurement_noise_variance = PositiveNumber(path, v, f, "measurement_noise_variance");
  const json& h = Field(path, v, f, "correction_interval_steps");
  if (!h.is_number_integer() || h.get<long long>() < 1 || h.get<long long>() > 100000)
    throw InputError(path, f + "correction_interval_steps", "an integer in 1..100000", h.dump().substr(0, 40));
  s.correction_interval_steps = h.get<int>();
  if (v.contains("kalman_rows_margin")) {
    const json& m = v["kalman_rows_margin"];
    if (!m.is_number_integer() || m.get<long long>() < -1 || m.get<long long>() > 64)
      throw InputError(path, f + "kalman_rows_margin", "an integer in -1..64 (-1: every row)", m.dump().substr(0, 40));
    s.kalman_rows_margin = m.get<int>();
  }
  const json& classes = Field(path, v, f, "classes");
  if (!classes.is_array() || classes.empty())
    throw InputError(path, f + "classes", "a nonempty array of regime classes", classes.dump().substr(0, 40));
  std::set<std::uint64_t> keys;
  for (size_t c = 0; c < classes.size(); ++c) {
    const std::string prefix = fmt::format("{}classes[{}].", f, c + 1);
    const json& jc = classes[c];
    if (!jc.is_object()) throw InputError(path, prefix, "an object", jc.dump().substr(0, 40));
    GainSchedule::Class k;
    const json& cs = Field(path, jc, prefix, "congested_sections");
    if (!cs.is_array() || cs.empty())
      throw InputError(path, prefix + "congested_sections", "a nonempty array of section numbers", cs.dump().substr(0, 40));
    for (size_t i = 0; i < cs.size(); ++i) {
      if (!cs[i].is_number_integer() || cs[i].get<long long>() < 1 || cs[i].get<long long>() > s.num_sections ||
          (i > 0 && cs[i].get<long long>() <= cs[i - 1].get<long long>()))
        throw InputError(path, fmt::format("{}congested_sections[{}]", prefix, i + 1),
                         fmt::format("increasing section numbers in 1..{}", s.num_sections), cs[i].dump().substr(0, 40));
      k.congested_sections.push_back(cs[i].get<int>());
    }
    if (!keys.insert(ScheduleKey(k.congested_sections)).second)
      throw InputError(path, prefix + "congested_sections", "a class no earlier class has", cs.dump().substr(0, 40));
    if (jc.contains("training_steps")) {
      if (!jc["training_steps"].is_number_integer() || jc["training_steps"].get<long long>() < 0)
        throw InputError(path, prefix + "training_steps", "an integer >= 0", jc["training_steps"].dump().substr(0, 40));
      k.training_steps = jc["training_steps"].get<std::int64_t>();
    }
    k.jacobian = GainMatrixFromJson(path, Field(path, jc, prefix, "jacobian"), prefix + "jacobian", n, n);
    k.L = GainMatrixFromJson(path, Field(path, jc, prefix, "L"), prefix + "L", n, p);
    s.classes.push_back(std::move(k));
  }
  return s;
}

}  // namespace rampart::model
