// The paper's numerical study as `rampart demo` steps (issue 5): Lipschitz check,
// design results, randomized verification, observer versus UKF, figures. Each step
// reads what the earlier ones left in StudyState and prints to `log`; with an output
// folder it also writes its files there (docs/verification.md, docs/case-study.md).
#pragma once

#include <algorithm>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "rampart/design/gain_file.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/compare.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/figures.h"

namespace rampart::cli {

struct StudyState {
  std::optional<design::GainFile> gains;   ///< the certified design used downstream
  std::optional<verify::CompareSummary> comparison;
  std::optional<verify::BoundTrace> bound;
  std::optional<verify::EstimationStudy> estimation;  ///< the honest-protocol table
  int exit_code = 0;                        ///< worst outcome (4 on a verify violation)
  std::vector<std::string> summary;         ///< one line per result, printed at the end
};

/// Where a step writes: `out_dir` empty means print only.
struct StudyIo {
  std::filesystem::path out_dir;
  std::ostream* log;
};

void StudyLipschitz(StudyState& s, const model::Scenario& scenario, const StudyIo& io);
void StudyDesign(StudyState& s, const model::Scenario& scenario, const StudyIo& io);
void StudyVerify(StudyState& s, const model::Scenario& scenario, const StudyIo& io);
void StudyCompare(StudyState& s, const model::Scenario& scenario, const model::Simulation& simulation,
                  const StudyIo& io);
/// The observer against the baselines under the scenario's estimation protocol
/// (training and test seeds differ), the table that replaces Table II.
void StudyEstimation(StudyState& s, const model::Scenario& scenario, const StudyIo& io);
void StudyFigures(StudyState& s, const model::Scenario& scenario, const model::Simulation& simulation,
                  const StudyIo& io);
void StudySummary(StudyState& s, const StudyIo& io);

}  // namespace rampart::cli
