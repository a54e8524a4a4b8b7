// .dat-s reader and writer: exact round trip, SDPLIB header punctuation, errors with
// the line number.
#include <cstdio>
#include <filesystem>
#include <string>

#include <boost/test/unit_test.hpp>

#include "rampart/sdp/sdpa_io.h"

namespace sdp = rampart::sdp;

namespace {

std::string ErrorOf(const std::string& text) {
  try {
    sdp::ParseSdpa(text, "bad.dat-s");
  } catch (const sdp::SdpaFormatError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sdpa_io_test)

BOOST_AUTO_TEST_CASE(parses_sdplib_style_header) {
  const std::string text =
      "\" a comment line\n"
      "* another comment\n"
      "2 =mdim\n"
      "2 =nblocks\n"
      "{2, -3}\n"
      "{1.0, -2.5}\n"
      "0 1 1 2 1.5\n"
      "1 1 2 1 -0.25\n"  // lower triangle is stored transposed
      "2 2 3 3 4\n"
      "0 2 1 1 1\n"
      "0 2 2 2 1\n";  // every row of a block in some entry
  const sdp::Problem p = sdp::ParseSdpa(text);
  BOOST_TEST(p.num_variables() == 2);
  BOOST_TEST(p.blocks.size() == 2u);
  BOOST_TEST((p.blocks[0].type == sdp::BlockType::kSymmetric));
  BOOST_TEST(p.blocks[0].size == 2);
  BOOST_TEST((p.blocks[1].type == sdp::BlockType::kDiagonal));
  BOOST_TEST(p.blocks[1].size == 3);
  BOOST_TEST(p.c[1] == -2.5);
  BOOST_TEST(p.constraint_matrices[1].size() == 1u);
  BOOST_TEST(p.constraint_matrices[1][0].row == 0);
  BOOST_TEST(p.constraint_matrices[1][0].col == 1);
  BOOST_TEST(p.constraint_matrices[2][0].row == 2);
}

BOOST_AUTO_TEST_CASE(round_trip_is_exact) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 3}, {sdp::BlockType::kDiagonal, 2}};
  p.c = Eigen::Vector2d(0.1, -1.0 / 3.0);
  p.constraint_matrices.assign(3, {});
  p.constraint_matrices[0].push_back({0, 0, 2, 1e-300});
  p.constraint_matrices[1].push_back({0, 1, 1, 3.141592653589793});
  p.constraint_matrices[1].push_back({1, 0, 0, -2.0 / 7.0});
  p.constraint_matrices[2].push_back({0, 0, 1, 6.02214076e23});
  p.constraint_matrices[0].push_back({1, 1, 1, 0.5});
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "rampart_sdpa_io_test.dat-s";
  sdp::WriteSdpa(p, path.string());
  const sdp::Problem q = sdp::ReadSdpa(path.string());
  std::filesystem::remove(path);
  BOOST_TEST(q.c == p.c);
  BOOST_TEST(q.blocks.size() == p.blocks.size());
  for (size_t k = 0; k < p.constraint_matrices.size(); ++k) {
    BOOST_TEST_REQUIRE(q.constraint_matrices[k].size() == p.constraint_matrices[k].size());
    for (size_t e = 0; e < p.constraint_matrices[k].size(); ++e) {
      const sdp::Entry& a = p.constraint_matrices[k][e];
      const sdp::Entry& b = q.constraint_matrices[k][e];
      BOOST_TEST(a.block == b.block);
      BOOST_TEST(a.row == b.row);
      BOOST_TEST(a.col == b.col);
      BOOST_TEST(a.value == b.value);  // bit-exact
    }
  }
  BOOST_TEST(sdp::FormatSdpa(q) == sdp::FormatSdpa(p));
}

BOOST_AUTO_TEST_CASE(write_to_missing_directory_leaves_no_file) {
  const std::string path = "/nonexistent-rampart-dir/x.dat-s";
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kDiagonal, 1}};
  p.c = Eigen::VectorXd::Zero(0);
  p.constraint_matrices.assign(1, {});
  BOOST_CHECK_THROW(sdp::WriteSdpa(p, path), std::runtime_error);
  BOOST_TEST(!std::filesystem::exists(path));
}

