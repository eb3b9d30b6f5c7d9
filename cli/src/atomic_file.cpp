#include "atomic_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "cleanup.hpp"
#include "cli_common.hpp"

namespace galvaplan::cli {

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temp_path_(path_ + ".tmp." + std::to_string(::getpid())) {
  if (path_.empty()) throw UsageError("output path is empty");
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::symlink_status(path_, ec);
  if (std::filesystem::is_directory(st)) {
    throw UsageError("output path '" + path_ + "' is a directory; expected a file name");
  }
  // Never replace what is not a regular file (a FIFO, a device such as /dev/null, a symlink)
  // with one: the rename would destroy it.
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) {
    throw UsageError("output path '" + path_ + "' exists and is not a regular file");
  }
  RegisterTemporary(temp_path_);
  out_.open(temp_path_, std::ios::out | std::ios::trunc);
  if (!out_) {
    throw UsageError("cannot write output file '" + path_ +
                     "' (does its directory exist and is it writable?)");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
  UnregisterTemporary(temp_path_);
}

void AtomicFile::Commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
    throw std::runtime_error("failed to write output file '" + path_ + "'");
  }
  committed_ = true;
}

}  // namespace galvaplan::cli
