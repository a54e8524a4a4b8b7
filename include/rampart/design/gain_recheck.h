// The recheck that derives, never trusts (docs/verification.md, "What is rechecked on
// load"): every number of a gain file that the design computes from the scenario, the
// sensor layout, the region and the formulation is computed again from those and
// compared with the stored one; only then are the LMIs evaluated at the stored P, L
// and multipliers (RecheckCertificate).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rampart/design/gain_file.h"
#include "rampart/model/scenario.h"

namespace rampart::design {

/// The first stored quantity that differs from the one derived from the file's data.
struct GainMismatch {
  std::string field;             ///< e.g. "C[2][5]", "region.upper[3]", "multiplier_structure.a_eff[1][2]"
  std::string expected;          ///< what the derivation gives, and from what
  std::string found;             ///< what the file stores
  double difference = 0.0;       ///< largest absolute difference (infinity for sizes, names, words)
  std::string Describe() const;  ///< "C[2][5]: derived 1 (...), stored 0, difference 1"
};

/// Outcome of RecheckGains. A file is certified when nothing mismatches, the LMIs hold
/// with the required margin, the stored certificate is the recomputed one, and no
/// assumption is left (a Lipschitz constant below the certified bound is one).
struct GainRecheck {
  std::vector<std::string> derived;      ///< what was rebuilt, in words (for reports)
  std::vector<std::string> notes;        ///< e.g. "A from file 'a.txt' not found: the stored A is used"
  std::optional<GainMismatch> mismatch;  ///< the first mismatch; the LMIs are not evaluated then
  Certificate certificate;               ///< the LMIs at the stored numbers (RecheckCertificate)
  bool lmis_checked = false;
  /// The stored certificate block values agree with the recomputed ones (relative 1e-6).
  bool stored_certificate_matches = false;
  std::string stored_certificate_difference;  ///< the first difference, in words
  /// Reasons the certificate is not a guarantee although the LMIs hold (an assumed gamma).
  std::vector<std::string> assumptions;

  [[nodiscard]] bool is_certified() const {
    return !mismatch && lmis_checked && certificate.holds && stored_certificate_matches && assumptions.empty();
  }
  /// One line: "certified" or the first reason it is not.
  std::string Verdict() const;
};

/// Rebuilds n, C (from sensor_names), A (from A_source), Bw, Dw, Z (= z I, z > 0), the
/// region (the built-in "full" and "uncongested" exactly, any other one's branch table
/// from its box over the scenario's input profile), and per formulation gamma (>= the
/// certified bound when gamma_certified) or the multiplier structure, with the design's
/// own code (MakeObserverProblem); compares each with the stored one (relative 1e-9) and,
/// when all agree, rechecks the LMIs and compares the stored certificate. `scenario` is the
/// file's embedded one; `base_dir` resolves a relative A_source file. Throws
/// rampart::InputError only for data that cannot be read at all.
GainRecheck RecheckGains(const GainFile& gains, const model::Scenario& scenario,
                         const std::filesystem::path& base_dir = {});

}  // namespace rampart::design
