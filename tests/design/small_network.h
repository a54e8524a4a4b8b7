// The N = 3 network (one on-ramp and one off-ramp on section 2) and the inputs that
// the design tests share: paper's fundamental diagram, l = 200 m, T = 1 s.
#pragma once

#include <Eigen/Core>

#include "rampart/model/actm.h"

namespace rampart::testing {

inline model::Network SmallNetwork() {
  model::Network net;
  net.num_sections = 3;
  net.on_ramp_sections = {1};
  net.off_ramp_sections = {1};
  return net;
}

inline model::StepInputs SmallInputs(const model::Network& net) {
  model::StepInputs in;
  in.u = Eigen::VectorXd(4);
  in.u << 0.4, 0.7, 0.05, 0.5;  // f_in, f_out, fhat_1, fcheck_1 [veh/s]
  in.beta = Eigen::VectorXd::Constant(1, 0.1);
  in.xi = Eigen::VectorXd::Constant(1, net.fd.congestion_wave_speed / 2);
  return in;
}

/// The small network, its model and inputs, as the Theorem 1 and witness tests use them.
struct SmallNetworkSetup {
  model::Network net = SmallNetwork();
  model::ActmModel model{SmallNetwork()};
  model::StepInputs inputs = SmallInputs(SmallNetwork());
};

}  // namespace rampart::testing
