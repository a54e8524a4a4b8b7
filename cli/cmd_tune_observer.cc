// `rampart tune-observer`: the observer's design knobs tuned on training data, as the UKF's
// Q and R are (docs/decisions.md, "Tuning the observer on training runs"). Every candidate of
// a small grid (weighted by the training run with a horizon H, or unweighted; a decay rate
// alpha) is a certified design; each is scored by the paper's RMSE of its observer on every
// training run, and the rule of verify/observer_tuning.h picks one. The gain file written
// is that candidate's, with a "tuning" record of the runs, the grid and every score.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "design_cli.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/fitted_gain_design.h"
#include "rampart/verify/gain_schedule_design.h"
#include "rampart/verify/observer_tuning.h"

namespace rampart::cli {
namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

struct TuneObserverOptions {
  DesignCliOptions design;  ///< the base design every candidate shares (formulation, region, A, ...)
  std::vector<std::string> weights = {"1x", "2x", "0.5x", "none"};
  // The paper's decay rate first, then double and half of it (docs/decisions.md, "Tuning the
  // observer on training runs": the half was added for the SUMO corridor, whose training runs
  // prefer slower decay).
  std::vector<double> alphas = {0.05, 0.1, 0.025};
  std::vector<std::string> training_seeds;  ///< simulated runs of the scenario's protocol
  std::vector<std::string> training_dirs;   ///< training runs on disk
  std::vector<double> training_periods;     ///< their sensor periods [s]
  int base_horizon = 0;                     ///< steps; 0: the longest sensor period
  double time_limit = 0.0;                  ///< seconds; 0: none
  std::string candidates_dir;               ///< every certified candidate's gain file
  /// --schedule: the selected design with a gain scheduled on the regime, one candidate per
  /// (q, r) of the grid, chosen by the same rule against the design without a schedule.
  bool schedule = false;
  /// The Kalman gain depends on q / r only: one q and three r are three ratios.
  std::vector<double> schedule_q = {1e-7};
  std::vector<double> schedule_r = {1e-6, 1e-5, 1e-4};
  std::vector<int> schedule_margins = {-1, 0, 1, 2, 3};
  std::vector<double> schedule_thresholds = {0.0, 0.05, 0.1, 0.25};
  int schedule_min_steps = 0;
  /// --fitted (the default; --no-fitted, or --schedule, leaves it out): the selected design
  /// with gain rows fitted to the training runs, one candidate per (lambda, radius), scored
  /// on each run by a fit on the other runs.
  bool fitted = true;
  bool fitted_given = false;  ///< --fitted or --no-fitted on the command line
  // The strongest regularisation first (nearest L0): preferred within the spread.
  std::vector<double> fitted_lambdas = {10, 3, 1, 0.3, 0.1, 0.03, 0.01};
  std::vector<int> fitted_radii = {1};
  double fitted_threshold = 0.0;
  int fitted_min_steps = 10;
  int fitted_iterations = 3;
};

/// One cell of the grid.
struct Candidate {
  std::string weights;  ///< the token: "none", "Fx" or a number of steps
  int horizon = 0;      ///< H [steps]; 0: unweighted
  double alpha = 0.0;
  std::string label;
  std::string status = "not run (time limit)";
  double mu = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0.0;
  std::optional<design::GainFile> gains;
  std::vector<double> rmse;  ///< per training run
};

bool IsFraction(const std::string& token, double* factor) {
  if (token.size() < 2 || token.back() != 'x') return false;
  try {
    size_t used = 0;
    *factor = std::stod(token.substr(0, token.size() - 1), &used);
    return used == token.size() - 1 && std::isfinite(*factor) && *factor > 0.0;
  } catch (const std::exception&) {
    return false;
  }
}

bool IsSteps(const std::string& token, int* steps) {
  if (token.empty() || token.find_first_not_of("0123456789") != std::string::npos || token.size() > 7) return false;
  *steps = std::stoi(token);
  return *steps > 0;
}

class TuneObserverRun {
 public:
  explicit TuneObserverRun(const TuneObserverOptions& o) : o_(o), start_(Clock::now()) {}
  int Run() {
    CheckOptions();
    context_ = std::make_unique<design::DesignContext>(LoadContext(o_.design.scenario));
    CheckTraining();
    BuildGrid();
    LoadTraining();
    DesignAndScore();
    return Select();
  }

