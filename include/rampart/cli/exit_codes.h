// Exit codes shared by every `rampart` subcommand (README.md, docs/cli.md).
#pragma once

namespace rampart::cli {

inline constexpr int kExitSuccess = 0;    ///< success (certified, solved, no violation)
inline constexpr int kExitFailure = 1;    ///< failure (numerical trouble, internal error)
inline constexpr int kExitBadInput = 2;   ///< bad input: file, field or parameter
inline constexpr int kExitRefuted = 3;    ///< refuted or infeasible
inline constexpr int kExitViolation = 4;  ///< a verification found a violation

}  // namespace rampart::cli
