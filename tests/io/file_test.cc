// The io layer's file handling: size-limited reads, output-path checks, the
// directory manifest rule and the multi-output transaction.
#include "rampart/io/file.h"

#include <cstdlib>

#include "io_test_util.h"

namespace fs = std::filesystem;
namespace io = rampart::io;
using rampart::testing::CountEntries;
using rampart::testing::Has;
using rampart::testing::InputErrorOf;
using rampart::testing::Read;
using rampart::testing::ScratchDir;
using rampart::testing::Write;

BOOST_AUTO_TEST_SUITE(file_test)

BOOST_AUTO_TEST_CASE(read_file_names_the_problem) {
  ScratchDir s("read");
  Write(s.dir / "a.txt", "hello");
  BOOST_TEST(io::ReadFile(s.dir / "a.txt") == "hello");
  std::string m = InputErrorOf([&] { io::ReadFile(s.dir / "missing.txt", 100, "a scenario file (JSON)"); });
  BOOST_TEST(Has(m, "missing.txt: expected a scenario file (JSON), got no such file"), m);
  m = InputErrorOf([&] { io::ReadFile(s.dir); });
  BOOST_TEST(Has(m, "got a directory"), m);
  m = InputErrorOf([&] { io::ReadFile(s.dir / "a.txt", 4); });
  BOOST_TEST(Has(m, "a.txt: expected at most 4 bytes (the input size limit), got 5 bytes"), m);
  // A device that never ends is read up to the limit, not beyond.
  m = InputErrorOf([&] { io::ReadFile("/dev/zero", 1000); });
  BOOST_TEST(Has(m, "/dev/zero: expected at most 1000 bytes"), m);
}

BOOST_AUTO_TEST_CASE(output_file_paths_checked_up_front) {
  ScratchDir s("outfile");
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputFile("", "--out"); }), "--out: expected an output file path, got an empty path"));
  BOOST_TEST(Has(InputErrorOf([&] { io::CheckOutputFile(s.dir.string() + "/", "--out"); }), "a path ending in '/'"));
  BOOST_TEST(Has(InputErrorOf([&] { io::CheckOutputFile(s.dir, "--mat"); }), "expected a file path (--mat), got an existing directory"));
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputFile(".", "--out"); }), "got a directory"));
  BOOST_TEST(Has(InputErrorOf([&] { io::CheckOutputFile(s.dir / "no/such/g.json", "--out"); }), "missing parent directory"));
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputFile("/dev/null", "--json"); }), "a special file"));
  BOOST_TEST(io::CheckOutputFile(s.dir / "g.json", "--out") == s.dir / "g.json");
  BOOST_TEST(Has(InputErrorOf([&] { io::CheckDistinctOutputs({s.dir / "g.json", s.dir / "x/../g.json"}, {"--out", "--mat"}); }),
                 "expected --mat different from --out, got the same path"));
}

BOOST_AUTO_TEST_CASE(output_directory_refuses_what_rampart_did_not_write) {
  ScratchDir s("outdir");
  const fs::path cwd = fs::current_path();
  fs::current_path(s.dir);
  for (const char* p : {".", "..", "./", "/", ""})
    BOOST_TEST(!InputErrorOf([&] { io::CheckOutputDirectory(p, "--out"); }).empty(), p);
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputDirectory(".", "--out"); }), "got the working directory"));
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputDirectory("/", "--out"); }), "got the root directory"));
  if (const char* home = std::getenv("HOME"); home != nullptr && fs::path(home) != "/" && fs::is_directory(home))
    BOOST_TEST(Has(InputErrorOf([&] { io::CheckOutputDirectory(home, "--out"); }), "home directory"));
  // A user's folder with a file of its own.
  fs::create_directories("user");
  Write("user/thesis.tex", "mine");
  std::string m = InputErrorOf([] { io::CheckOutputDirectory("user", "--out"); });
  BOOST_TEST(Has(m, "user: expected a new output directory or one rampart wrote (--out), got an existing directory that rampart did not write"), m);
  // "t/m/" is "t/m"; an empty existing directory may be replaced.
  fs::create_directories("t/m");
  BOOST_TEST(io::CheckOutputDirectory("t/m/", "--out") == fs::path("t/m"));
  Write("t/m/keep", "keep");
  BOOST_TEST(!InputErrorOf([] { io::CheckOutputDirectory("t/m/", "--out"); }).empty());
  Write("file", "x");
  BOOST_TEST(Has(InputErrorOf([] { io::CheckOutputDirectory("file", "--out"); }), "an existing file that is not a directory"));
  fs::current_path(cwd);
}

