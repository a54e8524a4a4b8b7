// The largest certified sub-region (include/rampart/design/largest_region.h,
// docs/lmi-derivations.md "The largest certified sub-region").
#include "rampart/design/largest_region.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "design_detail.h"

namespace rampart::design {
namespace {

bool BranchReadsState(const model::Branch& b, int j) {
  for (const auto& [k, c] : b.x_coeffs)
    if (k == j && c != 0.0) return true;
  return false;
}

int AllowedBranchCount(const model::MinGraph& g, const model::Region& r, int v) {
  int count = 0;
  for (int b = 0; b < static_cast<int>(g.nodes[v].branches.size()); ++b)
    count += std::isfinite(g.nodes[v].branches[b].constant) && detail::Allowed(r, v, b) ? 1 : 0;
  return count;
}

// The branch that witness w uses and the region can lose: first a node that reads x_j
// with an active branch that does not (the reason x_j is not read), then any node whose
// value depends on x_j; never a free-flow branch (index 0) nor a node's last allowed one.
bool BranchToForbid(const model::MinGraph& g, const model::Region& r, const DecouplingWitness& w, int* node,
                    int* branch) {
  const int j = w.state, nn = g.NumNodes();
  std::vector<char> depends(nn, 0);
  for (int v = 0; v < nn; ++v)
    for (const model::Branch& b : g.nodes[v].branches) {
      if (!std::isfinite(b.constant)) continue;
      depends[v] |= BranchReadsState(b, j);
      for (const auto& [k, c] : b.node_coeffs) depends[v] |= (depends[k] && c != 0.0);
    }
  for (int pass = 0; pass < 2; ++pass)
    for (int v = 0; v < nn; ++v) {
      const int b = w.regime.active[v];
      if (b == 0 || AllowedBranchCount(g, r, v) <= 1 || !detail::Allowed(r, v, b)) continue;
      bool reads = false;
      for (const model::Branch& br : g.nodes[v].branches) reads = reads || BranchReadsState(br, j);
      const bool candidate = pass == 0 ? reads && !BranchReadsState(g.nodes[v].branches[b], j) : depends[v];
      if (!candidate) continue;
      *node = v;
      *branch = b;
      return true;
    }
  return false;
}

void SetAllowed(model::Region* r, const model::MinGraph& g, int v, int b, bool allowed) {
  if (r->allowed.empty()) {
    r->allowed.assign(g.NumNodes(), {});
    for (int k = 0; k < g.NumNodes(); ++k) r->allowed[k].assign(g.nodes[k].branches.size(), true);
  }
  r->allowed[v][b] = allowed;
}

// The shared state of one FindLargestRegion call: the stages are member functions.
struct LargestRegionRun {
  const DesignContext& context;
  const DesignRequest& request;
  const LargestRegionOptions& options;
  const model::ActmModel model;
  const model::MinGraph graph;
  std::vector<int> unmeasured;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  LargestRegionSummary s;

  LargestRegionRun(const DesignContext& c, const DesignRequest& r, const LargestRegionOptions& o)
      : context(c), request(r), options(o), model(c.scenario.network), graph(model.BuildMinGraph(c.inputs)) {
    const model::SensorLayout layout = r.sensors ? *r.sensors : c.scenario.sensors;
    layout.Validate(c.scenario.network, r.sensors ? "--sensors" : c.scenario.source);
    unmeasured = layout.UnmeasuredStates(c.scenario.network);
  }
  double Elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  bool OutOfTime() const { return options.time_limit_seconds > 0.0 && Elapsed() > options.time_limit_seconds; }
  double Left() const { return options.time_limit_seconds > 0.0 ? std::max(1e-3, options.time_limit_seconds - Elapsed()) : 0.0; }
  void Say(const std::string& line) const {
    if (options.progress) options.progress(line);
  }
  std::string BranchName(int v, int b) const {
    const model::Branch& br = graph.nodes[v].branches[b];
    return fmt::format("{} [{}]", br.description, model::ToString(br.kind));
  }

  // Witnesses on r, `first` searched first; at most `max_witnesses`. `sampled` (optional)
  // gets the states the enumeration could not decide (sampled, or stopped by the limit).
  std::vector<DecouplingWitness> Witnesses(const model::Region& r, int first, int max_witnesses,
                                           std::vector<int>* sampled = nullptr) {
    WitnessSearchOptions wo = request.witness_options;
    wo.progress = {};
    wo.max_witnesses = max_witnesses;
    if (options.time_limit_seconds > 0.0) wo.time_limit_seconds = Left();
    std::vector<int> order = unmeasured;
    const auto it = std::find(order.begin(), order.end(), first);
    if (it != order.end()) std::rotate(order.begin(), it, it + 1);
    ++s.witness_searches;
    std::vector<StateWitnessSearch> report;
    std::vector<DecouplingWitness> found = FindDecouplingWitnesses(model, context.inputs, r, order, wo, &report);
    if (sampled) {
      sampled->clear();
      for (const StateWitnessSearch& st : report)
        if (st.outcome == WitnessOutcome::kNotExhaustive || st.outcome == WitnessOutcome::kNotDecided)
          sampled->push_back(st.state);
    }
    return found;
  }

