// The problem data a gain file stores, taken from the observer problem it was designed on.
#pragma once

#include "rampart/design/theorem_one.h"
#include "rampart/model/gain_file.h"

namespace rampart::design {

/// Stores the problem data a gain file carries: A, C, Bw, Dw, Z and, with `with_structure`
/// (the multiplier formulation), d's multiplier structure (a_eff, d_free, branch_a,
/// branch_b, multiplier names).
void StoreProblemData(const ObserverProblem& d, bool with_structure, model::GainFile* gains);

}  // namespace rampart::design
