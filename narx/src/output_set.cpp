#include "srmpc/narx/output_set.h"

#include <atomic>
#include <chrono>
#include <set>
#include <system_error>

#include <unistd.h>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/interrupt.h"
#include "srmpc/common/output_guard.h"

namespace srmpc::narx {
namespace fs = std::filesystem;

void OutputSet::Add(const fs::path& relative_path, std::string content) {
  if (relative_path.empty() || relative_path.is_absolute()) {
    throw Error("output set: '" + relative_path.string() + "' must be a relative path");
  }
  for (const auto& part : relative_path) {
    if (part == "..") throw Error("output set: '" + relative_path.string() + "' contains '..'");
  }
  files_.emplace_back(relative_path, std::move(content));
}

void OutputSet::Commit(const fs::path& out_dir) const {
  // Outputs never destroy (docs/reliability.md): the folder and every entry that would be
  // replaced are checked against the command's inputs before anything is written.
  CheckOutputTarget(out_dir, OutputKind::kFolder, "output folder");
  {
    std::set<fs::path> dirs, files;
    for (const auto& [rel, content] : files_) {
      (std::next(rel.begin()) == rel.end() ? files : dirs).insert(*rel.begin());
    }
    for (const auto& d : dirs) CheckOutputTarget(out_dir / d, OutputKind::kDirectory);
    for (const auto& f : files) {
      if (!dirs.count(f)) CheckOutputTarget(out_dir / f, OutputKind::kFile);
    }
  }
  std::error_code ec;
  const bool existed = fs::exists(out_dir, ec);
  if (existed && !fs::is_directory(out_dir, ec)) {
    throw Error("cannot write to '" + out_dir.string() + "': it exists and is not a directory");
  }
  fs::create_directories(out_dir, ec);
  if (ec) {
    throw Error("cannot create output directory '" + out_dir.string() + "': " + ec.message());
  }
  // An interrupt removes the staging folder and a folder made here (docs/reliability.md).
  CleanupRegistration created_dir;
  if (!existed) created_dir = CleanupRegistration(out_dir, CleanupKind::kEmptyDir);
  static std::atomic<unsigned> counter{0};
  const fs::path staging =
      out_dir / (".srmpc-staging-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                 "-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::vector<std::pair<fs::path, fs::path>> moved_old;  // (backup in staging, original)
  std::vector<fs::path> placed;
  const auto rollback = [&] {
    std::error_code ignore;
    for (const auto& p : placed) fs::remove_all(p, ignore);
    for (const auto& [backup, original] : moved_old) fs::rename(backup, original, ignore);
    fs::remove_all(staging, ignore);
    if (!existed) fs::remove(out_dir, ignore);  // only if still empty
  };
  CleanupRegistration staging_cleanup;
  // Held from the first rename on, through a rollback: staging then holds the replaced entries.
  std::unique_lock<std::recursive_mutex> commit_lock(LockOutputCommit());
  commit_lock.unlock();
  try {
    fs::create_directory(staging, ec);
    if (ec) {
      throw Error("cannot write into output directory '" + out_dir.string() + "': " + ec.message());
    }
    staging_cleanup = CleanupRegistration(staging, CleanupKind::kTree);
    std::set<fs::path> units;
    for (const auto& [rel, content] : files_) {
      const fs::path target = staging / rel;
      fs::create_directories(target.parent_path(), ec);
      if (ec) throw Error("cannot create '" + target.parent_path().string() + "': " + ec.message());
      WriteFileAtomically(target, content);
      units.insert(*rel.begin());
    }
    commit_lock.lock();
    const fs::path backups = staging / ".replaced";
    for (const auto& unit : units) {
      const fs::path final_path = out_dir / unit;
      if (fs::exists(final_path, ec)) {
        fs::create_directories(backups, ec);
        const fs::path backup = backups / unit;
        fs::rename(final_path, backup, ec);
        if (ec) throw Error("cannot replace '" + final_path.string() + "': " + ec.message());
        moved_old.emplace_back(backup, final_path);
      }
      fs::rename(staging / unit, final_path, ec);
      if (ec) throw Error("cannot move '" + final_path.string() + "' into place: " + ec.message());
      placed.push_back(final_path);
    }
  } catch (...) {
    rollback();
    throw;
  }
  fs::remove_all(staging, ec);
}

}  // namespace srmpc::narx
