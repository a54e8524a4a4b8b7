// Internal: the sparse Gram matrix G_ij = tr(F_i F_j) of the constraint matrices, for the
// dual feasibility restoration on problems too large for a dense G (docs/sdp-solver.md,
// "Method" 9). Not a public header.
#pragma once

#include <vector>

#include "rampart/sdp/problem.h"

namespace rampart::sdp::internal {

/// G_ij = tr(F_i F_j), i, j = 1..m, as its upper triangle in compressed columns (rows
/// i <= j of column j, each column sorted, the diagonal present): G = A' A with A the
/// constraint matrices as columns of their entries (off-diagonal entries of symmetric
/// blocks weighted by sqrt 2). False, with the outputs untouched, when forming it would
/// take more than max_products entry products (sum over the entry positions of the
/// square of the number of F_i with an entry there) or when some F_i is zero (G is then
/// singular).
bool SparseGramMatrix(const Problem& problem, double max_products, std::vector<int>* column_start,
                      std::vector<int>* row_index, std::vector<double>* values);

}  // namespace rampart::sdp::internal
