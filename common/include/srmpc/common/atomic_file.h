// Writing files so that a reader never sees half of one: everything goes to a temporary file
// in the destination folder, which is renamed over the target only once it is complete.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace srmpc {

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

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace srmpc