 private:
  // Stage 1: options that need no scenario; the output path before any work.
  void CheckOptions() {
    if (o_.design.out.empty()) throw InputError("--out", "", "the gain file to write", "none");
    io::CheckOutputFile(o_.design.out, "--out");
    if (!o_.candidates_dir.empty()) io::CheckOutputDirectory(o_.candidates_dir, "--candidates");
    if (o_.weights.empty()) throw InputError("--weights", "", "at least one of none, Fx or a horizon in steps", "an empty grid");
    if (o_.alphas.empty()) throw InputError("--alphas", "", "at least one decay rate in (0, 1)", "an empty grid");
    for (double a : o_.alphas)
      if (!(a > 0.0 && a < 1.0)) throw InputError("--alphas", "", "decay rates in (0, 1)", fmt::format("{}", a));
    if (o_.training_seeds.empty() == o_.training_dirs.empty())
      throw InputError("--training-seeds", "", "either --training-seeds (simulated runs of the scenario's protocol) or "
                       "--training DIR (runs on disk), not both", o_.training_seeds.empty() ? "neither" : "both");
    if (!o_.training_periods.empty() && o_.training_dirs.empty())
      throw InputError("--training-periods", "", "only with --training DIR (the protocol has its own periods)", "");
    for (double p : o_.training_periods)
      if (!std::isfinite(p)) throw InputError("--training-periods", "", "finite periods [s]", fmt::format("{}", p));
    if (o_.schedule) {
      if (o_.design.formulation == "switched")
        throw InputError("--schedule", "", "a multiplier or derived design (a switched file has no schedule)", "switched");
      for (const auto* grid : {&o_.schedule_q, &o_.schedule_r}) {
        const char* name = grid == &o_.schedule_q ? "--schedule-q" : "--schedule-r";
        if (grid->empty()) throw InputError(name, "", "at least one variance > 0", "an empty grid");
        for (double v : *grid)
          if (!(v > 0.0) || !std::isfinite(v)) throw InputError(name, "", "finite variances > 0", fmt::format("{}", v));
      }
    }
    if (o_.schedule && o_.fitted && o_.fitted_given)
      throw InputError("--fitted", "", "either --schedule or --fitted (one schedule per file)", "both");
    if (Fitted()) {
      if (o_.design.formulation == "switched")
        throw InputError("--fitted", "", "a multiplier or derived design (a switched file has no schedule)", "switched");
      if (o_.fitted_lambdas.empty()) throw InputError("--fitted-lambdas", "", "at least one lambda > 0", "an empty grid");
      for (double v : o_.fitted_lambdas)
        if (!(v > 0.0) || !std::isfinite(v))
          throw InputError("--fitted-lambdas", "", "finite numbers > 0", fmt::format("{}", v));
      if (o_.fitted_radii.empty()) throw InputError("--fitted-radii", "", "at least one radius in 0..2", "an empty grid");
    }
  }

  // --fitted by default; an explicit --schedule replaces it unless --fitted is given too (refused above).
  bool Fitted() const { return o_.fitted && !(o_.schedule && !o_.fitted_given); }

  // Stage 2: the training runs against the scenario: a protocol, seeds other than the test seed.
  void CheckTraining() {
    const model::Scenario& s = context_->scenario;
    std::set<std::string> seen;
    for (const std::string& token : o_.training_seeds) {
      if (token.empty() || token.find_first_not_of("0123456789") != std::string::npos || token.size() > 19)
        throw InputError("--training-seeds", "", "seeds (non-negative integers)", token);
      if (!seen.insert(token).second) throw InputError("--training-seeds", "", "distinct seeds", token + " twice");
      const std::uint64_t seed = std::stoull(token);
      if (seed == s.seed)
        throw InputError("--training-seeds", "",
                         fmt::format("seeds other than the scenario's test seed {} (training and test runs differ)", s.seed),
                         token);
      seeds_.push_back(seed);
    }
    if (!seeds_.empty() && !s.estimation.present)
      throw InputError(s.source.empty() ? "--scenario" : s.source, "estimation",
                       "an estimation section (--training-seeds simulate its protocol)", "none");
    CheckTrainingDirectories(o_.training_dirs, "--training");
  }

