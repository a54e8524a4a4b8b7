// Reporting stage of the interior-point solver: names of the enums, the per-iteration
// log row, BriefReport, FullReport and the one JSON form of a SolverSummary
// (docs/sdp-solver.md, "Command line").
#include <cctype>
#include <initializer_list>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "reporting.h"
#include "rampart/sdp/solver.h"
#include "rampart/io/enum_names.h"

namespace rampart::sdp {
namespace internal {

std::string FormatLogRow(const IterationLog& r) {
  return fmt::format("{:4d} {:>14.7e} {:>14.7e} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>6.3f} "
                     "{:>6.3f} {:>6.3f} {:>8.3f}",
                     r.iteration, r.primal_objective, r.dual_objective, r.relative_gap,
                     r.primal_infeasibility, r.dual_infeasibility, r.mu, r.primal_step,
                     r.dual_step, r.sigma, r.seconds);
}
const char* LogHeader() {
  return "iter      primal obj       dual obj   rel gap    p infeas  d infeas        mu  "
    "alphaP alphaD  sigma  seconds";
}

}  // namespace internal

using internal::FormatLogRow;
using internal::LogHeader;

constexpr io::EnumName<SolverStatus> kSolverStatusNames[] = {
    {SolverStatus::kNotRun, "NotRun"}, {SolverStatus::kSolved, "Solved"},
    {SolverStatus::kAlmostSolved, "AlmostSolved"}, {SolverStatus::kPrimalInfeasible, "PrimalInfeasible"},
    {SolverStatus::kDualInfeasible, "DualInfeasible"}, {SolverStatus::kMaxIterations, "MaxIterations"},
    {SolverStatus::kMaxTime, "MaxTime"}, {SolverStatus::kNumericalError, "NumericalError"},
    {SolverStatus::kInsufficientProgress, "InsufficientProgress"}};

std::string ToString(SolverStatus status) { return io::NameOf(status, kSolverStatusNames, "Unknown"); }

bool FromString(const std::string& name, SolverStatus* status) { return io::ValueOf(name, kSolverStatusNames, status); }

constexpr io::EnumName<SchurFactorization> kSchurFactorizationNames[] = {
    {SchurFactorization::kAutomatic, "automatic"},
    {SchurFactorization::kDenseCholesky, "dense Cholesky (Eigen)"},
    {SchurFactorization::kSparseCholmod, "sparse Cholesky (CHOLMOD)"}};

std::string ToString(SchurFactorization f) { return io::NameOf(f, kSchurFactorizationNames); }

constexpr io::EnumName<SearchDirection> kSearchDirectionNames[] = {{SearchDirection::kHkm, "HKM"},
                                                                   {SearchDirection::kNt, "NT"}};

std::string ToString(SearchDirection d) { return io::NameOf(d, kSearchDirectionNames); }

bool FromString(const std::string& name, SearchDirection* direction) {
  std::string upper;
  for (char ch : name) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return io::ValueOf(upper, kSearchDirectionNames, direction);
}

constexpr io::EnumName<ChordalMode> kChordalModeNames[] = {
    {ChordalMode::kAutomatic, "auto"}, {ChordalMode::kOff, "off"}, {ChordalMode::kOn, "on"}};

std::string ToString(ChordalMode mode) { return io::NameOf(mode, kChordalModeNames); }

bool FromString(const std::string& name, ChordalMode* mode) { return io::ValueOf(name, kChordalModeNames, mode); }

std::string SolverSummary::BriefReport() const {
  return fmt::format(
      "rampart::sdp: {}, {} iterations, primal {:.10g}, dual {:.10g}, rel gap {:.2e}, "
      "infeas p {:.2e} d {:.2e}, {:.3f} s{}{}{}{}",
      ToString(status), iterations, primal_objective, dual_objective, relative_gap,
      primal_infeasibility, dual_infeasibility, total_seconds,
      phase_one_ran ? fmt::format(" (phase 1: {} iterations, {})", phase_one_iterations,
                                  ToString(phase_one_status))
                    : std::string(),
      start_retry_ran ? fmt::format(" (larger-start retry: {} iterations, {})",
                                    start_retry_iterations, ToString(start_retry_status))
                      : std::string(),
      nt_retry_ran ? fmt::format(" (NT retry: {} iterations, {})", nt_retry_iterations,
                                 ToString(nt_retry_status))
                   : std::string(),
      chordal_used ? fmt::format(" [{} cliques, largest {}]", num_cliques, largest_clique)
                   : std::string());
}

std::string SolverSummary::FullReport() const {
  std::string out;
  out += "rampart::sdp primal-dual interior-point solver (SDPA form)\n";
  out += fmt::format("  variables m            {}\n", num_variables);
  out += fmt::format("  total block order      {}\n", total_dimension);
  out += fmt::format("  direction              {}\n", ToString(direction));
  out += fmt::format("  Schur factorization    {} (density {:.3f})\n",
                     ToString(schur_factorization_used), schur_density);
  out += fmt::format("  factorization retries  {}\n", factorization_retries);
  out += fmt::format("  sparse path            {}\n", sparse_path);
  out += "\n" + std::string(LogHeader()) + "\n";
  for (const IterationLog& r : log) out += FormatLogRow(r) + "\n";
  out += "\n";
  out += fmt::format("  status                 {}\n", ToString(status));
  out += fmt::format("  message                {}\n", message);
  out += fmt::format("  iterations             {}\n", iterations);
  if (phase_one_ran) {
    out += fmt::format("  phase 1                ran: {} of the iterations, ended {}\n",
                       phase_one_iterations, ToString(phase_one_status));
  } else {
    out += "  phase 1                not run\n";
  }
  if (start_retry_ran) {
    out += fmt::format("  larger-start retry     ran: {} of the iterations, ended {}\n",
                       start_retry_iterations, ToString(start_retry_status));
  }
  if (nt_retry_ran) {
    out += fmt::format("  NT retry               ran: {} of the iterations, ended {}\n",
                       nt_retry_iterations, ToString(nt_retry_status));
  }
  out += fmt::format("  primal objective c'x   {:.15g}\n", primal_objective);
  out += fmt::format("  dual objective F0.Y    {:.15g}\n", dual_objective);
  out += fmt::format("  relative gap           {:.3e}\n", relative_gap);
  out += fmt::format("  rel. primal infeas.    {:.3e}\n", primal_infeasibility);
  out += fmt::format("  rel. dual infeas.      {:.3e}\n", dual_infeasibility);
  if (IsInfeasible(status)) {
    out += fmt::format("  certificate residual   {:.3e}\n", certificate_residual);
  }
  if (certificate_margin > 0.0) {
    out += fmt::format("  certificate margin     {:.3e}{}\n", certificate_margin,
                       status == SolverStatus::kPrimalInfeasible ||
                               status == SolverStatus::kDualInfeasible
                           ? std::string()
                           : std::string(" (refused: rounding level)"));
  }
  out += fmt::format("  DIMACS errors          {:.2e} {:.2e} {:.2e} {:.2e} {:.2e} {:.2e}\n",
                     dimacs_errors[0], dimacs_errors[1], dimacs_errors[2], dimacs_errors[3],
                     dimacs_errors[4], dimacs_errors[5]);
  out += fmt::format("  time: total {:.4f} s, schur {:.4f} s, factorization {:.4f} s, step {:.4f} s\n",
                     total_seconds, schur_seconds, factorization_seconds, step_seconds);
  return out;
}

nlohmann::json SolverSummary::ToJson() const {
  nlohmann::json j;
  j["status"] = ToString(status);
  j["message"] = message;
  j["primal_objective"] = primal_objective;
  j["dual_objective"] = dual_objective;
  j["relative_gap"] = relative_gap;
  j["primal_infeasibility"] = primal_infeasibility;
  j["dual_infeasibility"] = dual_infeasibility;
  j["iterations"] = iterations;
  j["solve_seconds"] = total_seconds;
  j["schur_seconds"] = schur_seconds;
  j["factorization_seconds"] = factorization_seconds;
  j["step_seconds"] = step_seconds;
  j["dimacs_errors"] = std::vector<double>(dimacs_errors, dimacs_errors + 6);
  j["direction"] = ToString(direction);
  j["schur_factorization"] = ToString(schur_factorization_used);
  j["schur_density"] = schur_density;
  j["factorization_retries"] = factorization_retries;
  j["num_variables"] = num_variables;
  j["total_dimension"] = total_dimension;
  j["phase_one_ran"] = phase_one_ran;
  j["phase_one_status"] = ToString(phase_one_status);
  j["phase_one_iterations"] = phase_one_iterations;
  j["nt_retry_ran"] = nt_retry_ran;
  j["nt_retry_status"] = ToString(nt_retry_status);
  j["nt_retry_iterations"] = nt_retry_iterations;
  j["start_retry_ran"] = start_retry_ran;
  j["start_retry_status"] = ToString(start_retry_status);
  j["start_retry_iterations"] = start_retry_iterations;
  if (IsInfeasible(status)) j["certificate_residual"] = certificate_residual;
  j["certificate_margin"] = certificate_margin;
  j["chordal_used"] = chordal_used;
  j["num_cliques"] = num_cliques;
  j["largest_clique"] = largest_clique;
  j["overlap_variables"] = overlap_variables;
  j["sparse_path"] = sparse_path;
  return j;
}

}  // namespace rampart::sdp
