// The corridor of a SUMO network (sumo_corridor.h, docs/sumo.md "Importing a SUMO network").
#include "sumo_corridor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "rampart/model/input_error.h"
#include "sumo_xml.h"

namespace rampart::model::sumo_corridor {
// ---------------------------------------------------------------------------
// The network: drivable edges and their connections.

bool PassengerLane(const sumo_xml::Tag& t) {
  auto has = [](const std::string& list, const std::string& word) {
    size_t p = 0;
    while ((p = list.find(word, p)) != std::string::npos) {
      const bool start = p == 0 || list[p - 1] == ' ';
      const bool end = p + word.size() == list.size() || list[p + word.size()] == ' ';
      if (start && end) return true;
      p += word.size();
    }
    return false;
  };
  const auto a = t.attrs.find("allow"), d = t.attrs.find("disallow");
  if (a != t.attrs.end() && !has(a->second, "passenger") && !has(a->second, "all")) return false;
  if (d != t.attrs.end() && (has(d->second, "passenger") || has(d->second, "all"))) return false;
  return true;
}

Net ReadNet(const std::string& path) {
  Net net;
  const std::vector<sumo_xml::Tag> tags = sumo_xml::Scan(sumo_xml::ReadFile(path), path);
  Edge* current = nullptr;
  bool any_edge_tag = false;
  for (const sumo_xml::Tag& t : tags) {
    if (t.name == "edge") {
      any_edge_tag = true;
      current = nullptr;
      const auto f = t.attrs.find("function");
      if (f != t.attrs.end() && f->second != "normal") continue;  // internal, walkingarea, ...
      Edge e;
      e.id = sumo_xml::Text(t, "id", path);
      e.from = t.attrs.count("from") ? t.attrs.at("from") : "";
      e.to = t.attrs.count("to") ? t.attrs.at("to") : "";
      e.line = t.line;
      current = &net.edges.emplace(e.id, e).first->second;
      if (t.self_closing) current = nullptr;
    } else if (t.name == "/edge") {
      current = nullptr;
    } else if (t.name == "lane" && current) {
      if (!PassengerLane(t)) continue;
      ++current->lanes;
      current->length = std::max(current->length, sumo_xml::Number(t, "length", path));
      current->speed = std::max(current->speed, sumo_xml::Number(t, "speed", path));
    } else if (t.name == "connection") {
      const auto f = t.attrs.find("from"), to = t.attrs.find("to");
      if (f == t.attrs.end() || to == t.attrs.end()) continue;
      net.succ[f->second].insert(to->second);
      net.pred[to->second].insert(f->second);
    }
  }
  if (!any_edge_tag)
    throw InputError(path, "<net>", "a SUMO network (netconvert output) with <edge> elements",
                     "no <edge> element");
  for (auto it = net.edges.begin(); it != net.edges.end();)
    it = it->second.lanes == 0 ? net.edges.erase(it) : std::next(it);
  // Keep connections between drivable edges only.
  for (auto* m : {&net.succ, &net.pred}) {
    for (auto it = m->begin(); it != m->end();) {
      if (!net.edges.count(it->first)) {
        it = m->erase(it);
        continue;
      }
      for (auto s = it->second.begin(); s != it->second.end();)
        s = net.edges.count(*s) ? std::next(s) : it->second.erase(s);
      ++it;
    }
  }
  return net;
}

const std::set<std::string>& Of(const std::map<std::string, std::set<std::string>>& m,
                                const std::string& id) {
  static const std::set<std::string> kEmpty;
  const auto it = m.find(id);
  return it == m.end() ? kEmpty : it->second;
}

// The mainline: the source-to-sink path of largest lane-metres (DP on the edge graph).
std::vector<std::string> FindMainline(const Net& net, const std::string& path) {
  std::map<std::string, double> best;
  std::map<std::string, std::string> next;
  std::map<std::string, int> state;  // 1 visiting, 2 done
  std::function<double(const std::string&)> visit = [&](const std::string& id) -> double {
    if (state[id] == 2) return best[id];
    if (state[id] == 1)
      throw InputError(path, fmt::format("<edge id=\"{}\">", id),
                       "a corridor without cycles (or a mainline named with --mainline)",
                       "a cycle through this edge");
    state[id] = 1;
    const Edge& e = net.edges.at(id);
    double tail = 0.0;
    for (const std::string& s : Of(net.succ, id)) {
      const double v = visit(s);
      if (v > tail) {
        tail = v;
        next[id] = s;
      }
    }
    state[id] = 2;
    return best[id] = e.lanes * e.length + tail;
  };
  std::string start;
  double top = 0.0;
  for (const auto& [id, e] : net.edges) {
    if (!Of(net.pred, id).empty()) continue;
    const double v = visit(id);
    if (v > top) {
      top = v;
      start = id;
    }
  }
  if (start.empty())
    throw InputError(path, "<edge>",
                     "a mainline: an edge without predecessors from which a path of edges leads on "
                     "(or --mainline)",
                     net.edges.empty() ? "no drivable edge" : "no edge without predecessors");
  std::vector<std::string> out = {start};
  while (next.count(out.back())) out.push_back(next.at(out.back()));
  return out;
}

// ---------------------------------------------------------------------------
// The corridor: cells on the mainline, ramps as chains of edges.

std::vector<std::string> RampChain(const Net& net, const std::set<std::string>& mainline,
                                   const std::string& first, bool upstream) {
  std::vector<std::string> chain = {first};
  std::set<std::string> seen = {first};
  for (;;) {
    const std::string& cur = upstream ? chain.front() : chain.back();
    const auto& nb = upstream ? Of(net.pred, cur) : Of(net.succ, cur);
    if (nb.size() != 1) break;
    const std::string& cand = *nb.begin();
    const auto& back = upstream ? Of(net.succ, cand) : Of(net.pred, cand);
    if (back.size() != 1 || mainline.count(cand) || seen.count(cand)) break;
    seen.insert(cand);
    if (upstream)
      chain.insert(chain.begin(), cand);
    else
      chain.push_back(cand);
  }
  return chain;
}

namespace {

// Ramps: edges merging into / diverging from the mainline at a node between edges. The
// mainline indices where a ramp cuts it, with 0 and M at the ends.
std::vector<int> FindCorridorRampCuts(const Net& net, const Corridor& c, const std::string& path,
                                      std::vector<std::string>* on_at, std::vector<std::string>* off_at) {
  const int M = static_cast<int>(c.mainline.size());
  std::vector<int> cuts = {0};
  for (int k = 1; k < M; ++k) {
    bool cut = false;
    for (const std::string& p : Of(net.pred, c.mainline[k])) {
      if (p == c.mainline[k - 1]) continue;
      if (!(*on_at)[k].empty())
        throw InputError(path, fmt::format("<edge id=\"{}\">", c.mainline[k]),
                         "at most one on-ramp merging at a node (ACTM: one per section)",
                         fmt::format("'{}' and '{}'", (*on_at)[k], p));
      (*on_at)[k] = p;
      cut = true;
    }
    for (const std::string& s : Of(net.succ, c.mainline[k - 1])) {
      if (s == c.mainline[k]) continue;
      if (!(*off_at)[k].empty())
        throw InputError(path, fmt::format("<edge id=\"{}\">", c.mainline[k - 1]),
                         "at most one off-ramp diverging at a node (ACTM: one per section)",
                         fmt::format("'{}' and '{}'", (*off_at)[k], s));
      (*off_at)[k] = s;
      cut = true;
    }
    if (cut) cuts.push_back(k);
  }
  cuts.push_back(M);
  return cuts;
}

// Cells: each segment between ramp nodes cut into equal cells near the target length.
void CutCorridorCells(const Net& net, const SumoImportOptions& o, const std::vector<int>& cuts, Corridor* corridor,
                      std::map<int, int>* first_cell_at_cut, std::map<int, int>* last_cell_before_cut) {
  Corridor& c = *corridor;
  for (size_t s = 0; s + 1 < cuts.size(); ++s) {
    const int a = cuts[s], b = cuts[s + 1];
    const double len = c.offset[b] - c.offset[a];
    const int count = std::max(1, static_cast<int>(std::lround(len / o.target_cell_length_m)));
    (*first_cell_at_cut)[a] = static_cast<int>(c.cells.size());
    // Equal cells, each inner boundary moved onto an edge boundary within a quarter cell
    // (so an edge is not shared for a sliver).
    std::vector<double> bounds(count + 1);
    for (int q = 0; q <= count; ++q) {
      bounds[q] = c.offset[a] + q * len / count;
      if (q == 0 || q == count) continue;
      for (int k = a + 1; k < b; ++k)
        if (std::fabs(c.offset[k] - bounds[q]) < 0.25 * len / count) bounds[q] = c.offset[k];
    }
    bounds[count] = c.offset[b];
    for (int q = 0; q < count; ++q) {
      Cell cell;
      cell.start = bounds[q];
      const double end = bounds[q + 1];
      cell.length = end - cell.start;
      std::map<int, double> lanes_length;
      for (int k = a; k < b; ++k) {
        const Edge& e = net.edges.at(c.mainline[k]);
        const double overlap = std::min(end, c.offset[k + 1]) - std::max(cell.start, c.offset[k]);
        if (overlap <= 1e-9 * std::max(1.0, e.length)) continue;
        cell.pieces.push_back({e.id, std::min(1.0, overlap / e.length)});
        lanes_length[e.lanes] += overlap;
      }
      // The lane count that covers most of the cell; shorter auxiliary lanes are merged.
      double most = -1.0;
      for (const auto& [l, m] : lanes_length)
        if (m > most) {
          most = m;
          cell.lanes = l;
        }
      c.cells.push_back(cell);
    }
    (*last_cell_before_cut)[b] = static_cast<int>(c.cells.size()) - 1;
  }
}

// What import.json reports of the cells: merged edges and edges shared between cells.
void ReportCorridorCells(const Net& net, const Corridor& c, SumoImportSummary* summary) {
  for (size_t i = 0; i < c.cells.size(); ++i) {
    const Cell& cell = c.cells[i];
    if (cell.pieces.size() > 1) {
      std::string list, lanes;
      for (const Piece& p : cell.pieces) {
        const Edge& e = net.edges.at(p.edge);
        list += (list.empty() ? "" : " + ") + fmt::format("{} ({:.0f} m, {} lanes)", p.edge, p.fraction * e.length, e.lanes);
      }
      summary->merged.push_back(fmt::format("cell {} ({:.1f} m, {} lanes) = {}", i + 1, cell.length, cell.lanes, list));
    }
    for (const Piece& p : cell.pieces)
      if (p.fraction < 1.0 - 1e-9)
        summary->guessed.push_back(fmt::format(
            "cell {} holds {:.0f} % of edge '{}': its vehicles are shared by length (uniform density along the edge)",
            i + 1, 100.0 * p.fraction, p.edge));
  }
}

}  // namespace

Corridor BuildCorridor(const Net& net, const SumoImportOptions& o, SumoImportSummary* summary) {
  const std::string& path = o.net_path;
  Corridor c;
  if (o.mainline.empty()) {
    c.mainline = FindMainline(net, path);
    summary->guessed.push_back(fmt::format(
        "mainline: the source-to-sink path of most lane-metres, {} edges from '{}' to '{}' "
        "(override with --mainline)",
        c.mainline.size(), c.mainline.front(), c.mainline.back()));
  } else {
    c.mainline = o.mainline;
    for (size_t k = 0; k < c.mainline.size(); ++k) {
      if (!net.edges.count(c.mainline[k]))
        throw InputError("--mainline", fmt::format("edge {} '{}'", k + 1, c.mainline[k]),
                         "a drivable edge of " + path, "no such edge");
      if (k > 0 && !Of(net.succ, c.mainline[k - 1]).count(c.mainline[k]))
        throw InputError("--mainline", fmt::format("edge {} '{}'", k + 1, c.mainline[k]),
                         fmt::format("an edge connected from '{}' in {}", c.mainline[k - 1], path),
                         "no connection");
    }
  }
  const std::set<std::string> main_set(c.mainline.begin(), c.mainline.end());
  const int M = static_cast<int>(c.mainline.size());
  c.offset.resize(M + 1, 0.0);
  for (int k = 0; k < M; ++k) c.offset[k + 1] = c.offset[k] + net.edges.at(c.mainline[k]).length;

  std::vector<std::string> on_at(M + 1), off_at(M + 1);
  const std::vector<int> cuts = FindCorridorRampCuts(net, c, path, &on_at, &off_at);
  std::map<int, int> first_cell_at_cut, last_cell_before_cut;
  CutCorridorCells(net, o, cuts, &c, &first_cell_at_cut, &last_cell_before_cut);
  ReportCorridorCells(net, c, summary);
  // A ramp: its chain of edges from the edge at the cut (upstream for an on-ramp).
  auto ramp = [&](const std::string& first, bool upstream, int cut, int section) {
    Ramp r;
    r.edges = RampChain(net, main_set, first, upstream);
    r.cut = cut;
    r.section = section;
    for (const std::string& e : r.edges) r.length += net.edges.at(e).length;
    return r;
  };
  for (int k = 1; k < M; ++k) {
    if (!on_at[k].empty()) c.on.push_back(ramp(on_at[k], true, k, first_cell_at_cut.at(k)));
    if (!off_at[k].empty()) c.off.push_back(ramp(off_at[k], false, k, last_cell_before_cut.at(k)));
  }
  for (const auto* list : {&c.on, &c.off})
    for (const Ramp& r : *list)
      if (r.edges.size() > 1) {
        std::string s;
        for (const std::string& e : r.edges) s += (s.empty() ? "" : " + ") + e;
        summary->merged.push_back(fmt::format("{} of section {} ({:.1f} m) = {}", list == &c.on ? "on-ramp" : "off-ramp",
                                              r.section + 1, r.length, s));
      }
  double vmax = 0.0, vmin = std::numeric_limits<double>::infinity();
  for (const std::string& id : c.mainline) {
    vmax = std::max(vmax, net.edges.at(id).speed);
    vmin = std::min(vmin, net.edges.at(id).speed);
  }
  c.free_flow_speed = vmax;
  if (vmin < vmax)
    summary->warnings.push_back(fmt::format(
        "the mainline's speed limits range from {:.2f} to {:.2f} m/s; the model has one v_f", vmin, vmax));
  return c;
}

// ---------------------------------------------------------------------------
// Interval data (edgeData, detectors): a common period on the step grid.

bool OnGrid(double t, double T) { return std::fabs(t / T - std::round(t / T)) <= 1e-6 * std::max(1.0, t / T); }

std::vector<EdgeInterval> ReadEdgeData(const std::string& path, double T) {
  std::vector<EdgeInterval> out;
  for (const sumo_xml::Tag& t : sumo_xml::Scan(sumo_xml::ReadFile(path), path)) {
    if (t.name == "interval") {
      EdgeInterval iv;
      iv.begin = sumo_xml::Number(t, "begin", path);
      iv.end = sumo_xml::Number(t, "end", path);
      const std::string where = fmt::format("line {}, <interval>", t.line);
      if (!OnGrid(iv.begin, T) || !OnGrid(iv.end - iv.begin, T) || iv.end <= iv.begin)
        throw InputError(path, where, fmt::format("begin and period multiples of T = {} s", T),
                         fmt::format("begin {} end {}", iv.begin, iv.end));
      if (!out.empty()) {
        const double p0 = out.front().end - out.front().begin;
        if (std::fabs(iv.begin - out.back().end) > 1e-6 || std::fabs(iv.end - iv.begin - p0) > 1e-6 * p0) {
          // SUMO's last interval is cut at the end of the run: keep it only when it is full.
          if (std::fabs(iv.begin - out.back().end) <= 1e-6 && iv.end - iv.begin < p0) break;
          throw InputError(path, where, fmt::format("contiguous intervals of one period {} s", p0),
                           fmt::format("begin {} end {} after an interval ending at {}", iv.begin, iv.end,
                                       out.back().end));
        }
      }
      out.push_back(iv);
    } else if (t.name == "edge" && !out.empty()) {
      auto& m = out.back().edges[sumo_xml::Text(t, "id", path)];
      for (const char* a : {"sampledSeconds", "departed", "arrived", "entered", "left", "speed"})
        if (t.attrs.count(a)) m[a] = sumo_xml::Number(t, a, path);
    }
  }
  if (out.empty()) throw InputError(path, "<interval>", "edgeData intervals (SUMO meandata output)", "none");
  return out;
}

double Get(const EdgeInterval& iv, const std::string& edge, const char* attr) {
  const auto e = iv.edges.find(edge);
  if (e == iv.edges.end()) return 0.0;  // SUMO leaves out edges without traffic
  const auto a = e->second.find(attr);
  return a == e->second.end() ? 0.0 : a->second;
}

// ---------------------------------------------------------------------------
// Detectors: E1 loops and E2 lane areas, mapped to cells by position and lane.


}  // namespace rampart::model::sumo_corridor