  // Stage 3: the grid, weights-major in the order given (the preference order of the rule).
  void BuildGrid() {
    const model::Scenario& s = context_->scenario;
    int longest = o_.base_horizon;
    if (longest == 0 && !seeds_.empty()) longest = model::ProtocolWeightsHorizon(s);
    if (longest == 0) {
      std::vector<double> periods = o_.training_periods;
      longest = 1;
      for (double p : periods) longest = std::max(longest, static_cast<int>(std::lround(p / s.network.time_step)));
    }
    base_horizon_ = longest;
    std::set<std::string> seen;
    for (const std::string& w : o_.weights) {
      int horizon = 0;
      double factor = 0.0;
      if (w == "none") {
        horizon = 0;
      } else if (IsFraction(w, &factor)) {
        horizon = std::max(1, static_cast<int>(std::lround(factor * longest)));
      } else if (!IsSteps(w, &horizon)) {
        throw InputError("--weights", "", "none, Fx (F times the longest sensor period) or a horizon in steps", w);
      }
      for (double a : o_.alphas) {
        Candidate c;
        c.weights = w;
        c.horizon = horizon;
        c.alpha = a;
        c.label = horizon == 0 ? fmt::format("unweighted, alpha {}", a)
                               : fmt::format("weighted H = {} ({}), alpha {}", horizon, w, a);
        // Two tokens may give one horizon (0.5x and 1x of a one-step period): the first is kept.
        if (!seen.insert(fmt::format("{}/{}", horizon, a)).second) {
          std::cerr << fmt::format("tune-observer: '{}' is the same design as an earlier candidate: left out\n", c.label);
          continue;
        }
        grid_.push_back(std::move(c));
      }
    }
  }

  // Stage 4: every training run, simulated or read once.
  void LoadTraining() {
    const model::Scenario& s = context_->scenario;
    const model::Network& net = s.network;
    for (std::uint64_t seed : seeds_) {
      std::cerr << fmt::format("tune-observer: simulating the protocol's run with seed {}\n", seed);
      model::ProtocolRun run = model::SimulateProtocol(s, seed);
      verify::TrainingRun t{fmt::format("seed {}", seed), run.estimator_inputs, run.readings, run.truth.states,
                            0.5 * net.CriticalDensities(), verify::GeometryOf(s, run.schedule, false)};
      runs_.push_back(std::move(t));
    }
    for (const std::string& d : o_.training_dirs) {
      std::cerr << fmt::format("tune-observer: reading the training run {}\n", d);
      // x0 = 0: rampart estimate's default initial estimate.
      runs_.push_back(LoadTrainingRun(d, s, o_.training_periods, "--training-periods", "--training",
                                      Eigen::VectorXd::Zero(net.NumStates())));
    }
  }

  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  // Stage 5: design each candidate (certified or not), score the certified ones.
  void DesignAndScore() {
    const model::ActmModel model(context_->scenario.network);
    verify::EstimationStudyOptions eo;
    eo.estimators = {"observer"};
    for (size_t i = 0; i < grid_.size(); ++i) {
      Candidate& c = grid_[i];
      if (o_.time_limit > 0.0 && Elapsed() >= o_.time_limit) {
        stopped_ = true;
        break;
      }
      std::cerr << fmt::format("tune-observer: candidate {}/{}: {}: designing\n", i + 1, grid_.size(), c.label);
      DesignCliOptions d = o_.design;
      d.alpha = c.alpha;
      if (c.horizon > 0) {
        d.weights_from = seeds_.empty() ? o_.training_dirs.front() : "protocol";
        d.weights_horizon = c.horizon;
        d.weights_periods = o_.training_periods;
      }
      design::DesignRequest r = MakeRequest(d, *context_);
      r.progress = nullptr;
      if (o_.time_limit > 0.0) r.time_limit_seconds = std::max(1.0, o_.time_limit - Elapsed());
      const auto t0 = Clock::now();
      const design::DesignOutcome out = design::RunDesign(*context_, r);
      c.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      if (!out.summary.is_certified()) {
        c.status = out.summary.status == design::DesignStatus::kSolverFailed ? "failed" : "refuted";
        std::cerr << fmt::format("tune-observer:   {} ({:.1f} s): {}\n", c.status, c.seconds, out.summary.message);
        continue;
      }
      c.status = "certified";
      c.mu = out.gains.mu;
      c.gains = out.gains;
      for (const verify::TrainingRun& t : runs_) {
        const auto results = verify::RunEstimators(model, t.geometry, t.Data(), &*c.gains, eo, nullptr, nullptr);
        c.rmse.push_back(results.front().metrics.rmse);
      }
      std::string scores;
      for (double x : c.rmse) scores += fmt::format(" {:.4f}", x);
      std::cerr << fmt::format("tune-observer:   certified, mu = {:.4g} ({:.1f} s); training RMSE{}\n", c.mu,
                               c.seconds, scores);
    }
  }

