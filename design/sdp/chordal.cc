// Chordal conversion of large sparse blocks (design/sdp/chordal.h, docs/sdp-solver.md
// "Sparse path").
#include "chordal.h"

#include "supernodal.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

namespace rampart::sdp::internal {
namespace {

int LocalIndex(const std::vector<int>& sorted, int index) {
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), index);
  return it != sorted.end() && *it == index ? static_cast<int>(it - sorted.begin()) : -1;
}

// The aggregate sparsity pattern of block b: every entry of every F_i there, and the diagonal.
std::vector<std::pair<int, int>> AggregatePattern(const Problem& problem, int b) {
  std::vector<std::pair<int, int>> upper;
  for (int k = 0; k < problem.blocks[b].size; ++k) upper.emplace_back(k, k);
  for (const std::vector<Entry>& f : problem.constraint_matrices)
    for (const Entry& e : f)
      if (e.block == b) upper.emplace_back(std::min(e.row, e.col), std::max(e.row, e.col));
  std::sort(upper.begin(), upper.end());
  upper.erase(std::unique(upper.begin(), upper.end()), upper.end());
  return upper;
}

}  // namespace

long long CliqueTree::StorageEntries() const {
  long long s = 0;
  for (const auto& c : cliques) s += static_cast<long long>(c.size()) * static_cast<long long>(c.size());
  return s;
}

int CliqueTree::LargestClique() const {
  size_t m = 0;
  for (const auto& c : cliques) m = std::max(m, c.size());
  return static_cast<int>(m);
}

bool BuildCliqueTree(int n, const std::vector<std::pair<int, int>>& upper, CliqueTree* tree) {
  // Upper-triangular pattern in compressed columns (rows i <= j of column j).
  std::vector<int> count(n + 1, 0);
  for (const auto& [i, j] : upper) ++count[j + 1];
  std::partial_sum(count.begin(), count.end(), count.begin());
  std::vector<int> rows(upper.size());
  std::vector<int> next(count.begin(), count.end() - 1);
  for (const auto& [i, j] : upper) rows[next[j]++] = i;

  SupernodalPattern pattern;
  bool ok = AnalyseSupernodal(n, count, rows, /*amd_only=*/true, &pattern);
  if (ok) {
    const int nsuper = static_cast<int>(pattern.super.size()) - 1;
    const int* super = pattern.super.data();
    const int* pi = pattern.row_start.data();
    const int* s = pattern.rows.data();
    const int* perm = pattern.perm.data();
    std::vector<int> super_of(n);
    for (int k = 0; k < nsuper; ++k)
      for (int c = super[k]; c < super[k + 1]; ++c) super_of[c] = k;
    tree->order = n;
    tree->cliques.assign(nsuper, {});
    tree->parent.assign(nsuper, -1);
    tree->separators.assign(nsuper, {});
    tree->owner_of_column.assign(n, 0);
    tree->position.assign(n, 0);
    for (int c = 0; c < n; ++c) {
      tree->position[perm[c]] = c;
      tree->owner_of_column[perm[c]] = super_of[c];
    }
    for (int k = 0; k < nsuper; ++k) {
      const int ncols = super[k + 1] - super[k];
      std::vector<int>& clique = tree->cliques[k];
      for (int p = pi[k]; p < pi[k + 1]; ++p) clique.push_back(perm[s[p]]);
      if (pi[k] + ncols < pi[k + 1]) {
        tree->parent[k] = super_of[s[pi[k] + ncols]];
        for (int p = pi[k] + ncols; p < pi[k + 1]; ++p) tree->separators[k].push_back(perm[s[p]]);
      }
      std::sort(clique.begin(), clique.end());
      std::sort(tree->separators[k].begin(), tree->separators[k].end());
    }
    // Running intersection: every separator lies in its parent's clique.
    for (int k = 0; k < nsuper && ok; ++k) {
      if (tree->parent[k] < 0) continue;
      ok = tree->parent[k] > k;
      for (int v : tree->separators[k]) ok = ok && LocalIndex(tree->cliques[tree->parent[k]], v) >= 0;
    }
  }
  return ok;
}

