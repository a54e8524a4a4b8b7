// One design or certification request end to end: scenario + layout + region ->
// certified gain file, or a refutation with its reasons (docs/cli.md "design", "certify").
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/design/search.h"
#include "rampart/design/switched.h"
#include "rampart/design/witness.h"

namespace rampart::design {

/// A further regime class of a switched request, resolved by the caller like `region`.
struct ClassRegion {
  std::string spec;      ///< how the caller named it: "full", "uncongested" or a region file
  model::Region region;  ///< MakeRegionForProfile(spec, ...)
};

/// Typed data only: the caller reads the files (a region file, an A matrix file) once,
/// at the edge; RunDesign and the greedy rounds do no file I/O.
struct DesignRequest {
  std::optional<model::SensorLayout> sensors;  ///< the layout; none: the scenario's
  /// The region, made for the scenario's profile (MakeRegionForProfile).
  model::Region region;
  ProblemOptions problem;  ///< an A from a file travels as problem.a.matrix
  DesignOptions design;
  bool search = false;
  SearchOptions search_options;
  bool find_witnesses = true;
  WitnessSearchOptions witness_options;
  /// Switched formulation (docs/lmi-derivations.md, "switched"): class 0 is `region` at
  /// design.alpha without growth; `classes` are the further regime classes, each at the
  /// rate of `class_alphas` (default 0) with a growth slack. Empty: the single-region
  /// formulations.
  bool switched = false;
  std::vector<ClassRegion> classes;
  std::vector<double> class_alphas;
  SwitchedOptions switched_options;
  /// Grouped disturbance (switched_options.disturbance_groups other than "single") without a
  /// given channel_scale: "protocol" measures each channel's scale on the scenario's training
  /// run (model::DisturbanceChannelRms), "equal" weighs every channel alike.
  std::string disturbance_scale = "protocol";
  /// Wall-clock limit of the request (<= 0: none): the SDP solve gets it, the witness
  /// search what remains; states the search did not decide are named in the refutation.
  double time_limit_seconds = 0.0;
  /// Progress lines of long work (stages, witness search); may be empty.
  std::function<void(const std::string&)> progress;
};

struct DesignOutcome {
  model::SensorLayout layout;
  std::vector<int> measured_states;
  model::Region region;
  ProblemInfo info;
  DesignSummary summary;
  std::optional<SearchSummary> search;
  CompiledLmiProgram program;      ///< the final program solved (for --export-sdpa)
  GainFile gains;                  ///< valid when summary.is_certified()
  UndetectableMode undetectable;   ///< Lipschitz formulations
  std::vector<DecouplingWitness> witnesses;
  std::vector<StateWitnessSearch> witness_search;  ///< one per unmeasured state
  std::vector<std::string> warnings;
  /// Plain-words reason when not certified (the first paragraph is the headline):
  /// FormatRefutation(*this), set by RunDesign.
  std::string refutation;

  // What the refutation names, set by RunDesign when not certified:
  model::Network network;                   ///< the scenario's (state names)
  std::string formulation_name;             ///< "printed", "derived", "multiplier" or "switched"
  double alpha = 0.0;                       ///< the rate asked for
  bool witnesses_searched = false;          ///< request.find_witnesses
  std::string witness_region;               ///< the region the witness search ran on
  int witness_samples = 0;                  ///< request.witness_options.samples
  bool witness_exhaustive = true;           ///< request.witness_options.exhaustive
  double witness_time_limit_seconds = 0.0;  ///< the limit named when it ended the search
};

/// The refutation and witness text of an outcome that is not certified (empty when it
/// is): the headline (the solver's infeasibility certificate, a failed recheck or no
/// conclusion), then what the witness search established.
std::string FormatRefutation(const DesignOutcome& outcome);

/// Runs the request. Throws rampart::InputError for bad input; numerical outcomes are
/// in the summary.
DesignOutcome RunDesign(const DesignContext& context, const DesignRequest& request);

/// `certify --greedy`: RunDesign, then while refuted and fewer than `max_rounds` rounds
/// ran, add the sensors of every decoupled state found (each one is necessary) or, with no
/// witness left, the first unmeasured state, and run again. `added` (optional) receives
/// the states added, in order; `on_add(round, state)` is called for each (1-based round).
DesignOutcome RunGreedyDesign(const DesignContext& context, DesignRequest request, int max_rounds,
                              std::vector<int>* added = nullptr,
                              const std::function<void(int round, int state)>& on_add = {});

}  // namespace rampart::design
