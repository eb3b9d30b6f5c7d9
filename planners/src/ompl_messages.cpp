#include "ompl_messages.hpp"

#include <ompl/util/Console.h>

#include <cstdio>
#include <mutex>
#include <string>

namespace galvaplan::planners::detail {
namespace {

thread_local bool t_verbose = false;

class PerThreadHandler final : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (!t_verbose) return;
    std::FILE* out = level >= ompl::msg::LOG_WARN ? stderr : stdout;
    const char* prefix = level >= ompl::msg::LOG_ERROR  ? "Error:   "
                         : level >= ompl::msg::LOG_WARN ? "Warning: "
                         : level >= ompl::msg::LOG_INFO ? "Info:    "
                                                        : "Debug:   ";
    std::fprintf(out, "%s%s\n", prefix, text.c_str());
    std::fflush(out);
  }
};

void InstallOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    static PerThreadHandler handler;
    ompl::msg::useOutputHandler(&handler);
    ompl::msg::setLogLevel(ompl::msg::LOG_INFO);
  });
}

}  // namespace

OmplMessagesForThisThread::OmplMessagesForThisThread(bool verbose) : previous_(t_verbose) {
  InstallOnce();
  t_verbose = verbose;
}

OmplMessagesForThisThread::~OmplMessagesForThisThread() {
  t_verbose = previous_;
}

}  // namespace galvaplan::planners::detail
