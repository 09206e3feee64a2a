#include "srmpc/common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "srmpc/common/errno_text.h"
#include "srmpc/common/error.h"
#include "srmpc/common/output_guard.h"

namespace srmpc {
namespace {

// A temporary name beside the target (same filesystem, so rename() is atomic), unique per
// process and per call.
std::filesystem::path TempPathFor(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return tmp;
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path)
    : path_(std::move(path)), temp_path_(TempPathFor(path_)) {
  CheckOutputTarget(path_, OutputKind::kFile);
  const auto parent = path_.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error("cannot write '" + path_.string() + "': directory '" + parent.string() +
                "' does not exist");
  }
  cleanup_ = CleanupRegistration(temp_path_, CleanupKind::kFile);
  errno = 0;
  out_.open(temp_path_, std::ios::out | std::ios::trunc);
  if (!out_) {
    const int e = errno;
    throw Error("cannot write '" + path_.string() + "': cannot create the temporary file '" +
                temp_path_.string() + "': " + ErrnoText(e, "open failed"));
  }
  out_.precision(17);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

void AtomicFileWriter::Finish() {
  if (finished_) return;
  finished_ = true;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
    throw Error("cannot write '" + path_.string() + "': write failed (disk full?)");
  }
}

void AtomicFileWriter::Commit() {
  Finish();
  const auto commit_lock = LockOutputCommit();  // an interrupt waits for the rename
  std::error_code ec;
  try {
    CheckOutputTarget(path_, OutputKind::kFile);  // again: the target may have appeared meanwhile
  } catch (...) {
    std::filesystem::remove(temp_path_, ec);
    throw;
  }
  std::filesystem::rename(temp_path_, path_, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(temp_path_, ec);
    throw Error("cannot write '" + path_.string() + "': " + why);
  }
  committed_ = true;
  cleanup_.Release();
}

std::ofstream& AtomicFileSet::Add(const std::filesystem::path& path) {
  writers_.push_back(std::make_unique<AtomicFileWriter>(path));
  return writers_.back()->stream();
}

void AtomicFileSet::Add(const std::filesystem::path& path, const std::string& content) {
  Add(path) << content;
}

void AtomicFileSet::Commit() {
  for (auto& w : writers_) w->Finish();  // every file complete before any is renamed
  // Renames, backups and any rollback happen under the commit lock: an interrupt sees the set
  // either before or after, never half-renamed (docs/reliability.md, "Signals").
  const auto commit_lock = LockOutputCommit();
  struct Done {
    std::filesystem::path target;
    std::filesystem::path backup;  // empty: the target did not exist before
  };
  std::vector<Done> done;
  std::vector<std::filesystem::path> backups;
  const auto drop_backups = [&] {
    std::error_code ignore;
    for (const auto& b : backups) std::filesystem::remove(b, ignore);
  };
  try {
    for (auto& w : writers_) {
      std::error_code ec;
      std::filesystem::path backup;
      CheckOutputTarget(w->path(), OutputKind::kFile);  // before taking a backup of it
      if (std::filesystem::exists(std::filesystem::symlink_status(w->path(), ec))) {
        backup = TempPathFor(w->path());
        backup += ".old";
        std::filesystem::create_hard_link(w->path(), backup, ec);
        if (ec) {
          ec.clear();
          std::filesystem::copy_file(w->path(), backup, ec);
        }
        if (ec) {
          throw Error("cannot replace '" + w->path().string() +
                      "': cannot keep its previous content for a rollback: " + ec.message());
        }
        backups.push_back(backup);
      }
      w->Commit();
      done.push_back({w->path(), backup});
    }
  } catch (...) {
    std::error_code ignore;
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      if (it->backup.empty()) {
        std::filesystem::remove(it->target, ignore);
      } else {
        std::filesystem::rename(it->backup, it->target, ignore);
      }
    }
    drop_backups();
    writers_.clear();  // removes the temporaries not renamed
    throw;
  }
  drop_backups();
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  AtomicFileWriter writer(path);
  writer.stream() << content;
  writer.Commit();
}

}  // namespace srmpc