  void Forbid(model::Region* r, int v, int b, int state, const std::string& why) {
    SetAllowed(r, graph, v, b, false);
    ForbiddenBranch f;
    f.node = v;
    f.branch = b;
    f.node_name = graph.nodes[v].name;
    f.branch_name = BranchName(v, b);
    f.forced_by_state = state;
    f.forced_by = why;
    s.forbidden.push_back(f);
    Say(fmt::format("largest region:   forbid {} = {} ({} at {})", f.node_name, f.branch_name, why,
                    context.scenario.network.StateName(state)));
  }

  // Stage 2b, when no witness is left and the design refuses: forbid every remaining branch
  // through which an unmeasured density can go unread (the active branch of a node that
  // reads it does not). Returns the number forbidden.
  int ForbidUnreadBranches(model::Region* r) {
    int count = 0;
    for (int j : unmeasured)
      for (int v = 0; v < graph.NumNodes(); ++v) {
        bool reads = false;
        for (const model::Branch& br : graph.nodes[v].branches) reads = reads || BranchReadsState(br, j);
        if (!reads) continue;
        for (int b = 1; b < static_cast<int>(graph.nodes[v].branches.size()); ++b) {
          const model::Branch& br = graph.nodes[v].branches[b];
          if (!std::isfinite(br.constant) || !detail::Allowed(*r, v, b) || BranchReadsState(br, j) ||
              AllowedBranchCount(graph, *r, v) <= 1)
            continue;
          Forbid(r, v, b, j, "no witness left and the design refused: a branch that leaves the density unread");
          ++count;
        }
      }
    *r = TightenForProfile(*r, model, context);
    return count;
  }

  DesignOutcome Design(const model::Region& r) {
    DesignRequest q = request;
    q.region = r;
    q.find_witnesses = false;
    q.progress = {};
    if (options.time_limit_seconds > 0.0) q.time_limit_seconds = Left();
    ++s.designs;
    return RunDesign(context, q);
  }

  // Stage 1: forbid the branches the witnesses use until none is left. False when the
  // search ended (status and message set).
  bool RemoveWitnessBranches(model::Region* r) {
    for (s.rounds = 1; s.rounds <= options.max_rounds; ++s.rounds) {
      if (OutOfTime()) {
        s.status = LargestRegionSummary::Status::kTimeLimit;
        s.message = fmt::format("the time limit ({} s) ended the removal stage in round {}", options.time_limit_seconds,
                                s.rounds);
        return false;
      }
      const std::vector<DecouplingWitness> found =
          Witnesses(*r, -1, static_cast<int>(unmeasured.size()), &s.sampled_states);
      Say(fmt::format("largest region: round {}: {} witness(es), {} branch(es) forbidden so far, {:.1f} s", s.rounds,
                      found.size(), s.forbidden.size(), Elapsed()));
      if (found.empty()) return true;
      for (const DecouplingWitness& w : found) {
        int v = -1, b = -1;
        if (!BranchToForbid(graph, *r, w, &v, &b)) {
          s.status = LargestRegionSummary::Status::kNoRestriction;
          s.message = fmt::format("the witness for {} ({}) uses no branch the region can lose", context.scenario.network.StateName(w.state), w.kind);
          return false;
        }
        if (!detail::Allowed(*r, v, b)) continue;  // forbidden already for an earlier witness of this round
        Forbid(r, v, b, w.state, w.kind);
      }
      *r = TightenForProfile(*r, model, context);
    }
    s.status = LargestRegionSummary::Status::kNoRestriction;
    s.message = fmt::format("witnesses left after {} rounds", options.max_rounds);
    return false;
  }

