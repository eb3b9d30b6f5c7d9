#include "plotting.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace galvaplan::cli {
namespace {

namespace fs = std::filesystem;

std::string ShellQuote(const std::string& s) {
  std::string out(1, '\'');
  for (char c : s) {
    if (c == '\'') {
      out.append("'\\''");
    } else {
      out.push_back(c);
    }
  }
  out.push_back('\'');
  return out;
}

std::string FindScript(const std::string& script) {
  std::vector<fs::path> candidates;
  if (const char* dir = std::getenv("GALVAPLAN_SCRIPTS_DIR")) candidates.emplace_back(dir);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "galvaplan");
  candidates.emplace_back(GALVAPLAN_SOURCE_SCRIPTS_DIR);
  for (const fs::path& dir : candidates) {
    if (fs::exists(dir / script, ec)) return (dir / script).string();
  }
  throw std::runtime_error("plotting script " + script + " not found (set GALVAPLAN_SCRIPTS_DIR)");
}

std::string Python() {
  if (const char* p = std::getenv("GALVAPLAN_PYTHON")) return p;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

}  // namespace

void RunPlotScript(const std::string& script, const std::vector<std::string>& args) {
  std::string command = ShellQuote(Python()) + " " + ShellQuote(FindScript(script));
  for (const std::string& a : args)
    command += " " + ShellQuote(a);
  command += " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run the plotting script");
  std::string output;
  std::array<char, 512> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe))
    output += buffer.data();
  const int status = ::pclose(pipe);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("plotting failed (" + script + "): " + output);
  }
}

}  // namespace galvaplan::cli
