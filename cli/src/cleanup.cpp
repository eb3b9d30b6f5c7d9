#include "cleanup.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstring>
#include <mutex>

namespace galvaplan::cli {
namespace {

// Fixed storage the handler can read without allocating: a slot is in use while `used` is set.
constexpr std::size_t kSlots = 256, kPathMax = 4096;
struct Slot {
  std::atomic<bool> used{false};
  bool directory = false;
  char path[kPathMax];
};
std::array<Slot, kSlots> g_slots;
std::mutex g_mutex;  // for registering; the handler only reads

extern "C" void OnSignal(int sig) {
  for (Slot& s : g_slots)
    if (s.used.load() && !s.directory) ::unlink(s.path);  // async-signal-safe
  for (Slot& s : g_slots)
    if (s.used.load() && s.directory) ::rmdir(s.path);  // only when empty
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

void InstallCleanupHandlers() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP})
    std::signal(sig, OnSignal);
}

void RegisterTemporary(const std::string& path, bool directory) {
  if (path.size() + 1 > kPathMax) return;
  std::lock_guard lock(g_mutex);
  for (Slot& s : g_slots) {
    if (!s.used.load()) {
      std::memcpy(s.path, path.c_str(), path.size() + 1);
      s.directory = directory;
      s.used.store(true);
      return;
    }
  }
}

void UnregisterTemporary(const std::string& path) {
  std::lock_guard lock(g_mutex);
  for (Slot& s : g_slots) {
    if (s.used.load() && path == s.path) {
      s.used.store(false);
      return;
    }
  }
}

}  // namespace galvaplan::cli
