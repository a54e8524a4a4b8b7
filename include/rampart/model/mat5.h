// MATLAB level-5 MAT-files (the format MATLAB's `save -v6`, Octave's `load` and
// scipy.io.loadmat read), written without a library: rampart only writes them, and
// only three kinds of variable. docs/file-formats.md, "MAT-file encoding", gives the
// byte layout. Writing them here keeps matio, HDF5 and their 40 shared libraries out
// of the program's start-up (docs/decisions.md, "MAT-files without matio").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace rampart::model {

/// Accumulates named variables and encodes them as one level-5 MAT-file, in the order
/// they were added. Names must be valid MATLAB identifiers (letter, then letters, digits
/// or '_', at most 63 characters) and unique: Add* throws std::invalid_argument otherwise.
class Mat5Writer {
 public:
  /// A real double matrix (rows x cols, stored column-major as MATLAB does).
  void AddMatrix(const std::string& name, const Eigen::MatrixXd& value);
  /// A 1 x 1 double.
  void AddScalar(const std::string& name, double value);
  /// A 1 x n char array of n code points, stored as miUTF8 (the text as given).
  /// Throws std::invalid_argument on malformed UTF-8.
  void AddString(const std::string& name, const std::string& utf8);
  /// A real double sparse matrix (MATLAB's sparse class, compressed columns).
  void AddSparse(const std::string& name, const Eigen::SparseMatrix<double>& value);

  /// The whole file: the 128-byte header, then one miMATRIX element per variable.
  [[nodiscard]] std::string Encode() const;

 private:
  void AddElement(const std::string& name, std::string element);
  std::vector<std::string> names_;
  std::vector<std::string> elements_;  // encoded miMATRIX elements, tag included
};

}  // namespace rampart::model