  Json TrainingJson() const {
    Json t;
    if (!seeds_.empty()) {
      t["source"] = "protocol";
      t["seeds"] = seeds_;
      t["test_seed"] = context_->scenario.seed;
      t["weights_seed"] = context_->scenario.estimation.training_seed;
    } else {
      t["source"] = "directories";
      t["directories"] = o_.training_dirs;
      t["sensor_periods_s"] = o_.training_periods;
      t["weights_directory"] = o_.training_dirs.front();
    }
    t["runs"] = Json::array();
    for (const verify::TrainingRun& r : runs_) t["runs"].push_back(r.name);
    return t;
  }

  Json TuningJson(const verify::ObserverSelection& sel) const {
    Json j;
    j["rule"] = "the least mean paper RMSE over the training runs; a candidate whose mean is within one standard error "
                "of its paired difference to the best is tied with it, and the first tied candidate in grid order is "
                "chosen (docs/decisions.md, \"Tuning the observer on training runs\")";
    j["training"] = TrainingJson();
    j["grid"] = {{"weights", o_.weights}, {"alphas", o_.alphas}, {"base_horizon_steps", base_horizon_}};
    j["candidates"] = Json::array();
    for (size_t i = 0; i < grid_.size(); ++i) {
      const Candidate& c = grid_[i];
      Json jc;
      jc["label"] = c.label;
      jc["weights"] = c.weights;
      jc["weights_horizon_steps"] = c.horizon;
      jc["alpha"] = c.alpha;
      jc["status"] = c.status;
      jc["mu"] = std::isfinite(c.mu) ? Json(c.mu) : Json(nullptr);
      jc["design_seconds"] = c.seconds;
      jc["training_rmse"] = Json::array();
      for (double x : c.rmse) jc["training_rmse"].push_back(std::isfinite(x) ? Json(x) : Json(nullptr));
      jc["mean_rmse"] = sel.eligible[i] ? Json(sel.mean[i]) : Json(nullptr);
      jc["spread"] = sel.eligible[i] ? Json(sel.spread[i]) : Json(nullptr);
      jc["tied_with_best"] = static_cast<bool>(sel.tied[i]);
      j["candidates"].push_back(std::move(jc));
    }
    j["best_mean"] = grid_[sel.best_mean].label;
    j["selected"] = grid_[sel.selected].label;
    j["reason"] = sel.reason;
    j["time_limit_s"] = o_.time_limit;
    j["stopped_by_time_limit"] = stopped_;
    return j;
  }

  std::string Table(const verify::ObserverSelection& sel) const {
    std::string out = fmt::format("{:<40} {:>9} {:>9}", "candidate", "status", "mu");
    for (const verify::TrainingRun& r : runs_) out += fmt::format(" {:>10}", r.name.substr(0, 10));
    out += fmt::format(" {:>10} {:>9}\n", "mean", "spread");
    for (size_t i = 0; i < grid_.size(); ++i) {
      const Candidate& c = grid_[i];
      const char* mark = static_cast<int>(i) == sel.selected ? "* " : sel.tied[i] ? "= " : "  ";
      out += fmt::format("{}{:<38} {:>9} {:>9.4g}", mark, c.label, c.status.substr(0, 9), c.mu);
      for (size_t j = 0; j < runs_.size(); ++j)
        out += j < c.rmse.size() ? fmt::format(" {:>10.4f}", c.rmse[j]) : fmt::format(" {:>10}", "-");
      out += sel.eligible[i] ? fmt::format(" {:>10.4f} {:>9.2g}\n", sel.mean[i], sel.spread[i])
                             : fmt::format(" {:>10} {:>9}\n", "-", "-");
    }
    return out;
  }

