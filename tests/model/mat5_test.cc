// Level-5 MAT-file encoder (include/rampart/model/mat5.h). References: the byte layout
// of MathWorks' level-5 format, worked out by hand below for a 1 x 1 double, and
// scipy.io.loadmat as the independent reader (skipped when python3-scipy is absent).
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include <boost/test/unit_test.hpp>

#include "rampart/model/mat5.h"

namespace rm = rampart::model;
namespace fs = std::filesystem;

namespace {

std::uint32_t U32At(const std::string& s, size_t at) {
  std::uint32_t v = 0;
  for (int b = 3; b >= 0; --b) v = (v << 8) | static_cast<unsigned char>(s[at + b]);
  return v;
}

bool HaveScipy() { return std::system("/usr/bin/python3 -c 'import scipy.io' > /dev/null 2>&1") == 0; }

}  // namespace

BOOST_AUTO_TEST_SUITE(mat5_test)

BOOST_AUTO_TEST_CASE(header_and_scalar_layout) {
  rm::Mat5Writer w;
  w.AddScalar("x", 2.5);
  const std::string bytes = w.Encode();
  BOOST_REQUIRE_GE(bytes.size(), 128u);
  BOOST_CHECK_EQUAL(bytes.substr(0, 10), "MATLAB 5.0");
  BOOST_CHECK_EQUAL(static_cast<unsigned char>(bytes[124]), 0x00);  // version 0x0100, little-endian
  BOOST_CHECK_EQUAL(static_cast<unsigned char>(bytes[125]), 0x01);
  BOOST_CHECK_EQUAL(bytes.substr(126, 2), "IM");
  // miMATRIX (14) of four sub-elements, each an 8-byte tag and 8 bytes of data: flags,
  // dimensions, the name "x" padded to 8, one double: 64 bytes.
  BOOST_CHECK_EQUAL(U32At(bytes, 128), 14u);
  BOOST_CHECK_EQUAL(U32At(bytes, 132), 64u);
  BOOST_CHECK_EQUAL(bytes.size(), 128u + 8u + 64u);
  BOOST_CHECK_EQUAL(U32At(bytes, 136), 6u);      // miUINT32 flags
  BOOST_CHECK_EQUAL(U32At(bytes, 144) & 0xff, 6u);  // mxDOUBLE_CLASS
  BOOST_CHECK_EQUAL(U32At(bytes, 160), 1u);      // rows
  BOOST_CHECK_EQUAL(U32At(bytes, 164), 1u);      // cols
  double v = 0;
  BOOST_CHECK_EQUAL(U32At(bytes, 184), 9u);  // miDOUBLE
  std::memcpy(&v, bytes.data() + 192, 8);
  BOOST_CHECK_EQUAL(v, 2.5);
}

BOOST_AUTO_TEST_CASE(rejects_bad_names_and_bad_utf8) {
  rm::Mat5Writer w;
  BOOST_CHECK_THROW(w.AddScalar("1abc", 1.0), std::invalid_argument);
  BOOST_CHECK_THROW(w.AddScalar("", 1.0), std::invalid_argument);
  BOOST_CHECK_THROW(w.AddScalar("a-b", 1.0), std::invalid_argument);
  w.AddScalar("a", 1.0);
  BOOST_CHECK_THROW(w.AddScalar("a", 2.0), std::invalid_argument);
  BOOST_CHECK_THROW(w.AddString("s", std::string("\xc3", 1)), std::invalid_argument);
  BOOST_CHECK_THROW(w.AddString("t", "\xff"), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(round_trip_with_scipy) {
  if (!HaveScipy()) {
    BOOST_TEST_MESSAGE("python3 with scipy is not installed: skipping the scipy.io.loadmat check");
    return;
  }
  const fs::path dir = fs::temp_directory_path() / ("rampart_mat5_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, -6.25;
  Eigen::SparseMatrix<double> sp(4, 3);
  sp.insert(0, 0) = 1.5;
  sp.insert(3, 2) = -2.0;
  sp.insert(1, 2) = 7.0;
  rm::Mat5Writer w;
  w.AddMatrix("m", m);
  w.AddMatrix("empty", Eigen::MatrixXd(0, 3));
  w.AddString("s", "veh/km \xc3\xa9t\xc3\xa9");  // "veh/km été": 10 code points, stored as miUTF8
  w.AddSparse("sp", sp);
  w.AddSparse("zero", Eigen::SparseMatrix<double>(2, 2));
  const fs::path mat = dir / "t.mat";
  std::ofstream(mat, std::ios::binary) << w.Encode();
  const fs::path out = dir / "out.txt";
  const std::string cmd =
      "/usr/bin/python3 -c \"import scipy.io as s, scipy.sparse as ss; d = s.loadmat('" + mat.string() +
      "'); m = d['m']; print(m.shape[0], m.shape[1], m[1, 2], m[0, 1]); print(d['empty'].shape[1]); "
      "print(len(d['s'][0]), d['s'][0].encode('utf-8').hex()); q = d['sp']; "
      "print(ss.issparse(q), q.shape[0], q.shape[1], q.nnz, q[0, 0], q[3, 2], q[1, 2]); "
      "print(d['zero'].nnz)\" > " + out.string();
  BOOST_REQUIRE_EQUAL(std::system(cmd.c_str()), 0);
  std::ifstream in(out);
  int rows = 0, cols = 0, empty_cols = 0, len = 0, sp_rows = 0, sp_cols = 0, nnz = 0, zero_nnz = -1;
  double m12 = 0, m01 = 0, s00 = 0, s32 = 0, s12 = 0;
  std::string hex, issparse;
  in >> rows >> cols >> m12 >> m01 >> empty_cols >> len >> hex >> issparse >> sp_rows >> sp_cols >> nnz >> s00 >>
      s32 >> s12 >> zero_nnz;
  BOOST_CHECK_EQUAL(rows, 2);
  BOOST_CHECK_EQUAL(cols, 3);
  BOOST_CHECK_EQUAL(m12, -6.25);
  BOOST_CHECK_EQUAL(m01, 2.0);
  BOOST_CHECK_EQUAL(empty_cols, 3);
  BOOST_CHECK_EQUAL(len, 10);
  BOOST_CHECK_EQUAL(hex, "7665682f6b6d20c3a974c3a9");
  BOOST_CHECK_EQUAL(issparse, "True");
  BOOST_CHECK_EQUAL(sp_rows, 4);
  BOOST_CHECK_EQUAL(sp_cols, 3);
  BOOST_CHECK_EQUAL(nnz, 3);
  BOOST_CHECK_EQUAL(s00, 1.5);
  BOOST_CHECK_EQUAL(s32, -2.0);
  BOOST_CHECK_EQUAL(s12, 7.0);
  BOOST_CHECK_EQUAL(zero_nnz, 0);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_SUITE_END()
