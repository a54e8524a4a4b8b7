// The sparse Gram matrix of the constraint matrices (gram.h).
#include "gram.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/SparseCore>

namespace rampart::sdp::internal {

bool SparseGramMatrix(const Problem& problem, double max_products, std::vector<int>* column_start,
                      std::vector<int>* row_index, std::vector<double>* values) {
  const int m = problem.num_variables();
  // Each entry position (block, row <= col) becomes a row of A.
  std::vector<long long> offset(problem.blocks.size() + 1, 0);
  for (size_t b = 0; b < problem.blocks.size(); ++b) {
    const long long n = problem.blocks[b].size;
    offset[b + 1] = offset[b] + n * n;
  }
  std::unordered_map<long long, int> position;
  std::vector<int> users;  // per position: how many F_i have an entry there
  std::vector<Eigen::Triplet<double>> triplets;
  for (int i = 0; i < m; ++i) {
    const std::vector<Entry>& entries = problem.constraint_matrices[i + 1];
    if (entries.empty()) return false;
    for (const Entry& e : entries) {
      const int lo = std::min(e.row, e.col), hi = std::max(e.row, e.col);
      const long long key = offset[e.block] + static_cast<long long>(lo) * problem.blocks[e.block].size + hi;
      const auto [it, added] = position.emplace(key, static_cast<int>(users.size()));
      if (added) users.push_back(0);
      ++users[it->second];
      const bool diagonal = problem.blocks[e.block].type == BlockType::kDiagonal || lo == hi;
      triplets.emplace_back(it->second, i, diagonal ? e.value : std::sqrt(2.0) * e.value);
    }
  }
  double products = 0.0;
  for (const int u : users) products += static_cast<double>(u) * u;
  if (!(products <= max_products)) return false;
  Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(users.size()), m);
  a.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::SparseMatrix<double> at = a.transpose();
  Eigen::SparseMatrix<double> gram = at * a;  // compressed columns of the full G
  gram.makeCompressed();
  std::vector<int> start(m + 1, 0), rows;
  std::vector<double> vals;
  for (int j = 0; j < m; ++j) {
    std::vector<std::pair<int, double>> column;
    bool has_diagonal = false;
    for (Eigen::SparseMatrix<double>::InnerIterator it(gram, j); it; ++it) {
      if (it.row() > j) continue;
      has_diagonal = has_diagonal || it.row() == j;
      column.emplace_back(static_cast<int>(it.row()), it.value());
    }
    if (!has_diagonal) return false;
    std::sort(column.begin(), column.end());
    for (const auto& [r, v] : column) {
      rows.push_back(r);
      vals.push_back(v);
    }
    start[j + 1] = static_cast<int>(rows.size());
  }
  *column_start = std::move(start);
  *row_index = std::move(rows);
  *values = std::move(vals);
  return true;
}

}  // namespace rampart::sdp::internal
