// `rampart sweep` and `rampart verify` under `mpirun -np 2 --allow-run-as-root
// --oversubscribe` give the rows and totals of the threaded runs (docs/sweeps.md).
// Skipped with a message (CTest: skipped) when mpirun is not installed.
#include "sweep_fixture.h"

using namespace rampart::testing;
using namespace rampart::testing::sweep;

BOOST_AUTO_TEST_SUITE(sweep_mpi_test)

BOOST_AUTO_TEST_CASE(mpirun_two_ranks_equals_threads) {
  if (!HaveMpirun()) {
    BOOST_TEST_MESSAGE("mpirun is not installed (Debian openmpi-bin): skipping the MPI sweep");
    return;
  }
  Sandbox box;
  const nlohmann::json a = CertifyAndVerifyWhole(box);
  const auto mpi_verify = RunCommand(box, std::string(kMpirun) + Quoted(Cli()) + " " + kShardedVerify +
                                  "--shard-runs 7 --json mpi.json");
  BOOST_TEST_REQUIRE(mpi_verify.exit_code == 0, mpi_verify.out + mpi_verify.err);
  BOOST_TEST(a.dump() == Totals(ReadText(box.dir / "mpi.json")).dump());

  WriteText(box.dir / "spec.json", Spec(R"(, "items": [{"layout": "s1,s9"}])"));
  const auto threads = box.Run("sweep spec.json --threads 2 --out threads.csv --quiet");
  const auto mpi = RunCommand(box, std::string(kMpirun) + Quoted(Cli()) + " sweep spec.json --out mpi.csv");
  BOOST_TEST(threads.exit_code == 1);
  BOOST_TEST(mpi.exit_code == 1, mpi.out + mpi.err);
  BOOST_TEST(Contains(mpi.out, "MPI, 2 ranks"), mpi.out);
  BOOST_TEST(RowsWithoutTiming(ReadText(box.dir / "mpi.csv")) == RowsWithoutTiming(ReadText(box.dir / "threads.csv")),
             boost::test_tools::per_element());

  // Resume under MPI: mpirun stopped (SIGTERM ends its ranks) after the first rows, rerun.
  const int lines = KillWhenLines(box, std::string(kMpirun) + Quoted(Cli()) + " sweep spec.json --out resumed.csv --quiet",
                                  "resumed.csv", 3, SIGTERM);
  BOOST_TEST_MESSAGE("mpirun stopped with " << lines - 1 << " of 13 rows written");
  BOOST_TEST(lines - 1 >= 2);
  const auto resumed = RunCommand(box, std::string(kMpirun) + Quoted(Cli()) + " sweep spec.json --out resumed.csv");
  BOOST_TEST(resumed.exit_code == 1, resumed.out + resumed.err);
  BOOST_TEST(Contains(resumed.out, std::to_string(lines - 1) + " already done"), resumed.out);
  BOOST_TEST(RowsWithoutTiming(ReadText(box.dir / "resumed.csv")) ==
                 RowsWithoutTiming(ReadText(box.dir / "threads.csv")),
             boost::test_tools::per_element());
}

BOOST_AUTO_TEST_SUITE_END()
