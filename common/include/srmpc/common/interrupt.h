// What happens when a program is interrupted (SIGINT, SIGTERM, SIGHUP): no partial output may
// stay behind (docs/reliability.md, "Signals"). Writers register the temporaries and staging
// folders they create while those exist, and hold the output-commit lock while they rename
// finished outputs into place. On a signal, InstallInterruptHandling's watcher thread sets the
// stop flag, waits for a commit in progress to end, removes every registered path and ends the
// process with 128 + the signal number -- within milliseconds, whatever the command is doing.
#pragma once

#include <atomic>
#include <filesystem>
#include <mutex>
#include <string>

namespace srmpc {

// Set (and never cleared) once a stop signal arrived. Long loops may poll it to stop early; the
// process ends anyway shortly after.
const std::atomic<bool>& StopRequested();

// What the interrupt removes for a registered path.
enum class CleanupKind {
  kFile,      // a temporary file
  kTree,      // a staging folder and everything in it
  kEmptyDir,  // a folder the command created: removed only if it is still empty
};

// Registers `path` for removal on interruption for the lifetime of the object (moves transfer
// the registration; Release() ends it early, e.g. once the temporary has been renamed).
class CleanupRegistration {
 public:
  CleanupRegistration() = default;
  CleanupRegistration(std::filesystem::path path, CleanupKind kind);
  ~CleanupRegistration();
  CleanupRegistration(CleanupRegistration&& other) noexcept;
  CleanupRegistration& operator=(CleanupRegistration&& other) noexcept;
  CleanupRegistration(const CleanupRegistration&) = delete;
  CleanupRegistration& operator=(const CleanupRegistration&) = delete;
  void Release();

 private:
  long id_ = 0;  // 0: nothing registered
};

// Held while finished outputs are renamed into place (AtomicFileWriter::Commit,
// AtomicFileSet::Commit, narx::OutputSet::Commit) and while a checkpointing command appends a
// complete record: the interrupt waits for it, so a set of outputs is either wholly in place or
// not at all. Recursive: a set's commit renames through AtomicFileWriter::Commit.
std::unique_lock<std::recursive_mutex> LockOutputCommit();

// Installs the handlers for SIGINT, SIGTERM and SIGHUP (once per process; later calls do
// nothing). `program` prefixes the message printed on interruption. A handler a command installs
// afterwards for one of these signals (srmpc fit for SIGINT/SIGTERM) replaces this one.
void InstallInterruptHandling(const std::string& program);

// "SIGINT", "SIGTERM", "SIGHUP", else "a signal".
const char* SignalName(int sig);

}  // namespace srmpc
