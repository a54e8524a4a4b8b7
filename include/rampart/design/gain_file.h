// Observer gain files: versioned JSON (schema in docs/file-formats.md) and the same
// content as a MATLAB v5 .mat file. A gain file carries its own certificate, which
// RecheckCertificate (and `rampart check-gains`) recomputes from the stored numbers alone.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"

namespace rampart::design {

// The format (the structs, the reader and the encoders) is rampart::model's
// (model/gain_file.h); design rechecks a certificate and writes certified files.
using model::Certificate;
using model::GainFile;
using model::ReadGainFile;
using model::RegimeClass;

/// Writes atomically (temp file + rename). Refuses (throws std::runtime_error) when
/// RecheckCertificate(gains) does not hold; the file carries the recomputed certificate.
void WriteGainFile(const GainFile& gains, const std::string& path);
/// Writes the same content as a MATLAB level-5 .mat file (model/mat5.h), atomically, with
/// the same refusal.
void WriteGainMat(const GainFile& gains, const std::string& path);
/// How the certificate's LMIs are evaluated (docs/lmi-derivations.md, "Structured formulations").
enum class RecheckMethod {
  kAuto,            ///< dense up to kDenseRecheckMaxOrder, sparse Cholesky above
  kDense,           ///< eigenvalues of the dense blocks
  kSparseCholesky,  ///< sparse blocks, definiteness by CHOLMOD factorizations (bisection)
};
/// The largest order of LMI 1 that kAuto rechecks densely.
constexpr int kDenseRecheckMaxOrder = 1500;

/// What makes the stored P, L, C and margin factor unusable for a recheck (sizes, finite
/// numbers, symmetric P, margin_factor >= 1e-9), or "" when nothing does.
std::string StoredGainProblem(const GainFile& gains);
/// Recomputes the certificate from the stored numbers alone.
Certificate RecheckCertificate(const GainFile& gains, RecheckMethod method = RecheckMethod::kAuto);

}  // namespace rampart::design