ChordalPlan PlanChordal(const Problem& problem, const SolverOptions& options) {
  ChordalPlan plan;
  if (options.chordal == ChordalMode::kOff) {
    plan.reason = "chordal conversion off";
    return plan;
  }
  const int min_order = options.chordal == ChordalMode::kOn ? 2 : options.chordal_min_order;
  std::string skipped;
  for (int b = 0; b < static_cast<int>(problem.blocks.size()); ++b) {
    const BlockStructure& bs = problem.blocks[b];
    if (bs.type != BlockType::kSymmetric || bs.size < min_order) continue;
    CliqueTree tree;
    tree.block = b;
    if (!BuildCliqueTree(bs.size, AggregatePattern(problem, b), &tree) || tree.cliques.size() < 2) {
      skipped += fmt::format(" block {} (order {}): one clique;", b + 1, bs.size);
      continue;
    }
    const double fraction = static_cast<double>(tree.StorageEntries()) / (static_cast<double>(bs.size) * bs.size);
    if (options.chordal == ChordalMode::kAutomatic && fraction > options.chordal_max_storage_fraction) {
      skipped += fmt::format(" block {} (order {}): cliques hold {:.0f} % of it;", b + 1, bs.size, 100 * fraction);
      continue;
    }
    plan.trees.push_back(std::move(tree));
  }
  plan.reason = plan.trees.empty() ? "dense: no block worth splitting" + (skipped.empty() ? std::string() : ":" + skipped)
                                   : std::string();
  return plan;
}

