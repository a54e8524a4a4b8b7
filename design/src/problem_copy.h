// Internal to rampart::design: copies between an observer problem, a gain file and its
// regime classes (the matrices and the multiplier structure each stores).
#pragma once

#include "rampart/design/theorem_one.h"

namespace rampart::design::detail {

/// C, Bw, Dw and Z, the matrices an observer problem and a gain file share besides A,
/// copied either way (ObserverProblem, GainFile).
template <class From, class To>
void CopyOutputAndDisturbanceMatrices(const From& from, To* to) {
  to->C = from.C;
  to->Bw = from.Bw;
  to->Dw = from.Dw;
  to->Z = from.Z;
}

/// The multiplier structure a gain file or one of its regime classes stores.
template <class Stored>
MultiplierStructure StoredStructureOf(const Stored& stored) {
  MultiplierStructure s;
  s.a_eff = stored.a_eff;
  s.d_free = stored.d_free;
  s.branch_a = stored.branch_a;
  s.branch_b = stored.branch_b;
  s.names = stored.multiplier_names;
  return s;
}

/// Stores a multiplier structure into a gain file or one of its regime classes.
template <class Stored>
void StoreStructure(const MultiplierStructure& s, Stored* stored) {
  stored->a_eff = s.a_eff;
  stored->d_free = s.d_free;
  stored->branch_a = s.branch_a;
  stored->branch_b = s.branch_b;
  stored->multiplier_names = s.names;
}

}  // namespace rampart::design::detail
