// Internal: chordal conversion of large sparse blocks (docs/sdp-solver.md, "Sparse path").
// Not a public header.
//
// For a symmetric block whose aggregate sparsity pattern E (the union of the patterns of
// F_0, ..., F_m on it) has a chordal extension with cliques C_1..C_K and a clique tree
// (parent p(k), separator S_k = C_k ∩ C_p(k)), Agler's theorem (Agler, Helton, McCullough,
// Rodman 1988; the range-space conversion of Fukuda, Kojima, Murota, Nakata 2000 and Kim,
// Kojima, Mevissen, Yamashita 2011) says that S = sum F_i x_i - F_0 with pattern E is
// positive semidefinite iff S = sum_k E_k' Z_k E_k with Z_k >= 0 supported on C_k. With
// each entry of E assigned to one clique (A_k(x)) and free symmetric U_k on each separator,
//     Z_k(x, U) = A_k(x) - U_k + sum_{children c of k} U_c,
// sums to S(x) for every U, so the block becomes K smaller blocks Z_k(x, U) >= 0 over the
// variables (x, U): an equivalent SDP in the same standard form, with the same optimum.
// The elimination ordering is CHOLMOD's AMD and the clique tree is CHOLMOD's supernodal
// elimination tree; its relaxed amalgamation merges small cliques (clique merging).
#pragma once

#include <string>
#include <vector>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace rampart::sdp::internal {

/// The clique tree of one block, in original (block-local) indices.
struct CliqueTree {
  int block = 0;
  int order = 0;
  std::vector<std::vector<int>> cliques;     ///< sorted indices of each clique
  std::vector<int> parent;                   ///< -1 for a root; parent > child
  std::vector<std::vector<int>> separators;  ///< sorted C_k ∩ C_parent(k)
  std::vector<int> owner_of_column;          ///< per index: the clique that eliminates it
  std::vector<int> position;                 ///< per index: its elimination position
  long long StorageEntries() const;          ///< sum |C_k|^2
  int LargestClique() const;
};

struct ChordalPlan {
  std::vector<CliqueTree> trees;  ///< the blocks to convert (may be empty)
  std::string reason;             ///< why blocks were or were not converted
};

/// Decides which blocks to convert (options.chordal, chordal_min_order, ...).
ChordalPlan PlanChordal(const Problem& problem, const SolverOptions& options);

/// The clique tree of a symmetric pattern (upper-triangle entry list, 0-based, order n).
/// Returns false when CHOLMOD's analysis fails or the tree lacks the running
/// intersection property (then no conversion is made).
bool BuildCliqueTree(int n, const std::vector<std::pair<int, int>>& upper, CliqueTree* tree);

/// Solves `problem` through its conversion (plan.trees nonempty) and maps the solution back:
/// x the first m coordinates, X = sum F_i x_i - F_0 on converted blocks, Y a positive
/// semidefinite completion of the clique blocks' duals along the clique tree.
SolverSummary SolveChordal(const Problem& problem, const SolverOptions& options,
                           const ChordalPlan& plan, Solution* solution);

}  // namespace rampart::sdp::internal
