// `rampart sdp` through the program itself (RAMPART_CLI): the JSON summary, the exit
// codes (0 solved, 3 infeasible, 2 bad input) and the error messages.
#include <sys/wait.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Run {
  int exit_code = -1;
  std::string out;  // stdout and stderr
};

Run RunCli(const std::string& args) {
  const char* cli = std::getenv("RAMPART_CLI");
  BOOST_TEST_REQUIRE(cli != nullptr, "RAMPART_CLI is not set");
  Run r;
  FILE* pipe = popen(("'" + std::string(cli) + "' " + args + " 2>&1").c_str(), "r");
  BOOST_TEST_REQUIRE(pipe != nullptr);
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) r.out.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() /
                     ("rampart_sdp_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

/// `rampart sdp FILE ARGS` on `text` written as `name` (removed afterwards).
Run SolveText(const std::string& name, const std::string& text, const std::string& args) {
  const fs::path p = Write(name, text);
  const Run r = RunCli("sdp " + p.string() + " " + args);
  fs::remove(p);
  return r;
}

// min x1 + x2 s.t. [[x1, 1], [1, x2]] >= 0: optimum 2 at x = (1, 1) (x1 x2 >= 1).
const char* kTwoByTwo = "2\n1\n2\n1 1\n0 1 1 2 -1\n1 1 1 1 1\n2 1 2 2 1\n";
// [[x, 1], [1, -x]] >= 0 is infeasible (determinant -x^2 - 1 < 0).
const char* kInfeasible = "1\n1\n2\n1\n0 1 1 2 -1\n1 1 1 1 1\n1 1 2 2 -1\n";

}  // namespace

BOOST_AUTO_TEST_SUITE(sdp_cli_test)

BOOST_AUTO_TEST_CASE(json_summary_and_exit_zero) {
  const Run r = SolveText("ok.dat-s", kTwoByTwo, "--json");
  BOOST_TEST(r.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  BOOST_TEST(j.at("status").get<std::string>() == "Solved");
  BOOST_TEST(std::abs(j.at("primal_objective").get<double>() - 2.0) < 1e-7);
  BOOST_TEST(std::abs(j.at("dual_objective").get<double>() - 2.0) < 1e-7);
  BOOST_TEST(j.at("iterations").get<int>() >= 1);
  BOOST_TEST(j.at("solve_seconds").get<double>() >= 0.0);
  BOOST_TEST(j.at("dimacs_errors").size() == 6u);
  BOOST_TEST(j.at("direction").get<std::string>() == "HKM");
}

BOOST_AUTO_TEST_CASE(nt_direction_option) {
  const Run r = SolveText("nt.dat-s", kTwoByTwo, "--json --direction nt --tolerance 1e-7");
  BOOST_TEST(r.exit_code == 0);
  BOOST_TEST(nlohmann::json::parse(r.out).at("direction").get<std::string>() == "NT");
}

BOOST_AUTO_TEST_CASE(infeasible_exits_three) {
  const Run r = SolveText("inf.dat-s", kInfeasible, "--json");
  BOOST_TEST(r.exit_code == 3);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  BOOST_TEST(j.at("status").get<std::string>() == "PrimalInfeasible");
  BOOST_TEST(j.at("certificate_residual").get<double>() <= 1e-8);
}

BOOST_AUTO_TEST_CASE(bad_input_exits_two) {
  const fs::path p = Write("bad.dat-s", "2\n1\n2\n1 1\n0 1 1 2\n");
  const Run r = RunCli("sdp " + p.string());
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(r.out.find(p.string() + ":5: expected an entry") != std::string::npos, r.out);
  const Run missing = RunCli("sdp /nonexistent/rampart.dat-s");
  BOOST_TEST(missing.exit_code == 2);
  const fs::path ok = Write("ok2.dat-s", kTwoByTwo);
  const Run direction = RunCli("sdp " + ok.string() + " --direction sideways");
  BOOST_TEST(direction.exit_code == 2);
  BOOST_TEST(direction.out.find("--direction") != std::string::npos);
  fs::remove(p);
  fs::remove(ok);
}

BOOST_AUTO_TEST_SUITE_END()