  // The rule over a schedule stage's candidates (the first: the design without a
  // schedule), its table (per candidate: classes or rows, the scores, mean and spread), the
  // mean and tie written into `candidates`, the files of --candidates (PREFIX-N.json) kept,
  // and the selected schedule set on `g`.
  verify::ObserverSelection ChooseScheduleCandidate(const std::string& heading, const std::string& prefix,
                                                    const std::vector<std::string>& labels,
                                                    const std::vector<std::vector<double>>& scores,
                                                    const std::vector<model::GainSchedule>& schedules, Json* candidates,
                                                    design::GainFile* g) {
    const verify::ObserverSelection sel = verify::SelectObserverCandidate(scores, labels);
    std::cout << "\n" << heading << ":\n";
    for (size_t i = 0; i < labels.size(); ++i) {
      const char* mark = static_cast<int>(i) == sel.selected ? "* " : sel.tied[i] ? "= " : "  ";
      const size_t size = schedules[i].fitted() ? schedules[i].row_gains.size() : schedules[i].classes.size();
      std::string line = fmt::format("{}{:<52} {:>8}", mark, labels[i], size);
      for (double x : scores[i]) line += fmt::format(" {:>10.4f}", x);
      line += sel.eligible[i] ? fmt::format(" {:>10.4f} {:>9.2g}", sel.mean[i], sel.spread[i]) : std::string(" -");
      std::cout << line << "\n";
      (*candidates)[i]["mean_rmse"] = sel.eligible[i] ? Json(sel.mean[i]) : Json(nullptr);
      (*candidates)[i]["tied_with_best"] = static_cast<bool>(sel.tied[i]);
    }
    std::cout << sel.reason << "\n";
    if (!o_.candidates_dir.empty())
      for (size_t i = 1; i < schedules.size(); ++i)
        if (schedules[i].present()) {
          design::GainFile candidate = *g;
          candidate.schedule = schedules[i];
          schedule_files_.emplace_back(fmt::format("{}-{}.json", prefix, i), std::move(candidate));
        }
    g->schedule = schedules[sel.selected];
    return sel;
  }

  // Stage 7 (--schedule): the selected design with a gain scheduled on the regime
  // (verify/gain_schedule_design.h), one candidate per (q, r), the design without a schedule
  // first (preferred within the spread); every schedule is designed on the training runs.
  Json ChooseSchedule(const Candidate& base, design::GainFile* g) {
    const model::ActmModel model(context_->scenario.network);
    verify::EstimationStudyOptions eo;
    eo.estimators = {"observer"};
    std::vector<std::vector<double>> scores = {base.rmse};
    std::vector<std::string> labels = {"no schedule"};
    std::vector<model::GainSchedule> schedules(1);
    Json candidates = Json::array();
    candidates.push_back({{"label", labels[0]}, {"classes", 0}, {"training_rmse", base.rmse}});
    std::vector<double> ratios;  // the gain depends on q / r only: one candidate per ratio
    for (double q : o_.schedule_q) {
      for (double r : o_.schedule_r) {
       if (std::any_of(ratios.begin(), ratios.end(), [&](double x) { return std::abs(x - q / r) <= 1e-12 * x; })) continue;
       ratios.push_back(q / r);
       for (int margin : o_.schedule_margins) {
        for (double fraction : o_.schedule_thresholds) {
        verify::GainScheduleOptions so;
        so.kalman_rows_margin = margin;
        so.key_threshold_fraction = fraction;
        so.process_noise_variance = q;
        so.measurement_noise_variance = r;
        so.correction_interval_steps = base_horizon_;
        so.min_class_steps = o_.schedule_min_steps;
        std::vector<std::string> notes;
        design::GainFile candidate = *g;
        candidate.schedule = verify::DesignGainSchedule(model, *g, runs_, so, &notes);
        std::vector<double> rmse;
        if (candidate.schedule.present())
          for (const verify::TrainingRun& t : runs_)
            rmse.push_back(
                verify::RunEstimators(model, t.geometry, t.Data(), &candidate, eo, nullptr, nullptr).front().metrics.rmse);
        labels.push_back(fmt::format("schedule q {:.0e}, r {:.0e}, rows {}, key f {:g}", q, r,
                                     margin < 0 ? std::string("all") : fmt::format("tail +- {}", margin), fraction));
        std::string line;
        for (double x : rmse) line += fmt::format(" {:.4f}", x);
        std::cerr << fmt::format("tune-observer: {}: {} classes; training RMSE{}\n", labels.back(),
                                 candidate.schedule.classes.size(), rmse.empty() ? " -" : line);
        candidates.push_back({{"label", labels.back()},
                              {"process_noise_variance", q},
                              {"measurement_noise_variance", r},
                              {"kalman_rows_margin", margin},
                              {"key_threshold_fraction", fraction},
                              {"classes", candidate.schedule.classes.size()},
                              {"notes", notes},
                              {"training_rmse", rmse}});
        scores.push_back(std::move(rmse));
        schedules.push_back(std::move(candidate.schedule));
        }
       }
      }
    }
    const verify::ObserverSelection sel = ChooseScheduleCandidate(
        fmt::format("schedule on the selected design (correction interval H = {} steps)", base_horizon_), "schedule",
        labels, scores, schedules, &candidates, g);
    return {{"rule", "the same rule over the selected design without a schedule (first) and with a schedule per (q, r)"},
            {"correction_interval_steps", base_horizon_},
            {"candidates", candidates},
            {"selected", labels[sel.selected]},
            {"reason", sel.reason}};
  }

