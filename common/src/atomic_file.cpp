#include "srmpc/common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "srmpc/common/error.h"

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
  const auto parent = path_.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error("cannot write '" + path_.string() + "': directory '" + parent.string() +
                "' does not exist");
  }
  out_.open(temp_path_, std::ios::out | std::ios::trunc);
  if (!out_) {
    throw Error("cannot write '" + path_.string() + "': " + std::strerror(errno));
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

void AtomicFileWriter::Commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  std::error_code ec;
  if (!ok) {
    std::filesystem::remove(temp_path_, ec);
    throw Error("cannot write '" + path_.string() + "': write failed (disk full?)");
  }
  std::filesystem::rename(temp_path_, path_, ec);
  if (ec) {
    std::filesystem::remove(temp_path_, ec);
    throw Error("cannot write '" + path_.string() + "': " + ec.message());
  }
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  AtomicFileWriter writer(path);
  writer.stream() << content;
  writer.Commit();
}

}  // namespace srmpc
