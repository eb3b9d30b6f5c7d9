// Shared pieces of the `galvaplan` command: exit statuses (docs/architecture.md, the command line)
// and usage errors.
#pragma once

#include <stdexcept>
#include <string>

namespace galvaplan::cli {

/// Exit statuses of every subcommand (docs/architecture.md, the command line).
enum ExitStatus : int {
  kExitSuccess = 0,    ///< the job ran and succeeded
  kExitJobFailed = 1,  ///< the job ran but failed (no plan, verification failed)
  kExitBadInput = 2,   ///< bad input or usage
};

/// Bad input or usage: reported on stderr, exit status 2, no output written.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace galvaplan::cli