BOOST_AUTO_TEST_CASE(directory_written_twice_but_never_over_user_files) {
  ScratchDir s("rewrite");
  const fs::path out = s.dir / "out";
  io::WriteDirectoryAtomically(out / "", [](const fs::path& d) {
    fs::create_directories(d / "sub");
    io::WriteFileAtomically(d / "sub/a.txt", "1");
  });
  BOOST_TEST(Read(out / "sub/a.txt") == "1");
  BOOST_TEST(Has(Read(out / io::kManifestName), "sub/a.txt"));
  // rampart's own directory is replaced.
  io::WriteDirectoryAtomically(out, [](const fs::path& d) { io::WriteFileAtomically(d / "b.txt", "2"); });
  BOOST_TEST(!fs::exists(out / "sub"));
  BOOST_TEST(Read(out / "b.txt") == "2");
  // A file the user added makes it the user's: refused, untouched.
  Write(out / "notes.txt", "mine");
  const std::string m = InputErrorOf([&] {
    io::WriteDirectoryAtomically(out, [](const fs::path& d) { io::WriteFileAtomically(d / "c.txt", "3"); });
  });
  BOOST_TEST(Has(m, "holding 'notes.txt', which rampart did not write"), m);
  BOOST_TEST(Read(out / "notes.txt") == "mine");
  BOOST_TEST(Read(out / "b.txt") == "2");
  BOOST_TEST(CountEntries(s.dir) == 1);
}

BOOST_AUTO_TEST_CASE(transaction_commits_all_or_nothing) {
  ScratchDir s("transaction");
  Write(s.dir / "g.json", "old");
  {
    io::OutputTransaction t;
    t.StageFile(s.dir / "g.json", "--out", "new json");
    const fs::path mat = t.StageFile(s.dir / "g.mat", "--mat");
    Write(mat, "new mat");
    // Not committed: the old file stays, nothing staged remains.
  }
  BOOST_TEST(Read(s.dir / "g.json") == "old");
  BOOST_TEST(CountEntries(s.dir) == 1);
  {
    io::OutputTransaction t;
    t.StageFile(s.dir / "g.json", "--out", "new json");
    BOOST_TEST(Has(InputErrorOf([&] { t.StageFile(s.dir / "g.json", "--mat"); }), "different from --out"));
    t.StageFile(s.dir / "g.mat", "--mat", "new mat");
    const fs::path d = t.StageDirectory(s.dir / "figures", "--figures");
    Write(d / "f.png", "png");
    t.Commit();
  }
  BOOST_TEST(Read(s.dir / "g.json") == "new json");
  BOOST_TEST(Read(s.dir / "g.mat") == "new mat");
  BOOST_TEST(Read(s.dir / "figures/f.png") == "png");
  BOOST_TEST(CountEntries(s.dir) == 3);
}

BOOST_AUTO_TEST_CASE(failing_fill_leaves_nothing) {
  ScratchDir s("fail");
  const fs::path out = s.dir / "out";
  BOOST_CHECK_THROW(io::WriteDirectoryAtomically(out,
                                                 [](const fs::path& d) {
                                                   io::WriteFileAtomically(d / "a.txt", "a");
                                                   throw rampart::InputError("x", "y", "z");
                                                 }),
                    rampart::InputError);
  BOOST_TEST(CountEntries(s.dir) == 0);
}

BOOST_AUTO_TEST_SUITE_END()
