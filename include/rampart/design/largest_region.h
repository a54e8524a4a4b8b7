// The largest sub-region of a region on which a sensor layout certifies, found by
// removing exactly the branches that decoupling witnesses use, then putting back every
// branch whose return still certifies (docs/lmi-derivations.md, "The largest certified
// sub-region"; `rampart certify --largest-region FILE`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rampart/design/certify.h"

namespace rampart::design {

struct LargestRegionOptions {
  /// Wall-clock limit of the whole procedure (<= 0: none). When it ends the removal
  /// stage, no region is returned; when it ends the maximality stage, the certified
  /// region found so far is returned with the branches not tested named.
  double time_limit_seconds = 0.0;
  /// Removal rounds at most (each forbids at least one branch).
  int max_rounds = 200;
  /// Progress lines (one per round and per branch tested); may be empty.
  std::function<void(const std::string&)> progress;
};

/// A branch of a min node that the region returned does not allow, and why.
struct ForbiddenBranch {
  int node = -1;
  int branch = -1;
  std::string node_name;    ///< as the model names it ("o_3 (outflow of section 3)")
  std::string branch_name;  ///< its description and kind
  int forced_by_state = -1; ///< the unmeasured state whose witness removed it (0-based)
  std::string forced_by;    ///< that witness's kind ("queue tail", ...)
  /// Why it stays forbidden, from the maximality stage: allowing it back (with every
  /// other branch of the final region) gives a region with a decoupling witness (a proof
  /// that no certificate exists there), or one on which the SDP is infeasible or fails.
  std::string reason;
  bool proved_by_witness = false;  ///< the reason is a verified witness
  bool tested = false;             ///< the maximality stage tested it (false: time limit)
};

struct LargestRegionSummary {
  enum class Status {
    kCertified,        ///< `outcome` certifies on `region`
    kNotCertified,     ///< no witness is left but the design does not certify (outcome says why)
    kNoRestriction,    ///< a witness uses only branches that cannot be removed
    kTimeLimit,        ///< the limit ended the removal stage
  };
  Status status = Status::kNotCertified;
  model::Region region;                   ///< the region found (tightened like a loaded region file)
  DesignOutcome outcome;                  ///< the design on `region` (certified when status is kCertified)
  std::vector<ForbiddenBranch> forbidden; ///< the branches of the start region that `region` does not allow
  std::vector<ForbiddenBranch> restored;  ///< forbidden by a witness, then allowed back (the region still certifies)
  int rounds = 0;                         ///< removal rounds
  int designs = 0;                        ///< SDP designs run
  int witness_searches = 0;
  /// States (0-based) whose regimes the last removal round could not enumerate (sampled or
  /// stopped by the limit): for them "no witness" is not proved.
  std::vector<int> sampled_states;
  bool maximal = false;                   ///< every forbidden branch was tested (inclusion-maximal)
  double seconds = 0.0;
  std::string message;                    ///< what ended the search, in words
  [[nodiscard]] bool is_certified() const { return status == Status::kCertified; }
  /// The procedure's result: region, each forbidden branch and its reason, counts, time.
  std::string FullReport() const;
};
std::string ToString(LargestRegionSummary::Status s);

/// The procedure (docs/lmi-derivations.md, "The largest certified sub-region"), on
/// request.region with request.sensors (or the scenario's) and request's formulation:
///  1. removal: while the exhaustive witness search finds witnesses on the region, forbid
///     for each one the branch it uses: the active branch, other than the free-flow one, of
///     a node that reads the decoupled density but whose active branch does not;
///  2. design on the witness-free region; if it does not certify, forbid every branch through
///     which an unmeasured density can go unread (never a free-flow one) and design again;
///     if that does not certify either, stop (kNotCertified);
///  3. maximality: allow each forbidden branch back in turn, keep it when the region then
///     has no witness and certifies.
/// The box is never changed. Throws rampart::InputError for bad input.
LargestRegionSummary FindLargestRegion(const DesignContext& context, const DesignRequest& request,
                                       const LargestRegionOptions& options = {});

/// `region` restricted to the branches that can be active on its box at the nominal step
/// or at some step of the context's profile: exactly what MakeRegionForProfile gives for a
/// region file holding `region`'s table.
model::Region TightenForProfile(const model::Region& region, const model::ActmModel& model,
                                const DesignContext& context);

}  // namespace rampart::design
