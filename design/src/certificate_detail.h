// Internal to rampart::design: the refusal of a certificate recheck, written once for the
// rechecks of gain_file.cc and switched.cc.
#pragma once

#include <limits>
#include <string>

#include "rampart/model/gain_file.h"

namespace rampart::design::detail {

/// *cert refused: a block "invalid: why" with lambda_max = infinity, holds = false; returns it.
inline model::Certificate RefuseCertificate(const std::string& why, model::Certificate* cert) {
  cert->blocks.push_back({"invalid: " + why, std::numeric_limits<double>::infinity()});
  cert->holds = false;
  return *cert;
}

}  // namespace rampart::design::detail