  // Stage 3: allow each forbidden branch back; keep it when the region still certifies.
  void RestoreBranches(model::Region* r) {
    std::vector<ForbiddenBranch> kept;
    for (size_t i = 0; i < s.forbidden.size(); ++i) {
      ForbiddenBranch f = s.forbidden[i];
      if (OutOfTime()) {
        for (size_t k = i; k < s.forbidden.size(); ++k) kept.push_back(s.forbidden[k]);
        s.message = fmt::format("the time limit ({} s) ended the maximality stage: {} branch(es) not tested",
                                options.time_limit_seconds, s.forbidden.size() - i);
        s.forbidden = kept;
        return;
      }
      model::Region wider = *r;
      SetAllowed(&wider, graph, f.node, f.branch, true);
      wider = TightenForProfile(wider, model, context);
      f.tested = true;
      const std::vector<DecouplingWitness> w = Witnesses(wider, f.forced_by_state, 1);
      if (!w.empty()) {
        f.proved_by_witness = true;
        f.reason = fmt::format("allowed back, {} has a witness ({})", context.scenario.network.StateName(w.front().state),
                               w.front().kind);
      } else {
        DesignOutcome o = Design(wider);
        if (o.summary.is_certified()) {
          Say(fmt::format("largest region: {} = {} allowed back: still certified (mu = {:.6g}), {:.1f} s", f.node_name,
                          f.branch_name, o.gains.mu, Elapsed()));
          *r = wider;
          s.outcome = std::move(o);
          s.restored.push_back(f);
          continue;
        }
        f.reason = fmt::format("allowed back, no witness, but the design ends {}", ToString(o.summary.status));
      }
      Say(fmt::format("largest region: {} = {}: stays forbidden ({}), {:.1f} s", f.node_name, f.branch_name, f.reason,
                      Elapsed()));
      kept.push_back(f);
    }
    s.forbidden = kept;
    s.maximal = true;
  }
};

}  // namespace

model::Region TightenForProfile(const model::Region& region, const model::ActmModel& model,
                                const DesignContext& context) {
  model::Region out = region;
  const model::JacobianEnclosure enc = model.EncloseJacobian(region, context.inputs);
  if (enc.region_empty || enc.possibly_active.empty()) return out;
  out.allowed = enc.possibly_active;
  AddBranchesActiveOverProfile(region, model, context, &out.allowed);
  return out;
}

std::string ToString(LargestRegionSummary::Status s) {
  switch (s) {
    case LargestRegionSummary::Status::kCertified: return "certified";
    case LargestRegionSummary::Status::kNotCertified: return "not certified";
    case LargestRegionSummary::Status::kNoRestriction: return "no restriction left";
    case LargestRegionSummary::Status::kTimeLimit: return "time limit";
  }
  return "unknown";
}

std::string LargestRegionSummary::FullReport() const {
  std::string out = fmt::format(
      "largest region: {} ({} removal round(s), {} witness search(es), {} design(s), {:.1f} s){}\n", ToString(status),
      rounds, witness_searches, designs, seconds, message.empty() ? "" : ": " + message);
  if (!sampled_states.empty()) {
    out += "  the last removal round's witness search could not enumerate the regimes of state(s)";
    for (int j : sampled_states) out += fmt::format(" {}", j + 1);
    out += " (sampled: no proof that they have no witness)\n";
  }
  out += fmt::format("  {} branch(es) forbidden{}:\n", forbidden.size(),
                     maximal ? " (inclusion-maximal: every one tested)" : "");
  for (const ForbiddenBranch& f : forbidden)
    out += fmt::format("    {} = {}; removed for state {}: {}; {}\n", f.node_name, f.branch_name,
                       f.forced_by_state + 1, f.forced_by, f.tested ? f.reason : std::string("not tested"));
  for (const ForbiddenBranch& f : restored)
    out += fmt::format("  allowed back (still certified): {} = {}\n", f.node_name, f.branch_name);
  return out;
}

LargestRegionSummary FindLargestRegion(const DesignContext& context, const DesignRequest& request,
                                       const LargestRegionOptions& options) {
  LargestRegionRun run(context, request, options);
  LargestRegionSummary& s = run.s;
  model::Region r = TightenForProfile(request.region, run.model, context);
  r.name = fmt::format("largest certified sub-region of '{}'", request.region.name);
  auto finish = [&]() {
    s.region = r;
    s.seconds = run.Elapsed();
    return s;
  };
  if (!run.RemoveWitnessBranches(&r)) return finish();
  s.outcome = run.Design(r);
  run.Say(fmt::format("largest region: witness-free after {} round(s), {} branch(es) forbidden: {}, {:.1f} s", s.rounds,
                      s.forbidden.size(), ToString(s.outcome.summary.status), run.Elapsed()));
  if (!s.outcome.summary.is_certified() && !run.OutOfTime() && run.ForbidUnreadBranches(&r) > 0) {
    s.outcome = run.Design(r);
    run.Say(fmt::format("largest region: every branch that leaves an unmeasured density unread forbidden ({} in all): "
                        "{}, {:.1f} s",
                        s.forbidden.size(), ToString(s.outcome.summary.status), run.Elapsed()));
  }
  if (!s.outcome.summary.is_certified()) {
    s.status = LargestRegionSummary::Status::kNotCertified;
    s.message = "no witness is left but the design ends " + ToString(s.outcome.summary.status);
    return finish();
  }
  s.status = LargestRegionSummary::Status::kCertified;
  run.RestoreBranches(&r);
  return finish();
}

}  // namespace rampart::design
