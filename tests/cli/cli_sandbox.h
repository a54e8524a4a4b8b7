// Running the `rampart` program (RAMPART_CLI) from a test, in a fresh temporary
// directory: exit code, stdout and stderr, and the directory's entries (to check that
// no output, partial or temporary, is left behind).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>

namespace rampart::testing {

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

inline bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

inline std::string Cli() {
  const char* cli = std::getenv("RAMPART_CLI");
  BOOST_TEST_REQUIRE(cli != nullptr, "RAMPART_CLI is not set");
  return cli;
}

/// A temporary directory, removed with everything in it at the end of the scope.
struct Sandbox {
  std::filesystem::path dir;
  Sandbox() {
    dir = std::filesystem::temp_directory_path() /
          ("rampart_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~Sandbox() { std::filesystem::remove_all(dir); }
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;
  static int& counter() {
    static int c = 0;
    return c;
  }
  /// Runs `rampart ARGS` with the sandbox as working directory.
  CliResult Run(const std::string& args) const { return RunShell("'" + Cli() + "' " + args); }
  /// Runs a shell command (not prefixed with the CLI) with the sandbox as working directory.
  CliResult RunShell(const std::string& command) const {
    const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = "cd '" + dir.string() + "' && " + command + " >'" + out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    CliResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = ReadText(out);
    r.err = ReadText(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return r;
  }
  /// Number of entries in the sandbox (only the files a test put there: no leftovers
  /// such as ".out.partial.*").
  int Entries() const {
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      (void)e;
      ++n;
    }
    return n;
  }
  bool Exists(const std::string& name) const { return std::filesystem::exists(dir / name); }
};

/// Runs `args` and stops the case unless it exits 0.
inline CliResult RunOk(const Sandbox& box, const std::string& args) {
  CliResult r = box.Run(args);
  BOOST_TEST_REQUIRE(r.exit_code == 0, args << ": exit " << r.exit_code << "\nstderr: " << r.err);
  return r;
}

/// Runs `args`, expects exit 2, every `parts` in stderr, and `entries` sandbox entries.
inline void ExpectBadInput(const Sandbox& box, const std::string& args, std::initializer_list<const char*> parts,
                           int entries) {
  const CliResult r = box.Run(args);
  BOOST_TEST(r.exit_code == 2, args << ": exit " << r.exit_code << "\nstderr: " << r.err);
  for (const char* part : parts) BOOST_TEST(Contains(r.err, part), args << ": stderr lacks '" << part << "': " << r.err);
  BOOST_TEST(box.Entries() == entries, args << ": " << box.Entries() << " entries, expected " << entries);
}

}  // namespace rampart::testing
