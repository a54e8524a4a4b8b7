// SDP backends (include/rampart/design/sdp_backend.h).
#include "rampart/design/sdp_backend.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "rampart/io/process.h"
#include "rampart/sdp/sdpa_io.h"

namespace rampart::design {
namespace {

class RampartBackend final : public SdpBackend {
 public:
  explicit RampartBackend(const sdp::SolverOptions& options) : options_(options) {}
  std::string name() const override { return "rampart"; }
  sdp::SolverSummary Solve(const sdp::Problem& problem, sdp::Solution* solution) override {
    return sdp::Solve(problem, options_, solution);
  }

 private:
  sdp::SolverOptions options_;
};

double FindNumberAfter(const std::string& text, const std::string& key, double fallback) {
  const size_t pos = text.find(key);
  if (pos == std::string::npos) return fallback;
  try {
    return std::stod(text.substr(pos + key.size()));
  } catch (...) {
    return fallback;
  }
}

class CsdpBackend final : public SdpBackend {
 public:
  explicit CsdpBackend(std::string path) : path_(std::move(path)) {}
  std::string name() const override { return "csdp"; }

  sdp::SolverSummary Solve(const sdp::Problem& problem, sdp::Solution* solution) override {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() /
                         fmt::format("rampart-csdp-{}-{}", ::getpid(), counter_++);
    fs::create_directories(dir);
    const fs::path in = dir / "problem.dat-s";
    const fs::path out = dir / "problem.sol";
    sdp::WriteSdpa(problem, in.string());
    std::string log;
    const auto start = std::chrono::steady_clock::now();
    // CSDP reads param.csdp from the working directory: run in the fresh folder.
    io::RunOptions run;
    run.working_directory = dir;
    run.output = io::Stream::kCapture;
    run.errors = io::Stream::kSameAsOutput;
    const io::RunResult ran = io::RunProgram({path_, "problem.dat-s", "problem.sol"}, run);
    log = ran.output;
    const int code = !ran.started ? 127 : ran.exit_code >= 0 ? ran.exit_code : 128;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sdp::SolverSummary summary;
    summary.status = StatusFromCsdpCode(code);
    summary.total_seconds = seconds;
    // CSDP's primal objective tr(C X) is our dual objective, its dual a'y our primal.
    summary.dual_objective = FindNumberAfter(log, "Primal objective value:", 0.0);
    summary.primal_objective = FindNumberAfter(log, "Dual objective value:", 0.0);
    summary.iterations = static_cast<int>(FindNumberAfter(log, "Iter:", 0.0));
    const size_t pos = log.find("DIMACS error measures:");
    if (pos != std::string::npos) {
      std::istringstream is(log.substr(pos + 22));
      for (double& d : summary.dimacs_errors) is >> d;
    }
    summary.message = fmt::format("csdp exit code {} ({})", code, sdp::ToString(summary.status));
    if (code == 127 || (log.find("not found") != std::string::npos && !fs::exists(out))) {
      fs::remove_all(dir);
      throw std::runtime_error("csdp could not run: " + log);
    }
    if (fs::exists(out)) {
      ReadCsdpSolution(out.string(), problem, solution);
      if (summary.status == sdp::SolverStatus::kPrimalInfeasible) {
        const RayCheck check = CheckInfeasibilityRay(problem, solution->Y);
        summary.certificate_residual = check.max_constraint_residual;
      }
    } else if (summary.status == sdp::SolverStatus::kSolved) {
      summary.status = sdp::SolverStatus::kNumericalError;
      summary.message += "; no solution file";
    }
    fs::remove_all(dir);
    return summary;
  }