namespace {

/// The converted problem (docs/sdp-solver.md, "Sparse path"): a converted block becomes
/// one block per clique (first_block: the first new block of each original block), plus
/// the overlap variables U_k, one per pair (a <= b) of each separator.
struct Conversion {
  Problem problem;
  std::vector<int> tree_of, first_block;
  int overlap_variables = 0;
};

Conversion ConvertProblem(const Problem& problem, const ChordalPlan& plan) {
  const int m = problem.num_variables();
  const int nb = static_cast<int>(problem.blocks.size());
  Conversion out;
  std::vector<int>& tree_of = out.tree_of;
  std::vector<int>& first_block = out.first_block;
  Problem& conv = out.problem;
  int& extra = out.overlap_variables;
  // New block layout: a converted block becomes one block per clique.
  tree_of.assign(nb, -1);
  for (int t = 0; t < static_cast<int>(plan.trees.size()); ++t) tree_of[plan.trees[t].block] = t;
  first_block.assign(nb, 0);
  for (int b = 0; b < nb; ++b) {
    first_block[b] = static_cast<int>(conv.blocks.size());
    if (tree_of[b] < 0) {
      conv.blocks.push_back(problem.blocks[b]);
    } else {
      for (const auto& c : plan.trees[tree_of[b]].cliques)
        conv.blocks.push_back({BlockType::kSymmetric, static_cast<int>(c.size())});
    }
  }
  // Overlap variables U_k: one per pair (a <= b) of each separator.
  extra = 0;
  for (const CliqueTree& t : plan.trees)
    for (const auto& sep : t.separators) extra += static_cast<int>(sep.size() * (sep.size() + 1) / 2);
  conv.c = Eigen::VectorXd::Zero(m + extra);
  conv.c.head(m) = problem.c;
  conv.constraint_matrices.assign(m + extra + 1, {});
  for (int i = 0; i <= m; ++i) {
    for (const Entry& e : problem.constraint_matrices[i]) {
      const int t = tree_of[e.block];
      if (t < 0) {
        conv.constraint_matrices[i].push_back({first_block[e.block], e.row, e.col, e.value});
        continue;
      }
      const CliqueTree& tree = plan.trees[t];
      // The entry belongs to the clique that eliminates the earlier of its two indices.
      const int first = tree.position[e.row] < tree.position[e.col] ? e.row : e.col;
      const int k = tree.owner_of_column[first];
      int r = LocalIndex(tree.cliques[k], e.row), c = LocalIndex(tree.cliques[k], e.col);
      if (r > c) std::swap(r, c);
      conv.constraint_matrices[i].push_back({first_block[e.block] + k, r, c, e.value});
    }
  }
  int u = m + 1;
  for (const CliqueTree& tree : plan.trees) {
    for (int k = 0; k < static_cast<int>(tree.cliques.size()); ++k) {
      const std::vector<int>& sep = tree.separators[k];
      const int p = tree.parent[k];
      for (size_t bq = 0; bq < sep.size(); ++bq)
        for (size_t aq = 0; aq <= bq; ++aq, ++u) {
          // Z_k gets -U_k, Z_parent gets +U_k: the sum over the cliques is unchanged.
          int r = LocalIndex(tree.cliques[k], sep[aq]), c = LocalIndex(tree.cliques[k], sep[bq]);
          conv.constraint_matrices[u].push_back({first_block[tree.block] + k, std::min(r, c), std::max(r, c), -1.0});
          r = LocalIndex(tree.cliques[p], sep[aq]);
          c = LocalIndex(tree.cliques[p], sep[bq]);
          conv.constraint_matrices[u].push_back({first_block[tree.block] + p, std::min(r, c), std::max(r, c), 1.0});
        }
    }
  }
  return out;
}

/// The summary's description of the sparse path.
void DescribeConversion(const ChordalPlan& plan, int extra, SolverSummary* summary) {
  int cliques = 0, largest = 0;
  std::string blocks;
  for (const CliqueTree& t : plan.trees) {
    cliques += static_cast<int>(t.cliques.size());
    largest = std::max(largest, t.LargestClique());
    blocks += fmt::format("{}block {} (order {}) -> {} cliques (largest {})", blocks.empty() ? "" : ", ", t.block + 1,
                          t.order, t.cliques.size(), t.LargestClique());
  }
  summary->chordal_used = true;
  summary->num_cliques = cliques;
  summary->largest_clique = largest;
  summary->overlap_variables = extra;
  summary->sparse_path = fmt::format("chordal: {}; +{} overlap variables; Schur {}", blocks, extra,
                                     ToString(summary->schur_factorization_used));
}

/// The dual block of a converted block from its clique duals y.blocks[first + k], which
/// agree on the separators: root first, each clique's entries, then for its new indices N
/// Y(N, D \ S) = Y(N, S) Y(S, S)^+ Y(S, D \ S) (a positive semidefinite completion).
Eigen::MatrixXd CompleteDual(const CliqueTree& tree, const BlockMatrix& y, int first) {
  const int n = tree.order;
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(n, n);
  std::vector<char> done(n, 0);
  std::vector<int> done_list;
  const int K = static_cast<int>(tree.cliques.size());
  if (static_cast<int>(y.blocks.size()) >= first + K) {
    for (int k = K - 1; k >= 0; --k) {
      const std::vector<int>& clique = tree.cliques[k];
      const Eigen::MatrixXd& yk = y.blocks[first + k];
      for (size_t a = 0; a < clique.size(); ++a)
        for (size_t c = 0; c < clique.size(); ++c)
          if (!(done[clique[a]] && done[clique[c]])) Y(clique[a], clique[c]) = yk(a, c);
      const std::vector<int>& sep = tree.separators[k];
      std::vector<int> fresh, others;
      for (int v : clique)
        if (!done[v]) fresh.push_back(v);
      for (int v : done_list)
        if (LocalIndex(sep, v) < 0) others.push_back(v);
      if (!sep.empty() && !fresh.empty() && !others.empty()) {
        const int s = static_cast<int>(sep.size());
        Eigen::MatrixXd yss(s, s), yns(fresh.size(), s), yso(s, others.size());
        for (int a = 0; a < s; ++a) {
          for (int c = 0; c < s; ++c) yss(a, c) = Y(sep[a], sep[c]);
          for (size_t c = 0; c < fresh.size(); ++c) yns(c, a) = Y(fresh[c], sep[a]);
          for (size_t c = 0; c < others.size(); ++c) yso(a, c) = Y(sep[a], others[c]);
        }
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(yss);
        const double cutoff = 1e-14 * std::max(1e-300, es.eigenvalues().cwiseAbs().maxCoeff());
        Eigen::VectorXd inv = es.eigenvalues();
        for (int a = 0; a < s; ++a) inv(a) = inv(a) > cutoff ? 1.0 / inv(a) : 0.0;
        const Eigen::MatrixXd fill =
            yns * (es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose()) * yso;
        for (size_t a = 0; a < fresh.size(); ++a)
          for (size_t c = 0; c < others.size(); ++c) {
            Y(fresh[a], others[c]) = fill(a, c);
            Y(others[c], fresh[a]) = fill(a, c);
          }
      }
      for (int v : fresh) {
        done[v] = 1;
        done_list.push_back(v);
      }
    }
  }
  return Y;
}

/// x, X (recomputed on the original blocks) and Y (completed) of the original problem from
/// the converted problem's solution cs.
void RecoverSolution(const Problem& problem, const ChordalPlan& plan, const Conversion& conversion,
                     SolverStatus status, const Solution& cs, Solution* solution) {
  const int m = problem.num_variables();
  const int nb = static_cast<int>(problem.blocks.size());
  const std::vector<int>& tree_of = conversion.tree_of;
  const std::vector<int>& first_block = conversion.first_block;
  solution->x = cs.x.size() >= m ? Eigen::VectorXd(cs.x.head(m)) : Eigen::VectorXd::Zero(m);
  solution->X.blocks.assign(nb, {});
  solution->Y.blocks.assign(nb, {});
  for (int b = 0; b < nb; ++b) {
    const int t = tree_of[b];
    if (t < 0) {
      if (first_block[b] < static_cast<int>(cs.X.blocks.size())) solution->X.blocks[b] = cs.X.blocks[first_block[b]];
      if (first_block[b] < static_cast<int>(cs.Y.blocks.size())) solution->Y.blocks[b] = cs.Y.blocks[first_block[b]];
      continue;
    }
    const CliqueTree& tree = plan.trees[t];
    const int n = tree.order;
    // X = sum F_i x_i - F_0 on the block (for a dual ray, x is the ray: X = sum F_i x_i).
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, n);
    const bool primal_ray = status == SolverStatus::kDualInfeasible;
    for (int i = primal_ray ? 1 : 0; i <= m; ++i) {
      const double w = i == 0 ? -1.0 : solution->x(i - 1);
      if (w == 0.0) continue;
      for (const Entry& e : problem.constraint_matrices[i]) {
        if (e.block != b) continue;
        X(e.row, e.col) += w * e.value;
        if (e.row != e.col) X(e.col, e.row) += w * e.value;
      }
    }
    solution->X.blocks[b] = std::move(X);
    // Y: the clique duals agree on the separators (tr(F_u Y) = 0 for each overlap
    // variable); complete them along the clique tree (CompleteDual).
    solution->Y.blocks[b] = CompleteDual(tree, cs.Y, first_block[b]);
  }
}

}  // namespace

SolverSummary SolveChordal(const Problem& problem, const SolverOptions& options, const ChordalPlan& plan,
                           Solution* solution) {
  const auto start = std::chrono::steady_clock::now();
  const Conversion conversion = ConvertProblem(problem, plan);
  SolverOptions inner = options;
  inner.chordal = ChordalMode::kOff;
  Solution cs;
  SolverSummary summary = Solve(conversion.problem, inner, &cs);
  DescribeConversion(plan, conversion.overlap_variables, &summary);
  if (solution != nullptr) RecoverSolution(problem, plan, conversion, summary.status, cs, solution);
  summary.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace rampart::sdp::internal