  // Stage 7b (--fitted): the selected design with gain rows fitted to the training runs
  // (verify/fitted_gain_design.h), one candidate per (lambda, radius). A fitted candidate's
  // score on run j is that of the rows fitted on the other runs (leave one run out), so a
  // fit is never scored on the run it was fitted to; with one training run it is scored on
  // that run and the record says so. The rows written are fitted on every run.
  Json ChooseFitted(const Candidate& base, design::GainFile* g) {
    const model::ActmModel model(context_->scenario.network);
    verify::EstimationStudyOptions eo;
    eo.estimators = {"observer"};
    const bool held_out = runs_.size() >= 2;
    std::vector<std::vector<double>> scores = {base.rmse};
    std::vector<std::string> labels = {"no schedule"};
    std::vector<model::GainSchedule> schedules(1);
    Json candidates = Json::array();
    candidates.push_back({{"label", labels[0]}, {"rows", 0}, {"training_rmse", base.rmse}});
    auto score = [&](const model::GainSchedule& s, const verify::TrainingRun& t) {
      design::GainFile candidate = *g;
      candidate.schedule = s;
      return verify::RunEstimators(model, t.geometry, t.Data(), &candidate, eo, nullptr, nullptr).front().metrics.rmse;
    };
    for (int radius : o_.fitted_radii) {
      for (double lambda : o_.fitted_lambdas) {
        verify::FittedGainOptions fo;
        fo.regularisation = lambda;
        fo.neighbourhood_radius = radius;
        fo.key_threshold_fraction = o_.fitted_threshold;
        fo.min_pattern_steps = o_.fitted_min_steps;
        fo.iterations = o_.fitted_iterations;
        std::vector<std::string> notes;
        model::GainSchedule all = verify::FitGainRows(model, *g, runs_, fo, &notes);
        std::vector<double> rmse;
        for (size_t j = 0; j < runs_.size(); ++j) {
          if (!held_out) {
            rmse.push_back(score(all, runs_[j]));
            continue;
          }
          std::vector<verify::TrainingRun> others;
          for (size_t i = 0; i < runs_.size(); ++i)
            if (i != j) others.push_back(runs_[i]);
          rmse.push_back(score(verify::FitGainRows(model, *g, others, fo), runs_[j]));
        }
        labels.push_back(fmt::format("fitted rows, lambda {:.0e}, radius {}", lambda, radius));
        std::string line;
        for (double x : rmse) line += fmt::format(" {:.4f}", x);
        std::cerr << fmt::format("tune-observer: {}: {} rows; {} RMSE{}\n", labels.back(), all.row_gains.size(),
                                 held_out ? "held-out" : "training", line);
        candidates.push_back({{"label", labels.back()},
                              {"regularisation", lambda},
                              {"neighbourhood_radius", radius},
                              {"rows", all.row_gains.size()},
                              {"notes", notes},
                              {"training_rmse", rmse}});
        if (!all.present()) rmse.clear();  // nothing fitted: not a candidate
        scores.push_back(std::move(rmse));
        schedules.push_back(std::move(all));
      }
    }
    const verify::ObserverSelection sel = ChooseScheduleCandidate(
        fmt::format("fitted gain rows on the selected design ({})",
                    held_out ? "each run scored by the rows fitted on the other runs"
                             : "one training run: scored on the run it was fitted to"),
        "fitted", labels, scores, schedules, &candidates, g);
    return {{"rule", "the same rule over the selected design without a schedule (first) and with rows fitted per "
                     "(lambda, radius)"},
            {"scores", held_out ? "each run by the rows fitted on the other runs" : "the run the rows were fitted to"},
            {"candidates", candidates},
            {"selected", labels[sel.selected]},
            {"reason", sel.reason}};
  }

