// All-or-nothing writing of a set of files (the datasets or campaigns of one command). Files
// are staged in memory, written (each atomically) into a hidden staging folder inside the
// output directory, and only then moved into place entry by entry; on any error the staging
// folder is removed and the output directory is left as it was.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace srmpc::narx {

class OutputSet {
 public:
  // `relative_path` is inside the output directory, e.g. "H/train.csv"; it must be relative and
  // must not contain "..". Its first component is the unit that Commit moves into place.
  void Add(const std::filesystem::path& relative_path, std::string content);
  const std::vector<std::pair<std::filesystem::path, std::string>>& files() const { return files_; }

  // Writes everything under `out_dir` (created if needed). Existing entries with the same
  // top-level name are replaced. Throws srmpc::Error naming the path that failed; then nothing
  // new is left in out_dir (and an out_dir created here is removed again).
  void Commit(const std::filesystem::path& out_dir) const;

 private:
  std::vector<std::pair<std::filesystem::path, std::string>> files_;
};

}  // namespace srmpc::narx
