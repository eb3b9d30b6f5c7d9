// Output files that appear whole or not at all: content goes to a temporary file beside the
// target, which is renamed over the target only on Commit(). Destroyed uncommitted, the
// temporary is removed.
#pragma once

#include <fstream>
#include <string>

namespace galvaplan::cli {

class AtomicFile {
 public:
  /// Opens a temporary beside `path`. Throws UsageError if it cannot be created (e.g. the
  /// directory does not exist), naming the path.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  /// Flushes, closes and renames the temporary onto the target. Throws std::runtime_error on
  /// an I/O failure (the temporary is removed).
  void Commit();

 private:
  std::string path_, temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace galvaplan::cli
