// Level-5 MAT-file encoder (include/rampart/model/mat5.h). Layout, as MathWorks'
// "MAT-File Format" (level 5) defines it: a 128-byte header (116 bytes of text,
// 8 bytes of subsystem offset, version 0x0100, endian mark "IM"), then data
// elements, each an 8-byte tag (uint32 type, uint32 byte count) and its data padded
// to a multiple of 8 bytes. A variable is one miMATRIX element holding, in order,
// array flags, dimensions, name and the data sub-elements.
#include "rampart/model/mat5.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace rampart::model {
namespace {

// Data types and array classes of the level-5 format.
constexpr std::uint32_t kMiInt8 = 1;
constexpr std::uint32_t kMiInt32 = 5;
constexpr std::uint32_t kMiUint32 = 6;
constexpr std::uint32_t kMiDouble = 9;
constexpr std::uint32_t kMiMatrix = 14;
constexpr std::uint32_t kMiUtf8 = 16;
constexpr std::uint32_t kMxCharClass = 4;
constexpr std::uint32_t kMxSparseClass = 5;
constexpr std::uint32_t kMxDoubleClass = 6;

// Little-endian, whatever the host (the header's "IM" mark says little-endian).
void PutU32(std::string& out, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}
void PutU16(std::string& out, std::uint16_t v) {
  out.push_back(static_cast<char>(v & 0xffu));
  out.push_back(static_cast<char>((v >> 8) & 0xffu));
}
void PutDouble(std::string& out, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((bits >> (8 * b)) & 0xffu));
}

// One data element: tag, payload, zero padding to 8 bytes.
void PutElement(std::string& out, std::uint32_t type, const std::string& payload) {
  if (payload.size() > 0xffffffffu) throw std::invalid_argument("MAT-file element larger than 4 GiB");
  PutU32(out, type);
  PutU32(out, static_cast<std::uint32_t>(payload.size()));
  out += payload;
  out.append((8 - payload.size() % 8) % 8, '\0');
}

std::uint32_t CheckedU32(Eigen::Index v, const char* what) {
  if (v < 0 || v > 0x7fffffff) throw std::invalid_argument(std::string("MAT-file ") + what + " out of range");
  return static_cast<std::uint32_t>(v);
}

// Array flags, dimensions and name: the common head of every miMATRIX.
std::string MatrixHead(std::uint32_t array_class, std::uint32_t nzmax, Eigen::Index rows,
                       Eigen::Index cols, const std::string& name) {
  std::string head;
  std::string flags;
  PutU32(flags, array_class);  // flag bits (complex, global, logical) all clear
  PutU32(flags, nzmax);
  PutElement(head, kMiUint32, flags);
  std::string dims;
  PutU32(dims, CheckedU32(rows, "row count"));
  PutU32(dims, CheckedU32(cols, "column count"));
  PutElement(head, kMiInt32, dims);
  PutElement(head, kMiInt8, name);
  return head;
}

std::string Wrap(const std::string& body) {
  std::string element;
  PutElement(element, kMiMatrix, body);
  return element;
}

bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > 63) return false;
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (!letter(name[0])) return false;
  for (char c : name)
    if (!letter(c) && !(c >= '0' && c <= '9') && c != '_') return false;
  return true;
}

// The number of code points of a UTF-8 string; throws on malformed UTF-8.
Eigen::Index CodePoints(const std::string& s) {
  Eigen::Index count = 0;
  for (size_t i = 0; i < s.size(); ++count) {
    const auto byte = static_cast<unsigned char>(s[i]);
    std::uint32_t cp = 0;
    int extra = 0;
    if (byte < 0x80) {
      cp = byte;
    } else if ((byte & 0xe0) == 0xc0) {
      cp = byte & 0x1fu, extra = 1;
    } else if ((byte & 0xf0) == 0xe0) {
      cp = byte & 0x0fu, extra = 2;
    } else if ((byte & 0xf8) == 0xf0) {
      cp = byte & 0x07u, extra = 3;
    } else {
      throw std::invalid_argument("malformed UTF-8 in a MAT-file string");
    }
    for (int k = 1; k <= extra; ++k) {
      if (i + k >= s.size()) throw std::invalid_argument("truncated UTF-8 in a MAT-file string");
      const auto cont = static_cast<unsigned char>(s[i + k]);
      if ((cont & 0xc0) != 0x80) throw std::invalid_argument("malformed UTF-8 in a MAT-file string");
      cp = (cp << 6) | (cont & 0x3fu);
    }
    i += 1 + extra;
    if (cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
      throw std::invalid_argument("invalid code point in a MAT-file string");
  }
  return count;
}

}  // namespace

void Mat5Writer::AddElement(const std::string& name, std::string element) {
  if (!ValidName(name)) throw std::invalid_argument("'" + name + "' is not a valid MATLAB variable name");
  for (const std::string& n : names_)
    if (n == name) throw std::invalid_argument("MAT-file variable '" + name + "' added twice");
  names_.push_back(name);
  elements_.push_back(std::move(element));
}

void Mat5Writer::AddMatrix(const std::string& name, const Eigen::MatrixXd& value) {
  std::string body = MatrixHead(kMxDoubleClass, 0, value.rows(), value.cols(), name);
  std::string data;
  data.reserve(static_cast<size_t>(value.size()) * 8);
  for (Eigen::Index j = 0; j < value.cols(); ++j)
    for (Eigen::Index i = 0; i < value.rows(); ++i) PutDouble(data, value(i, j));
  PutElement(body, kMiDouble, data);
  AddElement(name, Wrap(body));
}

void Mat5Writer::AddScalar(const std::string& name, double value) {
  AddMatrix(name, Eigen::MatrixXd::Constant(1, 1, value));
}

void Mat5Writer::AddString(const std::string& name, const std::string& utf8) {
  std::string body = MatrixHead(kMxCharClass, 0, 1, CodePoints(utf8), name);
  PutElement(body, kMiUtf8, utf8);
  AddElement(name, Wrap(body));
}

void Mat5Writer::AddSparse(const std::string& name, const Eigen::SparseMatrix<double>& value) {
  Eigen::SparseMatrix<double> m = value;  // column-major, compressed
  m.makeCompressed();
  const Eigen::Index nnz = m.nonZeros();
  // MATLAB stores at least one slot even for an all-zero sparse matrix.
  const std::uint32_t nzmax = std::max<std::uint32_t>(1, CheckedU32(nnz, "non-zero count"));
  std::string body = MatrixHead(kMxSparseClass, nzmax, m.rows(), m.cols(), name);
  std::string ir, jc, pr;
  for (Eigen::Index k = 0; k < nnz; ++k) {
    PutU32(ir, CheckedU32(m.innerIndexPtr()[k], "row index"));
    PutDouble(pr, m.valuePtr()[k]);
  }
  for (Eigen::Index j = 0; j <= m.cols(); ++j) PutU32(jc, CheckedU32(m.outerIndexPtr()[j], "column pointer"));
  PutElement(body, kMiInt32, ir);
  PutElement(body, kMiInt32, jc);
  PutElement(body, kMiDouble, pr);
  AddElement(name, Wrap(body));
}

std::string Mat5Writer::Encode() const {
  std::string out = "MATLAB 5.0 MAT-file, written by rampart";
  out.resize(116, ' ');
  out.append(8, '\0');  // no subsystem data
  PutU16(out, 0x0100);  // version
  out += "IM";          // endian indicator as written by a little-endian machine
  for (const std::string& e : elements_) out += e;
  return out;
}

}  // namespace rampart::model
