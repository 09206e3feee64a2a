#include "srmpc/common/interrupt.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

namespace srmpc {
namespace {

namespace fs = std::filesystem;

// Everything here is allocated once and never destroyed: the watcher thread may still use it
// while the process runs its exit-time destructors.
struct State {
  std::atomic<bool> stop{false};
  std::atomic<int> signal{0};
  int pipe_fds[2] = {-1, -1};
  std::mutex registry_mutex;
  std::map<long, std::pair<fs::path, CleanupKind>> registry;
  long next_id = 1;
  std::recursive_mutex commit_mutex;
  std::string program = "srmpc";
  std::once_flag installed;
};

State& S() {
  static State* s = new State;
  return *s;
}

// Async-signal-safe: a lock-free store and a write to the self-pipe; the watcher does the rest.
extern "C" void OnStopSignal(int sig) {
  State& s = S();
  s.stop.store(true);
  int expected = 0;
  s.signal.compare_exchange_strong(expected, sig);
  const char byte = 1;
  const ssize_t r = ::write(s.pipe_fds[1], &byte, 1);
  (void)r;
}

// Removes the registered paths: files and staging trees first, then the folders the command
// created (newest first, so a folder made inside another goes before it), each only if empty.
int RemoveRegistered(State& s) {
  std::lock_guard<std::mutex> lock(s.registry_mutex);
  int removed = 0;
  std::error_code ec;
  for (const auto& [id, entry] : s.registry) {
    if (entry.second == CleanupKind::kFile && fs::remove(entry.first, ec)) ++removed;
    if (entry.second == CleanupKind::kTree && fs::remove_all(entry.first, ec) > 0) ++removed;
  }
  for (auto it = s.registry.rbegin(); it != s.registry.rend(); ++it) {
    if (it->second.second != CleanupKind::kEmptyDir) continue;
    if (fs::is_directory(it->second.first, ec) && fs::is_empty(it->second.first, ec) &&
        fs::remove(it->second.first, ec)) {
      ++removed;
    }
  }
  return removed;
}

[[noreturn]] void Watch() {
  State& s = S();
  char byte = 0;
  while (::read(s.pipe_fds[0], &byte, 1) < 0 && errno == EINTR) {
  }
  const int sig = s.signal.load();
  // A commit in progress ends first; none starts after this point.
  std::unique_lock<std::recursive_mutex> commit(s.commit_mutex);
  const int removed = RemoveRegistered(s);
  std::fprintf(stderr, "%s: interrupted by %s: stopped, %d unfinished output%s removed\n",
               s.program.c_str(), SignalName(sig), removed, removed == 1 ? "" : "s");
  std::fflush(stderr);
  std::_Exit(128 + sig);
}

}  // namespace

const std::atomic<bool>& StopRequested() { return S().stop; }

CleanupRegistration::CleanupRegistration(fs::path path, CleanupKind kind) {
  State& s = S();
  std::lock_guard<std::mutex> lock(s.registry_mutex);
  id_ = s.next_id++;
  s.registry.emplace(id_, std::make_pair(std::move(path), kind));
}

CleanupRegistration::~CleanupRegistration() { Release(); }

CleanupRegistration::CleanupRegistration(CleanupRegistration&& other) noexcept
    : id_(std::exchange(other.id_, 0)) {}

CleanupRegistration& CleanupRegistration::operator=(CleanupRegistration&& other) noexcept {
  if (this != &other) {
    Release();
    id_ = std::exchange(other.id_, 0);
  }
  return *this;
}

void CleanupRegistration::Release() {
  if (id_ == 0) return;
  State& s = S();
  std::lock_guard<std::mutex> lock(s.registry_mutex);
  s.registry.erase(id_);
  id_ = 0;
}

std::unique_lock<std::recursive_mutex> LockOutputCommit() {
  return std::unique_lock<std::recursive_mutex>(S().commit_mutex);
}

const char* SignalName(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
  }
  return "a signal";
}

void InstallInterruptHandling(const std::string& program) {
  State& s = S();
  std::call_once(s.installed, [&] {
    s.program = program;
    if (::pipe(s.pipe_fds) != 0) return;  // no handling: the default action (termination) stays
    ::fcntl(s.pipe_fds[0], F_SETFD, FD_CLOEXEC);
    ::fcntl(s.pipe_fds[1], F_SETFD, FD_CLOEXEC);
    // A burst of signals must not block the handler on a full pipe; one byte is enough.
    ::fcntl(s.pipe_fds[1], F_SETFL, ::fcntl(s.pipe_fds[1], F_GETFL) | O_NONBLOCK);
    std::thread(Watch).detach();
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;  // the command's own reads and writes go on until the watcher acts
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  });
}

}  // namespace srmpc