  // Stage 6: the rule, the table, the selected candidate's gain file with its record.
  int Select() {
    std::vector<std::vector<double>> scores;
    std::vector<std::string> labels;
    for (const Candidate& c : grid_) {
      scores.push_back(c.rmse);
      labels.push_back(c.label);
    }
    const verify::ObserverSelection sel = verify::SelectObserverCandidate(scores, labels);
    if (sel.selected < 0) {
      std::cout << "no candidate was certified and scored" << (stopped_ ? " before the time limit" : "")
                << "; no gain file written\n";
      return stopped_ ? kExitFailure : kExitRefuted;
    }
    std::cout << Table(sel) << "(* selected, = within the spread of the least mean; RMSE: the paper's, on each "
              << "training run)\n" << sel.reason << "\n";
    if (stopped_) std::cout << "time limit reached: the candidates not run are not in the selection\n";
    design::GainFile g = *grid_[sel.selected].gains;
    Json tuning = TuningJson(sel);
    if (o_.schedule) tuning["schedule"] = ChooseSchedule(grid_[sel.selected], &g);
    if (Fitted()) tuning["fitted"] = ChooseFitted(grid_[sel.selected], &g);
    g.tuning_json = tuning.dump();
    if (!o_.candidates_dir.empty()) {
      model::WriteDirectoryAtomically(o_.candidates_dir, [&](const std::filesystem::path& dir) {
        for (size_t i = 0; i < grid_.size(); ++i)
          if (grid_[i].gains) design::WriteGainFile(*grid_[i].gains, (dir / fmt::format("candidate-{}.json", i + 1)).string());
        for (const auto& [name, file] : schedule_files_) design::WriteGainFile(file, (dir / name).string());
      });
      std::cout << "wrote every certified candidate's gain file to " << o_.candidates_dir << " (candidate-N.json)\n";
    }
    design::WriteGainFile(g, o_.design.out);
    std::cout << "wrote " << o_.design.out << " (" << grid_[sel.selected].label << ")\n";
    return kExitSuccess;
  }

  const TuneObserverOptions& o_;
  Clock::time_point start_;
  std::unique_ptr<design::DesignContext> context_;
  std::vector<std::uint64_t> seeds_;
  std::vector<Candidate> grid_;
  std::vector<verify::TrainingRun> runs_;
  /// --schedule with --candidates: the selected design with each schedule candidate (N in
  /// the schedule table's order, 1 the first schedule).
  std::vector<std::pair<std::string, design::GainFile>> schedule_files_;
  int base_horizon_ = 0;
  bool stopped_ = false;
};

}  // namespace

