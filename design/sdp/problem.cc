// Structural validation of the SDPA standard form (include/rampart/sdp/problem.h).
#include "rampart/sdp/problem.h"

#include <cmath>
#include <unordered_set>

#include <fmt/format.h>

namespace rampart::sdp {

bool Problem::IsValid(std::string* error) const {
  auto fail = [error](std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  };
  const int m = num_variables();
  if (blocks.empty()) return fail("problem has no blocks");
  for (size_t b = 0; b < blocks.size(); ++b) {
    if (blocks[b].size <= 0) {
      return fail(fmt::format("block {} has size {}, expected a positive size", b + 1,
                              blocks[b].size));
    }
  }
  for (int i = 0; i < m; ++i) {
    if (!std::isfinite(c[i])) return fail(fmt::format("c[{}] is not finite", i + 1));
  }
  if (static_cast<int>(constraint_matrices.size()) != m + 1) {
    return fail(fmt::format("constraint_matrices has {} matrices, expected m + 1 = {}",
                            constraint_matrices.size(), m + 1));
  }
  std::unordered_set<unsigned long long> seen;
  for (int k = 0; k <= m; ++k) {
    seen.clear();
    for (const Entry& e : constraint_matrices[k]) {
      const std::string where = fmt::format("F_{} entry (block {}, {}, {})", k, e.block + 1,
                                            e.row + 1, e.col + 1);
      if (e.block < 0 || e.block >= static_cast<int>(blocks.size())) {
        return fail(where + ": block index out of range");
      }
      const BlockStructure& s = blocks[e.block];
      if (e.row < 0 || e.col < 0 || e.row >= s.size || e.col >= s.size) {
        return fail(where + fmt::format(": index outside the block of order {}", s.size));
      }
      if (e.row > e.col) return fail(where + ": expected the upper triangle (row <= col)");
      if (s.type == BlockType::kDiagonal && e.row != e.col) {
        return fail(where + ": off-diagonal entry in a diagonal block");
      }
      if (!std::isfinite(e.value)) return fail(where + ": value is not finite");
      const unsigned long long key =
          (static_cast<unsigned long long>(e.block) << 42) ^
          (static_cast<unsigned long long>(e.row) << 21) ^ static_cast<unsigned long long>(e.col);
      if (!seen.insert(key).second) return fail(where + ": duplicate entry");
    }
  }
  return true;
}

}  // namespace rampart::sdp
