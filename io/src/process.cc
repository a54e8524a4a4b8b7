// Running programs without a shell (include/rampart/io/process.h).
#include "rampart/io/process.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace rampart::io {
namespace {

namespace fs = std::filesystem;

bool IsExecutableFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

// In the child: points `fd` at `stream`. Returns false on failure.
bool Redirect(int fd, Stream stream, const fs::path& file, int capture_fd) {
  switch (stream) {
    case Stream::kInherit:
    case Stream::kSameAsOutput:
      return true;
    case Stream::kDiscard: {
      const int null = ::open("/dev/null", O_WRONLY);
      return null >= 0 && ::dup2(null, fd) >= 0;
    }
    case Stream::kCapture:
      return ::dup2(capture_fd, fd) >= 0;
    case Stream::kFile: {
      const int out = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      return out >= 0 && ::dup2(out, fd) >= 0;
    }
  }
  return false;
}

}  // namespace

std::optional<fs::path> FindOnPath(std::string_view name) {
  if (name.empty()) return std::nullopt;
  if (name.find('/') != std::string_view::npos) {
    if (IsExecutableFile(fs::path(name))) return fs::path(name);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  const std::string dirs = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";
  size_t begin = 0;
  while (begin <= dirs.size()) {
    size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = dirs.substr(begin, end - begin);
    const fs::path candidate = (dir.empty() ? fs::path(".") : fs::path(dir)) / std::string(name);
    if (IsExecutableFile(candidate)) return candidate;
    begin = end + 1;
  }
  return std::nullopt;
}

RunResult RunProgram(const std::vector<std::string>& argv, const RunOptions& options) {
  RunResult result;
  if (argv.empty()) {
    result.output = "no program given";
    return result;
  }
  const std::optional<fs::path> program = FindOnPath(argv[0]);
  if (!program) {
    result.output = argv[0] + ": not found";
    return result;
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  const bool capture = options.output == Stream::kCapture || options.errors == Stream::kCapture;
  int capture_pipe[2] = {-1, -1};
  if (capture && ::pipe2(capture_pipe, O_CLOEXEC) != 0) throw std::runtime_error("cannot create a pipe");
  // Tells the parent, through a close-on-exec pipe, why exec failed (errno), if it did.
  int status_pipe[2];
  if (::pipe2(status_pipe, O_CLOEXEC) != 0) throw std::runtime_error("cannot create a pipe");

  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot fork to run " + argv[0]);
  if (pid == 0) {
    int error = 0;
    if (!options.working_directory.empty() && ::chdir(options.working_directory.c_str()) != 0) error = errno;
    if (error == 0 && !Redirect(STDOUT_FILENO, options.output, options.output_file, capture_pipe[1])) error = errno;
    if (error == 0) {
      const bool same = options.errors == Stream::kSameAsOutput;
      if (same ? ::dup2(STDOUT_FILENO, STDERR_FILENO) < 0
               : !Redirect(STDERR_FILENO, options.errors, options.error_file, capture_pipe[1]))
        error = errno;
    }
    if (error == 0) {
      ::execv(program->c_str(), args.data());
      error = errno;
    }
    const ssize_t ignored = ::write(status_pipe[1], &error, sizeof(error));
    (void)ignored;
    ::_exit(127);
  }
  ::close(status_pipe[1]);
  if (capture) {
    ::close(capture_pipe[1]);
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(capture_pipe[0], buffer, sizeof(buffer));
      if (n > 0) {
        result.output.append(buffer, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        break;
      }
    }
    ::close(capture_pipe[0]);
  }
  int child_error = 0;
  ssize_t got;
  do {
    got = ::read(status_pipe[0], &child_error, sizeof(child_error));
  } while (got < 0 && errno == EINTR);
  ::close(status_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("cannot wait for " + argv[0]);
  }
  if (got == static_cast<ssize_t>(sizeof(child_error))) {
    result.output = argv[0] + ": cannot run: " + std::strerror(child_error);
    return result;
  }
  result.started = true;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

}  // namespace rampart::io
