// The design's names for the disturbance weights from a training run, which live in
// rampart::model (include/rampart/model/noise_weights.h) because the gain-file format
// below design records them.
#pragma once

#include "rampart/model/noise_weights.h"

namespace rampart::design {
using model::EstimateNoiseWeights;
using model::NoiseWeightOptions;
using model::NoiseWeights;
using model::NoiseWeightsFromProtocol;
}  // namespace rampart::design
