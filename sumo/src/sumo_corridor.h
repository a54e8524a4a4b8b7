// The corridor of a SUMO network, internal to rampart::sumo (sumo_import.cc): the
// drivable edges, the mainline, cells and ramps, and SUMO's interval data
// (docs/sumo.md, "Importing a SUMO network").
#pragma once

#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "rampart/sumo/sumo_import.h"

namespace rampart::model::sumo_corridor {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The network: drivable edges and their connections.
struct Edge {
  std::string id, from, to;
  int lanes = 0;
  double length = 0.0, speed = 0.0;
  int line = 0;
};

struct Net {
  std::map<std::string, Edge> edges;
  std::map<std::string, std::set<std::string>> succ, pred;
};

/// The drivable (passenger) edges of a SUMO .net.xml and their connections.
Net ReadNet(const std::string& path);

// The corridor: cells on the mainline, ramps as chains of edges.
struct Piece {
  std::string edge;
  double fraction = 1.0;  // of the edge inside the cell
};
struct Cell {
  std::vector<Piece> pieces;
  double length = 0.0;
  int lanes = 1;
  double start = 0.0;  // position along the mainline [m]
};
struct Ramp {
  std::vector<std::string> edges;  // in driving order
  double length = 0.0;
  int section = 0;   // 0-based cell it merges into / leaves from
  int cut = 0;       // mainline edge index of the merge (first edge after) / diverge (first after)
};

struct Corridor {
  std::vector<std::string> mainline;
  std::vector<double> offset;  // start position of each mainline edge
  std::vector<Cell> cells;
  std::vector<Ramp> on, off;
  double free_flow_speed = 0.0;
};

/// The mainline (given or the source-to-sink path of largest lane-metres), its cells and ramps.
Corridor BuildCorridor(const Net& net, const SumoImportOptions& options, SumoImportSummary* summary);

// Interval data (edgeData, detectors): a common period on the step grid.
/// t is a multiple of T (relative tolerance 1e-6).
bool OnGrid(double t, double T);
struct EdgeInterval {
  double begin = 0.0, end = 0.0;
  std::map<std::string, std::map<std::string, double>> edges;  // edge -> attribute -> value
};

/// The edgeData intervals of a SUMO meandata output, contiguous, of one period on the grid.
std::vector<EdgeInterval> ReadEdgeData(const std::string& path, double T);
/// An attribute of an edge in an interval (0 when SUMO left the edge out: no traffic).
double Get(const EdgeInterval& interval, const std::string& edge, const char* attr);

// Detectors: E1 loops and E2 lane areas, mapped to cells by position and lane.
struct Detector {
  std::string id, lane, edge, kind;  // kind "E1" or "E2"
  int lane_index = 0;
  double pos = 0.0, length = 0.0;    // position along its edge; E2 length
  std::string output;                // resolved output file
  int state = -1;                    // rampart state it measures
  int line = 0;
};

struct Reading {
  double begin = 0.0, end = 0.0, value = kNaN;  // value: per-lane density [veh/m]
};

}  // namespace rampart::model::sumo_corridor
