#include "tests/e2e/cli_runner.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace rgbdcal::testing {
namespace fs = std::filesystem;

fs::path CliPath() {
  const char* binary_dir = std::getenv("RGBDCAL_BINARY_DIR");
  if (!binary_dir) throw std::runtime_error("RGBDCAL_BINARY_DIR is not set (run through ctest)");
  return fs::path(binary_dir) / "bin" / "rgbdcal";
}

namespace {

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

CliResult RunCli(const std::vector<std::string>& args) {
  return RunProgram(CliPath().string(), args);
}

CliResult RunProgram(const std::string& program, const std::vector<std::string>& args) {
  // Output goes to files rather than pipes, so a chatty child can never block on a full pipe.
  char out_template[] = "/tmp/rgbdcal_cli_out_XXXXXX";
  char err_template[] = "/tmp/rgbdcal_cli_err_XXXXXX";
  const int out_fd = ::mkstemp(out_template);
  const int err_fd = ::mkstemp(err_template);
  if (out_fd < 0 || err_fd < 0) throw std::runtime_error("mkstemp failed");

  const std::string& binary = program;
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(binary.c_str()));
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_fd, 1);
  posix_spawn_file_actions_adddup2(&actions, err_fd, 2);
  pid_t pid = 0;
  const int spawn_error =
      posix_spawnp(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_fd);
  ::close(err_fd);
  if (spawn_error != 0) throw std::runtime_error("cannot start " + binary);

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
  }
  CliResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = Slurp(out_template);
  result.err = Slurp(err_template);
  fs::remove(out_template);
  fs::remove(err_template);
  return result;
}

}  // namespace rgbdcal::testing
