// Writing files so that a reader never sees half of one: everything goes to a temporary file
// in the destination folder, which is renamed over the target only once it is complete.
#pragma once

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "srmpc/common/interrupt.h"

namespace srmpc {

// Every target goes through CheckOutputTarget (output_guard.h) first: an existing symlink,
// directory, FIFO or device, or a registered input of the command, is refused.

// Writes `content` to `path` atomically. Throws srmpc::Error naming the path on failure; on
// failure no file (and no temporary) is left behind.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// A stream for large outputs. Write to stream(), then Commit(); if the object is destroyed
// without Commit() (an exception, an early return), the temporary file is removed and the
// target is untouched.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ofstream& stream() { return out_; }
  // Flushes, checks the stream, and renames the temporary over the target. Throws srmpc::Error.
  void Commit();
  // Flushes, checks and closes the temporary without renaming it (Commit does the rest).
  void Finish();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  std::ofstream out_;
  CleanupRegistration cleanup_;  // the temporary, removed if the process is interrupted
  bool committed_ = false;
  bool finished_ = false;
};

// Several files that appear together or not at all (a run folder's samples.csv, scenario.json
// and summary.json; a front and its CSV table). Add() opens every temporary (so every target is
// checked before anything is written); Commit() finishes all of them and only then renames
// them into place. When a rename fails, the targets already renamed are rolled back: a file
// that did not exist before is removed, a replaced one gets its previous content back (a hard
// link, else a copy, taken before the rename). Destroyed without Commit(): no target touched.
class AtomicFileSet {
 public:
  std::ofstream& Add(const std::filesystem::path& path);
  void Add(const std::filesystem::path& path, const std::string& content);
  void Commit();

 private:
  std::vector<std::unique_ptr<AtomicFileWriter>> writers_;
};

}  // namespace srmpc
