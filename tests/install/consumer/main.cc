// A tiny program built against the installed rampart: steps the paper's case
// study once and solves a 1-variable SDP, and fails loudly if either is wrong.
#include <cmath>
#include <cstdio>

#include "rampart/model/actm.h"
#include "rampart/model/scenario.h"
#include "rampart/sdp/solver.h"

int main() {
  const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  rampart::model::ActmModel model(scenario.network);
  if (model.num_states() != 30) {
    std::printf("expected 30 states, got %d\n", model.num_states());
    return 1;
  }
  // min x s.t. [x] - [1] >= 0 (a 1x1 block): optimum x = 1.
  rampart::sdp::Problem problem;
  problem.blocks = {{rampart::sdp::BlockType::kSymmetric, 1}};
  problem.c = Eigen::VectorXd::Ones(1);
  problem.constraint_matrices = {{{0, 0, 0, 1.0}}, {{0, 0, 0, 1.0}}};
  rampart::sdp::Solution solution;
  const auto summary = rampart::sdp::Solve(problem, rampart::sdp::SolverOptions(), &solution);
  if (!summary.IsSolved() || std::abs(solution.x[0] - 1.0) > 1e-6) {
    std::printf("SDP not solved: %s\n", summary.BriefReport().c_str());
    return 1;
  }
  std::printf("consumer ok: n = %d, x = %.8f\n", model.num_states(), solution.x[0]);
  return 0;
}
