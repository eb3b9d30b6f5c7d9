// OMPL's messages, chosen per thread (private).
//
// OMPL has one process-wide log level and output handler. galvaplan used to set the level at
// every Plan() call from Options::verbose: a data race when plans run in several threads of one
// process (a controller re-planning beside an offline planner), and one thread's option switched
// the other's output. Instead a handler is installed once, with the level at LOG_INFO, and it
// passes a message on only when the thread that logged it is inside a verbose plan. A host that
// installs its own OMPL output handler afterwards takes OMPL's output over.
#pragma once

namespace galvaplan::planners::detail {

/// While alive, OMPL's messages from this thread are printed (verbose: warnings and errors to
/// stderr, the rest to stdout, with OMPL's own prefixes) or dropped. Nests; restores the
/// previous choice on destruction.
class OmplMessagesForThisThread {
 public:
  explicit OmplMessagesForThisThread(bool verbose);
  ~OmplMessagesForThisThread();
  OmplMessagesForThisThread(const OmplMessagesForThisThread&) = delete;
  OmplMessagesForThisThread& operator=(const OmplMessagesForThisThread&) = delete;

 private:
  bool previous_;
};

}  // namespace galvaplan::planners::detail