 private:
  std::string path_;
  int counter_ = 0;
};

/// Solves through an equilibration (Equilibration, sdp_backend.h) and maps back.
class EquilibratedBackend final : public SdpBackend {
 public:
  explicit EquilibratedBackend(std::unique_ptr<SdpBackend> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  sdp::SolverSummary Solve(const sdp::Problem& problem, sdp::Solution* solution) override {
    const Equilibration e = ComputeEquilibration(problem);
    const sdp::Problem scaled = e.Apply(problem);
    sdp::SolverSummary summary = inner_->Solve(scaled, solution);
    e.Unscale(solution);
    // Objectives in the original units (the ray residual is recomputed by the caller).
    summary.primal_objective *= e.objective_scale;
    summary.dual_objective *= e.objective_scale;
    return summary;
  }

 private:
  std::unique_ptr<SdpBackend> inner_;
};

/// The power of two nearest to v > 0 (exact scaling).
double PowerOfTwo(double v) { return std::ldexp(1.0, static_cast<int>(std::lround(std::log2(v)))); }

}  // namespace

sdp::SolverOptions DesignSolverOptions() {
  sdp::SolverOptions o;
  o.infeasibility_certificate_tolerance = 1e-7;
  return o;
}

Equilibration ComputeEquilibration(const sdp::Problem& problem, int iterations) {
  const int m = problem.num_variables();
  Equilibration e;
  e.variable_scale = Eigen::VectorXd::Ones(m);
  for (const sdp::BlockStructure& b : problem.blocks) e.block_scale.push_back(Eigen::VectorXd::Ones(b.size));
  std::vector<Eigen::VectorXd> row_max(problem.blocks.size());
  for (int sweep = 0; sweep < iterations; ++sweep) {
    // Rows: largest |d_i D_r D_c F_i(r, c)| over i >= 1 and c, per block row r.
    for (size_t b = 0; b < problem.blocks.size(); ++b) row_max[b] = Eigen::VectorXd::Zero(problem.blocks[b].size);
    for (int i = 1; i <= m; ++i)
      for (const sdp::Entry& t : problem.constraint_matrices[i]) {
        const Eigen::VectorXd& D = e.block_scale[t.block];
        const double v = std::abs(t.value) * e.variable_scale(i - 1) * D(t.row) * D(t.col);
        row_max[t.block](t.row) = std::max(row_max[t.block](t.row), v);
        row_max[t.block](t.col) = std::max(row_max[t.block](t.col), v);
      }
    for (size_t b = 0; b < problem.blocks.size(); ++b)
      for (int r = 0; r < problem.blocks[b].size; ++r)
        if (row_max[b](r) > 0.0) e.block_scale[b](r) /= std::sqrt(row_max[b](r));
    // Columns: largest |d_i D_r D_c F_i(r, c)| per variable i.
    for (int i = 1; i <= m; ++i) {
      double col = 0.0;
      for (const sdp::Entry& t : problem.constraint_matrices[i]) {
        const Eigen::VectorXd& D = e.block_scale[t.block];
        col = std::max(col, std::abs(t.value) * e.variable_scale(i - 1) * D(t.row) * D(t.col));
      }
      if (col > 0.0) e.variable_scale(i - 1) /= col;
    }
  }
  for (int i = 0; i < m; ++i) e.variable_scale(i) = PowerOfTwo(e.variable_scale(i));
  for (Eigen::VectorXd& D : e.block_scale)
    for (int r = 0; r < D.size(); ++r) D(r) = PowerOfTwo(D(r));
  double cmax = 0.0;
  for (int i = 0; i < m; ++i) cmax = std::max(cmax, std::abs(problem.c(i)) * e.variable_scale(i));
  e.objective_scale = cmax > 0.0 ? PowerOfTwo(cmax) : 1.0;
  return e;
}

sdp::Problem Equilibration::Apply(const sdp::Problem& problem) const {
  sdp::Problem s = problem;
  for (size_t i = 0; i < s.constraint_matrices.size(); ++i) {
    const double d = i == 0 ? 1.0 : variable_scale(static_cast<int>(i) - 1);
    for (sdp::Entry& t : s.constraint_matrices[i]) t.value *= d * block_scale[t.block](t.row) * block_scale[t.block](t.col);
  }
  for (int i = 0; i < s.num_variables(); ++i) s.c(i) *= variable_scale(i) / objective_scale;
  return s;
}

void Equilibration::Unscale(sdp::Solution* solution) const {
  if (solution->x.size() == variable_scale.size()) solution->x = solution->x.cwiseProduct(variable_scale);
  auto congruence = [&](sdp::BlockMatrix* m, bool inverse, double factor) {
    if (m->blocks.size() != block_scale.size()) return;
    for (size_t b = 0; b < block_scale.size(); ++b) {
      const Eigen::VectorXd D = inverse ? Eigen::VectorXd(block_scale[b].cwiseInverse()) : block_scale[b];
      Eigen::MatrixXd& B = m->blocks[b];
      if (B.cols() == 1 && B.rows() == D.size() && D.size() != 1) {
        B = factor * B.cwiseProduct(D.cwiseAbs2());  // diagonal block stored as a column
      } else if (B.rows() == D.size() && B.cols() == D.size()) {
        B = factor * D.asDiagonal() * B * D.asDiagonal();
      }
    }
  };
  congruence(&solution->X, true, 1.0);               // X = D^-1 X~ D^-1
  congruence(&solution->Y, false, objective_scale);  // Y = sigma D Y~ D
}

bool BackendOptions::IsValid(std::string* error) const {
  if (name != "rampart" && name != "csdp") {
    if (error) *error = "backend name must be 'rampart' or 'csdp', got '" + name + "'";
    return false;
  }
  if (name == "rampart") return solver.IsValid(error);
  return true;
}

std::unique_ptr<SdpBackend> SdpBackend::Create(const BackendOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  if (options.name == "csdp") {
    if (!CsdpAvailable(options.csdp_path))
      throw std::invalid_argument("csdp is not installed at " + options.csdp_path);
    std::unique_ptr<SdpBackend> b = std::make_unique<CsdpBackend>(options.csdp_path);
    if (options.equilibrate) return std::make_unique<EquilibratedBackend>(std::move(b));
    return b;
  }
  std::unique_ptr<SdpBackend> b = std::make_unique<RampartBackend>(options.solver);
  if (options.equilibrate) return std::make_unique<EquilibratedBackend>(std::move(b));
  return b;
}

bool CsdpAvailable(const std::string& csdp_path) {
  return io::FindOnPath(csdp_path).has_value();
}

sdp::SolverStatus StatusFromCsdpCode(int code) {
  switch (code) {
    case 0: return sdp::SolverStatus::kSolved;
    case 1: return sdp::SolverStatus::kDualInfeasible;    // CSDP's primal infeasible
    case 2: return sdp::SolverStatus::kPrimalInfeasible;  // CSDP's dual infeasible
    case 3: return sdp::SolverStatus::kAlmostSolved;      // partial success
    case 4: return sdp::SolverStatus::kMaxIterations;
    case 5:
    case 6:
    case 7: return sdp::SolverStatus::kInsufficientProgress;
    default: return sdp::SolverStatus::kNumericalError;
  }
}

void ReadCsdpSolution(const std::string& path, const sdp::Problem& problem, sdp::Solution* solution) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read csdp solution " + path);
  const int m = problem.num_variables();
  solution->x.resize(m);
  for (int i = 0; i < m; ++i)
    if (!(in >> solution->x(i))) throw std::runtime_error(path + ": short y vector");
  auto init = [&](sdp::BlockMatrix* b) {
    b->blocks.clear();
    for (const sdp::BlockStructure& s : problem.blocks)
      b->blocks.push_back(s.type == sdp::BlockType::kDiagonal ? Eigen::MatrixXd::Zero(s.size, 1)
                                                                 : Eigen::MatrixXd::Zero(s.size, s.size));
  };
  init(&solution->X);
  init(&solution->Y);
  int matno, blk, i, j;
  double v;
  while (in >> matno >> blk >> i >> j >> v) {
    if (blk < 1 || blk > static_cast<int>(problem.blocks.size()) || (matno != 1 && matno != 2))
      throw std::runtime_error(path + ": bad entry");
    sdp::BlockMatrix& b = matno == 1 ? solution->X : solution->Y;
    Eigen::MatrixXd& block = b.blocks[blk - 1];
    if (problem.blocks[blk - 1].type == sdp::BlockType::kDiagonal) {
      block(i - 1, 0) = v;
    } else {
      block(i - 1, j - 1) = v;
      block(j - 1, i - 1) = v;
    }
  }
}

std::string RayCheck::Report() const {
  return fmt::format(
      "tr(F0 Y) = {:.3e}, max |tr(Fi Y)| / tr(F0 Y) = {:.2e}, lambda_min(Y)/lambda_max(Y) = {:.2e}: {}",
      f0_trace, max_constraint_residual, min_eigenvalue_ratio,
      holds ? "the ray certifies infeasibility (no solution with |x|_1 < " +
                  fmt::format("{:.2e}", max_constraint_residual > 0 ? 1.0 / max_constraint_residual
                                                                    : INFINITY) +
                  " exists)"
            : "the ray does NOT check out");
}

RayCheck CheckInfeasibilityRay(const sdp::Problem& problem, const sdp::BlockMatrix& y,
                               double tolerance) {
  RayCheck check;
  if (y.blocks.size() != problem.blocks.size()) return check;
  auto trace = [&](const std::vector<sdp::Entry>& entries) {
    double t = 0.0;
    for (const sdp::Entry& e : entries) {
      const Eigen::MatrixXd& b = y.blocks[e.block];
      if (problem.blocks[e.block].type == sdp::BlockType::kDiagonal) {
        t += e.value * b(e.row, 0);
      } else {
        t += (e.row == e.col ? 1.0 : 2.0) * e.value * b(e.row, e.col);
      }
    }
    return t;
  };
  check.f0_trace = trace(problem.constraint_matrices[0]);
  double worst = 0.0;
  for (size_t i = 1; i < problem.constraint_matrices.size(); ++i)
    worst = std::max(worst, std::abs(trace(problem.constraint_matrices[i])));
  check.max_constraint_residual = check.f0_trace > 0 ? worst / check.f0_trace : INFINITY;
  double lmin = INFINITY, lmax = 0.0;
  for (size_t b = 0; b < y.blocks.size(); ++b) {
    if (problem.blocks[b].type == sdp::BlockType::kDiagonal) {
      lmin = std::min(lmin, y.blocks[b].minCoeff());
      lmax = std::max(lmax, y.blocks[b].maxCoeff());
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(y.blocks[b], Eigen::EigenvaluesOnly);
      lmin = std::min(lmin, es.eigenvalues().minCoeff());
      lmax = std::max(lmax, es.eigenvalues().maxCoeff());
    }
  }
  check.min_eigenvalue_ratio = lmax > 0 ? lmin / lmax : -INFINITY;
  check.holds = check.f0_trace > 0 && check.max_constraint_residual <= tolerance &&
                check.min_eigenvalue_ratio >= -tolerance;
  return check;
}

}  // namespace rampart::design
