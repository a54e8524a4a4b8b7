// A point loop's occupancy as a density, with the standing-queue cap (docs/decisions.md,
// "A loop under a standing queue reads the jam density"): one rule for every reader of
// occupancies (the SUMO bridge, import sumo, import stations, estimate's measurement CSV).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace rampart::model {

/// One loop's density [veh/m] from its occupancy (percent of the interval a vehicle is
/// over the point): occupancy / (100 L_eff), at most 1 / jam_spacing_m. In moving traffic
/// occupancy / L_eff is the density; in a standing queue a point loop reads 100 % while a
/// vehicle stands on it, which over L_eff would be 1 / L_eff (0.2 veh/m for a 5 m car),
/// while the queue holds one vehicle per vehicle length plus standstill gap (SUMO's default
/// car: 5 m + minGap 2.5 m = 7.5 m, 0.133 veh/m; docs/sumo.md, "Conversion").
inline double LoopDensity(double occupancy_percent, double effective_vehicle_length_m, double jam_spacing_m) {
  return std::min(occupancy_percent / (100.0 * effective_vehicle_length_m), 1.0 / jam_spacing_m);
}

/// Whether LoopDensity capped this occupancy.
inline bool LoopSaturated(double occupancy_percent, double effective_vehicle_length_m, double jam_spacing_m) {
  return occupancy_percent / (100.0 * effective_vehicle_length_m) > 1.0 / jam_spacing_m;
}

/// The options of LoopDensity as every reader of occupancies checks them: L_eff positive and
/// finite, the jam spacing finite and at least L_eff (a queue cannot hold vehicles closer
/// than their length). False with a message naming the option (--effective-vehicle-length,
/// --jam-spacing) and what was expected.
inline bool LoopOptionsValid(double effective_vehicle_length_m, double jam_spacing_m, std::string* error) {
  if (!(effective_vehicle_length_m > 0.0) || !std::isfinite(effective_vehicle_length_m)) {
    if (error) *error = fmt::format("--effective-vehicle-length: expected > 0 m, got {}", effective_vehicle_length_m);
    return false;
  }
  if (!(jam_spacing_m >= effective_vehicle_length_m) || !std::isfinite(jam_spacing_m)) {
    if (error)
      *error = fmt::format("--jam-spacing: expected a finite spacing of at least --effective-vehicle-length ({} m), got {}",
                           effective_vehicle_length_m, jam_spacing_m);
    return false;
  }
  return true;
}

}  // namespace rampart::model
