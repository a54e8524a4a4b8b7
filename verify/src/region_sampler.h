// Internal to rampart::verify: states drawn inside a certificate's region at one step's
// inputs, the initial states and estimates of the randomized runs (docs/verification.md,
// "Randomized L-infinity runs", "Initial states in the region").
#pragma once

#include <Eigen/Core>
#include <string>

#include "rampart/model/actm.h"
#include "rampart/model/random.h"

namespace rampart::verify::detail {

/// Draws *z (size n) in `region` at the inputs `graph` was built for (BuildMinGraph or
/// UpdateMinGraph). Uniform rejection in the box first; then points on random rays from an
/// anchor in the region; when no anchor off the box's lower corner is in the region, the
/// corner itself, with the coordinates the region pins to it (a face of the box, e.g. an
/// on-ramp whose merge share xi is 0) held there. Every draw is checked. False when no state
/// of the region was found. `values` and `regime` are workspaces.
bool DrawStateInRegion(const model::Region& region, const model::MinGraph& graph,
                       model::Random& rng, Eigen::VectorXd* z, Eigen::VectorXd* values,
                       model::Regime* regime);

/// Why DrawStateInRegion found no state: the first node whose active branch at the box's
/// lower corner the region does not allow, and, when the region is a down-set of its box
/// (RegionIsDownSet), that it is empty at these inputs.
std::string NoStateInRegionMessage(const model::Region& region, const model::MinGraph& graph);

/// True when the region holds every state below one of its states inside its box (so it is
/// empty exactly when its lower corner is not in it): every node restricted to its free-flow
/// branch, which rises with x, while every other branch falls (checked on the graph's
/// coefficients; the uncongested region of the ACTM is one).
bool RegionIsDownSet(const model::Region& region, const model::MinGraph& graph);

}  // namespace rampart::verify::detail
