// Limits on user input that keep a run inside memory and refuse absurd values
// (docs/file-formats.md "Limits and output paths"). Each is far beyond any real input
// and is stated in the error message that enforces it.
#pragma once

#include <cstdint>
#include <string>

#include "rampart/model/actm.h"

namespace rampart::model {

/// The memory limit on a run's horizon: steps x (states + inputs + split ratios + xi +
/// sensors) values, about 800 MB of doubles for one run's states, inputs and measurements.
inline constexpr std::int64_t kMaxHorizonValues = 100'000'000;

/// The largest flow an input profile may hold [veh/s]: far above any road's capacity
/// (about 0.6 veh/s per lane), so only absurd values (1e308) are refused.
inline constexpr double kMaxFlowVehPerSecond = 1000.0;

/// Flow-density samples per lane: densities at most 1 veh/m (1000 veh/km), flows at most
/// 10 veh/s (36,000 veh/h).
inline constexpr double kMaxSampleDensityVehPerM = 1.0;
inline constexpr double kMaxSampleFlowVehPerS = 10.0;

/// The largest number of steps a run of `network` with `num_sensors` sensors may have:
/// kMaxHorizonValues / (values per step), and at most 100,000,000.
std::int64_t MaxSteps(const Network& network, int num_sensors);

/// Throws rampart::InputError(source, field, ...) unless 1 <= steps <= MaxSteps(...), stating
/// the limit. Called before anything of `steps` columns is allocated.
void CheckSteps(std::int64_t steps, const Network& network, int num_sensors, const std::string& source,
                const std::string& field);

}  // namespace rampart::model
