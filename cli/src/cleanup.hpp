// Temporary outputs removed on every exit path, signals included: StagedDirectory and
// AtomicFile register their temporaries here, and an interrupted command (SIGINT, SIGTERM,
// SIGHUP) unlinks them before it dies with the signal.
#pragma once

#include <string>

namespace galvaplan::cli {

/// Installs the handlers (once, from main).
void InstallCleanupHandlers();
/// Registers `path` to be removed if a signal ends the process (at most 256 at a time);
/// directories are removed after the files, when empty.
void RegisterTemporary(const std::string& path, bool directory = false);
/// Forgets `path` (it was renamed onto its target or removed).
void UnregisterTemporary(const std::string& path);

}  // namespace galvaplan::cli
