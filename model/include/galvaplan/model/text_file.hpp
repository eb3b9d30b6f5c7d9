// Reading a whole text file with a size cap: a reader never grows without bound
// on /dev/zero, /dev/urandom or a file that is not what it claims.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>

namespace galvaplan::model {

/// The cap every input file is read up to: 64 MiB.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{64} << 20;

/// Reads `path` whole; throws Error (constructed from a message naming the file) when it is a
/// directory, cannot be opened, is longer than kMaxInputFileBytes or contains a NUL byte.
/// `what` names the expected content ("a scenario file (YAML)").
template <typename Error>
std::string ReadTextFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(path + ": is a directory; expected " + what);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open it; expected " + what);
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxInputFileBytes) {
      throw Error(path + ": larger than 64 MiB (or endless); expected " + what);
    }
  }
  if (text.find('\0') != std::string::npos) {
    throw Error(path + ": contains a NUL byte; expected " + what);
  }
  return text;
}

}  // namespace galvaplan::model
