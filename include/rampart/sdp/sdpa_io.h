// Reader and writer for the SDPA sparse format (.dat-s), docs/sdp-solver.md.
//
// File layout (1-based numbers everywhere in the file):
//   comment lines starting with '"' or '*' (before the first data line only)
//   m                         number of variables x_1..x_m
//   nblocks                   number of blocks
//   s_1 ... s_nblocks         block sizes; a negative size -s is a diagonal (LP) block of order s
//   c_1 ... c_m               objective vector
//   matno blkno i j value     one entry of F_matno (matno = 0..m) in block blkno at (i, j)
// Braces, parentheses and commas in the header lines are separators (SDPLIB writes
// "{1.0, 2.0}"); text after the expected numbers on the m / nblocks / sizes lines is a
// comment. An entry below the diagonal is stored transposed; entries are unique.
#pragma once

#include <stdexcept>
#include <string>

#include "rampart/sdp/problem.h"

namespace rampart::sdp {

/// A malformed .dat-s file. what() is "FILE:LINE: expected ..." (LINE 1-based).
class SdpaFormatError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The largest .dat-s file ReadSdpa reads (256 MiB).
inline constexpr long kMaxSdpaFileBytes = 1L << 28;

/// Reads a .dat-s file (a regular file of at most kMaxSdpaFileBytes). Throws SdpaFormatError naming the file, the line and what was
/// expected; the returned problem satisfies Problem::IsValid.
Problem ReadSdpa(const std::string& path);

/// Parses .dat-s text; `name` is used in error messages in place of a file name. m, the
/// number of blocks and each block size are at most (bytes + 1) / 2, and the block sizes
/// add up to at most the text's length, all checked before anything is allocated.
Problem ParseSdpa(const std::string& text, const std::string& name = "<string>");

/// Writes `problem` in .dat-s format with every double printed as %.17g, so that
/// ReadSdpa(WriteSdpa(p)) reproduces p exactly. Writes to PATH.tmp.<pid> then renames,
/// so no partial file is left behind. Throws std::invalid_argument if the problem is
/// invalid and std::runtime_error if the file cannot be written.
void WriteSdpa(const Problem& problem, const std::string& path);

/// The .dat-s text of `problem` (what WriteSdpa writes).
std::string FormatSdpa(const Problem& problem);

}  // namespace rampart::sdp
