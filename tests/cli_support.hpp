// Running the `galvaplan` binary from end-to-end tests.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace galvaplan::testing {

struct CliResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

/// Runs `galvaplan ARGS` through the shell and collects its exit status and output.
/// The running test's name as one path component: a parametrized test's name holds a '/',
/// which would put its directory one level below the one TearDown removes.
inline std::string TestDirectoryName() {
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& c : name)
    if (c == '/') c = '_';
  return name;
}

inline CliResult RunCli(const std::string& args) {
  const std::string command = std::string(GALVAPLAN_CLI_PATH) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe))
    r.output += buffer.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace galvaplan::testing
