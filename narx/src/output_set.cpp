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

namespace {

using FileList = std::vector<std::pair<fs::path, std::string>>;

// Outputs never destroy (docs/reliability.md): the folder and every entry that would be
// replaced are checked against the command's inputs before anything is written.
void CheckTargets(const fs::path& out_dir, const FileList& files) {
  CheckOutputTarget(out_dir, OutputKind::kFolder, "output folder");
  std::set<fs::path> top_dirs, top_files;
  for (const auto& [rel, content] : files) {
    (std::next(rel.begin()) == rel.end() ? top_files : top_dirs).insert(*rel.begin());
  }
  for (const auto& d : top_dirs) CheckOutputTarget(out_dir / d, OutputKind::kDirectory);
  for (const auto& f : top_files) {
    if (!top_dirs.count(f)) CheckOutputTarget(out_dir / f, OutputKind::kFile);
  }
}

// Creates out_dir when it is missing; returns whether it existed before.
bool EnsureOutputDir(const fs::path& out_dir) {
  std::error_code ec;
  const bool existed = fs::exists(out_dir, ec);
  if (existed && !fs::is_directory(out_dir, ec)) {
    throw Error("cannot write to '" + out_dir.string() + "': it exists and is not a directory");
  }
  fs::create_directories(out_dir, ec);
  if (ec) {
    throw Error("cannot create output directory '" + out_dir.string() + "': " + ec.message());
  }
  return existed;
}

// A staging folder name no other commit (thread or process) uses at the same time.
fs::path StagingPath(const fs::path& out_dir) {
  static std::atomic<unsigned> counter{0};
  return out_dir /
         (".srmpc-staging-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" +
          std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
}

// One commit in progress: the files are written into `staging` first, then each top-level unit
// is renamed into out_dir (an entry it replaces is moved aside into staging), and Rollback puts
// everything back as it was.
struct CommitTransaction {
  fs::path out_dir;
  fs::path staging;
  bool out_dir_existed = false;
  std::vector<std::pair<fs::path, fs::path>> moved_old;  // (backup in staging, original)
  std::vector<fs::path> placed;

  void CreateStaging() const {
    std::error_code ec;
    fs::create_directory(staging, ec);
    if (ec) {
      throw Error("cannot write into output directory '" + out_dir.string() + "': " + ec.message());
    }
  }

  // Writes every file under staging; returns the top-level units to move into place.
  std::set<fs::path> Stage(const FileList& files) const {
    std::set<fs::path> units;
    std::error_code ec;
    for (const auto& [rel, content] : files) {
      const fs::path target = staging / rel;
      fs::create_directories(target.parent_path(), ec);
      if (ec) throw Error("cannot create '" + target.parent_path().string() + "': " + ec.message());
      WriteFileAtomically(target, content);
      units.insert(*rel.begin());
    }
    return units;
  }

  void Place(const std::set<fs::path>& units) {
    const fs::path backups = staging / ".replaced";
    std::error_code ec;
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
  }

  void Rollback() const {
    std::error_code ignore;
    for (const auto& p : placed) fs::remove_all(p, ignore);
    for (const auto& [backup, original] : moved_old) fs::rename(backup, original, ignore);
    fs::remove_all(staging, ignore);
    if (!out_dir_existed) fs::remove(out_dir, ignore);  // only if still empty
  }
};

}  // namespace

void OutputSet::Commit(const fs::path& out_dir) const {
  CheckTargets(out_dir, files_);
  CommitTransaction commit;
  commit.out_dir = out_dir;
  commit.out_dir_existed = EnsureOutputDir(out_dir);
  // An interrupt removes the staging folder and a folder made here (docs/reliability.md).
  CleanupRegistration created_dir;
  if (!commit.out_dir_existed) created_dir = CleanupRegistration(out_dir, CleanupKind::kEmptyDir);
  commit.staging = StagingPath(out_dir);
  CleanupRegistration staging_cleanup;
  // Held from the first rename on, through a rollback: staging then holds the replaced entries.
  std::unique_lock<std::recursive_mutex> commit_lock(LockOutputCommit());
  commit_lock.unlock();
  try {
    commit.CreateStaging();
    staging_cleanup = CleanupRegistration(commit.staging, CleanupKind::kTree);
    const std::set<fs::path> units = commit.Stage(files_);
    commit_lock.lock();
    commit.Place(units);
  } catch (...) {
    commit.Rollback();
    throw;
  }
  std::error_code ec;
  fs::remove_all(commit.staging, ec);
}

}  // namespace srmpc::narx
