// A progress bar on stderr, drawn only when stderr is a terminal: the command line's display
// of the libraries' progress callbacks (the libraries print nothing).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace galvaplan::cli {

class ProgressBar {
 public:
  ProgressBar() : enabled_(::isatty(STDERR_FILENO) != 0) {}
  /// Draws done/total (at most every 100 ms, and at the end).
  void Update(int done, int total) {
    if (!enabled_ || finished_) return;
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const int width = 40, filled = total > 0 ? width * done / total : width;
    std::fprintf(stderr, "\r[%.*s%*s] %d/%d cells", filled,
                 "########################################", width - filled, "", done, total);
    if (done == total) {
      std::fprintf(stderr, "\n");
      finished_ = true;
    }
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace galvaplan::cli