BOOST_AUTO_TEST_CASE(malformed_files_name_the_line) {
  const std::string head = "1\n1\n2\n1.0\n";  // lines 1-4
  BOOST_TEST(ErrorOf("x\n").find("bad.dat-s:1: expected the number of variables") == 0);
  BOOST_TEST(ErrorOf("1\n0\n").find("bad.dat-s:2: expected the number of blocks") == 0);
  BOOST_TEST(ErrorOf("1\n1\n0\n").find("bad.dat-s:3: expected block size 1") == 0);
  BOOST_TEST(ErrorOf("1\n1\n2\nabc\n").find("bad.dat-s:4: expected objective coefficient c_1") == 0);
  BOOST_TEST(ErrorOf(head + "0 1 1 1\n").find("bad.dat-s:5: expected an entry") == 0);
  BOOST_TEST(ErrorOf(head + "2 1 1 1 1.0\n").find("bad.dat-s:5: expected matrix number in 0..1") == 0);
  BOOST_TEST(ErrorOf(head + "1 2 1 1 1.0\n").find("bad.dat-s:5: expected block number in 1..1") == 0);
  BOOST_TEST(ErrorOf(head + "1 1 1 1 1.0\n1 1 3 1 1.0\n").find("bad.dat-s:6: expected row index") == 0);
  BOOST_TEST(ErrorOf(head + "1 1 1 1 nan\n").find("bad.dat-s:5: expected a finite entry value") == 0);
  BOOST_TEST(ErrorOf(head + "1 1 1 2 1.0\n1 1 2 1 2.0\n").find(
                 "bad.dat-s:6: expected one entry per position, found F_1 block 1 (1, 2) already given at line 5") == 0);
  BOOST_TEST(ErrorOf("1\n1\n-2\n1.0\n1 1 1 2 1.0\n").find("bad.dat-s:5: expected i == j") == 0);
  BOOST_TEST(ErrorOf("2\n1\n2\n1.0\n").find("bad.dat-s:4: expected 2 objective coefficients, found end of file") == 0);
  BOOST_CHECK_THROW(sdp::ReadSdpa("/nonexistent/file.dat-s"), std::invalid_argument);
}

// Fuzzing finding (tests/fuzz/sdpa_fuzz.cc): a block with rows in no entry passed the
// header bounds only because comments made the file long, so the file FormatSdpa wrote
// for the parsed problem was refused. Every row must now be in an entry, comments or not.
BOOST_AUTO_TEST_CASE(every_block_row_needs_an_entry) {
  const std::string padded = "\"" + std::string(200, 'x') + "\n1\n2\n32 2\n1.0\n1 2 1 2 1.0\n";
  BOOST_TEST(ErrorOf(padded).find("bad.dat-s:6: expected every row of a block in some entry") == 0, ErrorOf(padded));
  BOOST_TEST(ErrorOf(padded).find("found block 1 row 1 in none") != std::string::npos);
  BOOST_TEST(ErrorOf("1\n1\n3\n1.0\n1 1 1 2 1.0\n").find("found block 1 row 3 in none") != std::string::npos);
  BOOST_TEST(ErrorOf("1\n1\n-2\n1.0\n1 1 2 2 1.0\n").find("found block 1 row 1 in none") != std::string::npos);
  // Rows covered by off-diagonal entries only, or spread over F_0..F_m, are fine, and the
  // written file reads back the same.
  const sdp::Problem p = sdp::ParseSdpa("1\n1\n3\n1.0\n0 1 1 2 1.0\n1 1 3 3 2.0\n", "ok");
  BOOST_TEST(sdp::FormatSdpa(sdp::ParseSdpa(sdp::FormatSdpa(p), "again")) == sdp::FormatSdpa(p));
}

BOOST_AUTO_TEST_SUITE_END()
