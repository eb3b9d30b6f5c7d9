// A set of output files in one directory that appear together or not at all. Each file is
// written to a hidden temporary beside its target (Stage); Commit() renames them all. If the
// object is destroyed uncommitted, the temporaries are removed, and so is the directory when
// this object created it and it is empty.
#pragma once

#include <string>
#include <vector>

namespace galvaplan::cli {

/// Throws UsageError when `dir` cannot be an output directory (it exists and is not a
/// directory, or is not writable); creates nothing. For commands to call before their work.
void CheckOutputDirectory(const std::string& dir);

class StagedDirectory {
 public:
  /// Creates `dir` if it does not exist. Throws UsageError if it cannot, or if it is a file.
  explicit StagedDirectory(std::string dir);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Path of the temporary for output file `name` (a plain file name inside the directory).
  std::string Stage(const std::string& name);
  /// Path of a hidden scratch file for `name` beside the outputs: never committed, always
  /// removed when this object is destroyed.
  std::string Scratch(const std::string& name);
  /// Final path of output file `name`.
  std::string Target(const std::string& name) const { return dir_ + "/" + name; }
  /// Renames every staged temporary onto its target. Throws std::runtime_error if one is
  /// missing or a rename fails (the others are then removed too).
  void Commit();

 private:
  std::string dir_;
  bool created_ = false;
  bool committed_ = false;
  std::vector<std::pair<std::string, std::string>> staged_;  // temporary, target
  std::vector<std::string> scratch_;
};

}  // namespace galvaplan::cli
