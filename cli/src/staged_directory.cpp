#include "staged_directory.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "cleanup.hpp"
#include "cli_common.hpp"

namespace galvaplan::cli {

namespace fs = std::filesystem;

void CheckOutputDirectory(const std::string& dir) {
  if (dir.empty()) throw UsageError("output directory is empty");
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw UsageError("output directory '" + dir + "' exists and is not a directory");
    }
    if (::access(dir.c_str(), W_OK) != 0) {
      throw UsageError("output directory '" + dir + "' is not writable");
    }
  }
}

StagedDirectory::StagedDirectory(std::string dir) : dir_(std::move(dir)) {
  if (dir_.empty()) throw UsageError("output directory is empty");
  std::error_code ec;
  if (fs::exists(dir_, ec)) {
    if (!fs::is_directory(dir_, ec)) {
      throw UsageError("output directory '" + dir_ + "' exists and is not a directory");
    }
  } else {
    if (!fs::create_directories(dir_, ec) || ec) {
      throw UsageError("cannot create output directory '" + dir_ + "': " + ec.message());
    }
    created_ = true;
    RegisterTemporary(dir_, /*directory=*/true);
  }
  if (::access(dir_.c_str(), W_OK) != 0) {
    throw UsageError("output directory '" + dir_ + "' is not writable");
  }
}

StagedDirectory::~StagedDirectory() {
  std::error_code ec;
  for (const std::string& scratch : scratch_) {
    fs::remove(scratch, ec);
    UnregisterTemporary(scratch);
  }
  for (const auto& [temp, target] : staged_) {
    if (!committed_) fs::remove(temp, ec);
    UnregisterTemporary(temp);
  }
  if (created_) {
    if (!committed_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
    UnregisterTemporary(dir_);
  }
}

std::string StagedDirectory::Stage(const std::string& name) {
  // Never replace what is not a regular file (a FIFO, a device, a symlink) with one.
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(Target(name), ec);
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    throw UsageError("output '" + Target(name) + "' exists and is not a regular file");
  }
  const std::string temp = dir_ + "/." + name + ".tmp." + std::to_string(::getpid());
  staged_.emplace_back(temp, Target(name));
  RegisterTemporary(temp);
  return temp;
}

std::string StagedDirectory::Scratch(const std::string& name) {
  scratch_.push_back(dir_ + "/." + name + ".scratch." + std::to_string(::getpid()));
  RegisterTemporary(scratch_.back());
  return scratch_.back();
}

void StagedDirectory::Commit() {
  std::error_code ec;
  for (const auto& [temp, target] : staged_) {
    if (!fs::exists(temp, ec)) throw std::runtime_error("output '" + target + "' was not produced");
  }
  for (const auto& [temp, target] : staged_) {
    if (std::rename(temp.c_str(), target.c_str()) != 0) {
      throw std::runtime_error("cannot write '" + target + "'");
    }
  }
  committed_ = true;
}

}  // namespace galvaplan::cli
