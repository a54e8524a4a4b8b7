// Scenario and report files number sections, ramps and sensors from 1; the model from 0.
#pragma once

#include <vector>

namespace rampart::model {

/// The 1-based numbers of 0-based indices, as scenario files write them.
inline std::vector<int> OneBased(const std::vector<int>& indices) {
  std::vector<int> out;
  out.reserve(indices.size());
  for (int i : indices) out.push_back(i + 1);
  return out;
}

}  // namespace rampart::model
