// The io layer's RunProgram and FindOnPath: no shell, exit codes, capture, redirection.
#include "rampart/io/process.h"

#include "io_test_util.h"

namespace fs = std::filesystem;
namespace io = rampart::io;
using rampart::testing::Read;
using rampart::testing::ScratchDir;

BOOST_AUTO_TEST_SUITE(process_test)

BOOST_AUTO_TEST_CASE(runs_without_a_shell) {
  BOOST_TEST_REQUIRE(io::FindOnPath("sh").has_value());
  BOOST_TEST(!io::FindOnPath("rampart-no-such-program-xyz").has_value());
  io::RunOptions capture;
  capture.output = io::Stream::kCapture;
  capture.errors = io::Stream::kSameAsOutput;
  // The argument reaches the program verbatim: no shell expands it.
  io::RunResult r = io::RunProgram({"echo", "a b; $HOME"}, capture);
  BOOST_TEST(r.succeeded());
  BOOST_TEST(r.output == "a b; $HOME\n");
  r = io::RunProgram({"sh", "-c", "echo err >&2; exit 3"}, capture);
  BOOST_TEST(r.started);
  BOOST_TEST(r.exit_code == 3);
  BOOST_TEST(r.output == "err\n");
  r = io::RunProgram({"rampart-no-such-program-xyz"});
  BOOST_TEST(!r.started);
  BOOST_TEST(r.output == "rampart-no-such-program-xyz: not found");
}

BOOST_AUTO_TEST_CASE(working_directory_and_files) {
  ScratchDir s("process");
  io::RunOptions o;
  o.working_directory = s.dir;
  o.output = io::Stream::kFile;
  o.output_file = "out.log";
  o.errors = io::Stream::kSameAsOutput;
  const io::RunResult r = io::RunProgram({"sh", "-c", "pwd; echo e >&2"}, o);
  BOOST_TEST(r.succeeded());
  BOOST_TEST(Read(s.dir / "out.log") == fs::canonical(s.dir).string() + "\ne\n");
}

BOOST_AUTO_TEST_SUITE_END()