void RegisterTuneObserver(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<TuneObserverOptions>();
  CLI::App* cmd = app.add_subcommand(
      "tune-observer",
      "Tune the observer's design on training runs (docs/decisions.md, \"Tuning the observer on training runs\"): "
      "every candidate of the grid (--weights x --alphas) is a certified design, scored by the paper's RMSE on each "
      "training run; the least mean wins unless an earlier candidate is within one standard error of it. Writes "
      "the chosen gain file with a \"tuning\" record. Exit 0, 2 on bad input, 3 when no candidate is certified, 1 "
      "when the time limit left none.");
  DesignCliOptions& d = o->design;
  d.formulation = "multiplier";
  d.region = "uncongested";
  cmd->add_option("--scenario", d.scenario, "scenario JSON file (default: the paper's case study)");
  cmd->add_option("--formulation", d.formulation, "derived | multiplier (default)")
      ->check(CLI::IsMember({"derived", "multiplier"}));
  cmd->add_option("--region", d.region, "full | uncongested (default) | region JSON file");
  cmd->add_option("--A", d.a_source, "linear part: identity | regime:uncongested | matrix file (n x n)");
  cmd->add_option("--backend", d.backend, "SDP solver: rampart | csdp")->check(CLI::IsMember({"rampart", "csdp"}));
  cmd->add_option("--z-scale", d.z_scale, "Z = z_scale I (paper: 0.1)");
  cmd->add_option("--weights-floor", d.weights_floor, "weights below FLOOR times the largest are raised to it")
      ->check(CLI::Range(1e-9, 1.0));
  cmd->add_option("--weights", o->weights,
                  "the weighting grid: none (unweighted), Fx (weighted, H = F times the longest sensor period) or H "
                  "in steps (default 1x,2x,0.5x,none; the first is preferred within the spread)")
      ->delimiter(',');
  cmd->add_option("--alphas", o->alphas,
                  "the decay rates of the grid (default 0.05,0.1,0.025; the first is preferred within the spread)")
      ->delimiter(',');
  cmd->add_option("--training-seeds", o->training_seeds,
                  "simulated training runs of the scenario's protocol, seeds other than the scenario's (test) seed; "
                  "weights come from the protocol's training seed")
      ->delimiter(',');
  cmd->add_option("--training", o->training_dirs,
                  "a training run on disk (states.csv, inputs.csv, measurements.csv), repeatable; weights come from "
                  "the first");
  cmd->add_option("--training-periods", o->training_periods,
                  "the training readings' sensor periods [s] (one for all or one per sensor; causal aggregation)")
      ->delimiter(',');
  cmd->add_option("--base-horizon", o->base_horizon,
                  "the longest sensor period in steps, the unit of Fx (default: from the protocol or --training-periods)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--time-limit", o->time_limit,
                  "seconds (0: none); candidates not designed by then are left out and the record says so")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--schedule", o->schedule,
               "also try the selected design with a gain scheduled on the estimate's regime (docs/decisions.md, \"A "
               "gain scheduled on the regime\"): per class of congested sections of the training truth, the "
               "steady-state Kalman gain of its mean Jacobian; one candidate per (q, r), kept only when the rule "
               "prefers it to the design without a schedule");
  cmd->add_option("--schedule-q", o->schedule_q, "the schedule's process variances q (default 1e-7)")
      ->delimiter(',');
  cmd->add_option("--schedule-r", o->schedule_r, "the schedule's measurement variances r (default 1e-6,1e-5,1e-4)")
      ->delimiter(',');
  cmd->add_option("--schedule-rows", o->schedule_margins,
                  "which rows of a class's gain are the Kalman gain's: -1 every row, m the queue's tail (its most "
                  "upstream congested section and m sections on either side), L0's elsewhere (default -1,0,1,2,3)")
      ->delimiter(',')
      ->check(CLI::Range(-1, 64));
  cmd->add_option("--schedule-thresholds", o->schedule_thresholds,
                  "the key's threshold fractions f: a section is congested above rho_c + f (rho_m - rho_c) (default "
                  "0,0.05,0.1,0.25)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 0.999));
  cmd->add_option("--schedule-min-steps", o->schedule_min_steps,
                  "a class is designed when the training truth spends at least this many steps in it (default: the "
                  "longest sensor period)")
      ->check(CLI::Range(0, 100000000));
  CLI::Option* fitted = cmd->add_flag(
      "--fitted,!--no-fitted", o->fitted,
      "also try the selected design with gain rows fitted to the training runs (the default; --no-fitted leaves it "
      "out, and so does --schedule; docs/decisions.md, \"Gain rows fitted to the training runs\"): per section row "
      "and local regime pattern of the estimate, the regularised least-squares row; one candidate per (lambda, "
      "radius), each run scored by the rows fitted on the other runs, kept only when the rule prefers it to the "
      "design without a schedule");
  cmd->add_option("--fitted-lambdas", o->fitted_lambdas,
                  "the fit's regularisation weights lambda [(veh/m)^2], the first preferred within the spread (default "
                  "10,3,1,0.3,0.1,0.03,0.01)")
      ->delimiter(',');
  cmd->add_option("--fitted-radii", o->fitted_radii,
                  "the local patterns' radii r: sections i - r .. i + r (default 1)")
      ->delimiter(',')
      ->check(CLI::Range(0, 2));
  cmd->add_option("--fitted-threshold", o->fitted_threshold,
                  "the key's threshold fraction f: a section is congested above rho_c + f (rho_m - rho_c) (default 0)")
      ->check(CLI::Range(0.0, 0.999));
  cmd->add_option("--fitted-min-steps", o->fitted_min_steps,
                  "a (row, pattern) is fitted when the training runs have at least this many correction steps with it "
                  "(default 10)")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--fitted-iterations", o->fitted_iterations,
                  "fits, each on the observer re-run with the previous fit (default 3)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--out", d.out, "the chosen gain file (JSON)")->required();
  cmd->add_option("--candidates", o->candidates_dir,
                  "also write every certified candidate's gain file, DIR/candidate-N.json in grid order, and with "
                  "--schedule the selected design with each schedule, DIR/schedule-N.json in the schedule table's order "
                  "(with --fitted DIR/fitted-N.json in the fitted table's order) "
                  "(no tuning record: only --out is the tuned design)");
  cmd->callback([o, fitted, &result]() {
    o->fitted_given = fitted->count() > 0;
    result.exit_code = TuneObserverRun(*o).Run();
  });
}

}  // namespace rampart::cli
