// The request most design and verify tests start from: the multiplier formulation on a
// region made for the context's profile ("uncongested" unless told), at the default rate.
// A test sets what else it needs (switched classes, weights, witnesses).
#pragma once

#include <string>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"

namespace rampart::testing {

inline design::DesignRequest MultiplierRequest(const design::DesignContext& context,
                                               const std::string& region = "uncongested") {
  design::DesignRequest r;
  r.design.formulation = design::Formulation::kMultiplier;
  r.region = design::MakeRegionForProfile(region, model::ActmModel(context.scenario.network), context);
  return r;
}

}  // namespace rampart::testing
