#include "srmpc/common/output_guard.h"

#include <mutex>
#include <system_error>
#include <vector>

#include "srmpc/common/error.h"

namespace srmpc {
namespace fs = std::filesystem;
namespace {

struct Input {
  fs::path path;      // as given
  fs::path resolved;  // weakly_canonical
  std::string label;
  bool tree = false;
};

std::mutex& Mutex() {
  static std::mutex m;
  return m;
}

std::vector<Input>& Inputs() {
  static std::vector<Input> inputs;
  return inputs;
}

fs::path Resolve(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p, ec).lexically_normal();
  return r.lexically_normal();
}

// `inner` lies strictly inside `outer` (both resolved).
bool Inside(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty() && std::next(o) == outer.end()) break;  // trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return i != inner.end() && !(i->empty() && std::next(i) == inner.end());
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

std::string KindName(fs::file_type t) {
  switch (t) {
    case fs::file_type::directory:
      return "a directory";
    case fs::file_type::symlink:
      return "a symbolic link";
    case fs::file_type::block:
      return "a block device";
    case fs::file_type::character:
      return "a character device";
    case fs::file_type::fifo:
      return "a FIFO (named pipe)";
    case fs::file_type::socket:
      return "a socket";
    case fs::file_type::regular:
      return "a regular file";
    default:
      return "not a regular file";
  }
}

}  // namespace

bool SamePath(const fs::path& a, const fs::path& b) {
  if (Resolve(a) == Resolve(b)) return true;
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

void ProtectInput(const fs::path& path, const std::string& label) {
  if (path.empty()) return;
  std::lock_guard<std::mutex> lock(Mutex());
  Inputs().push_back({path, Resolve(path), label, false});
}

void ProtectInputTree(const fs::path& dir, const std::string& label) {
  if (dir.empty()) return;
  std::lock_guard<std::mutex> lock(Mutex());
  Inputs().push_back({dir, Resolve(dir), label, true});
}

void ClearProtectedInputs() {
  std::lock_guard<std::mutex> lock(Mutex());
  Inputs().clear();
}

void CheckOutputTarget(const fs::path& target, OutputKind kind, const std::string& label) {
  const std::string name = (label.empty() ? "" : label + " ") + Quote(target);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  const bool exists = !ec && fs::exists(st);
  if (exists) {
    const fs::file_type t = st.type();
    if (t == fs::file_type::symlink) {
      throw Error("refusing to write " + name +
                  ": it is a symbolic link (srmpc never writes through or replaces a symlink; "
                  "remove it or choose another path)");
    }
    const bool ok =
        kind == OutputKind::kFile ? t == fs::file_type::regular : t == fs::file_type::directory;
    if (!ok && kind != OutputKind::kFile && t == fs::file_type::regular) {
      throw Error("refusing to write " + name + ": it exists and is a file, not a directory");
    }
    if (!ok) {
      throw Error("refusing to write " + name + ": it exists and is " + KindName(t) +
                  (kind == OutputKind::kFile ? ", not a regular file" : ", not a directory"));
    }
  }
  const fs::path resolved = Resolve(target);
  std::lock_guard<std::mutex> lock(Mutex());
  for (const auto& in : Inputs()) {
    const std::string what =
        "the input " + (in.label.empty() ? "" : in.label + " ") + Quote(in.path);
    bool same = resolved == in.resolved;
    if (!same && exists) {
      std::error_code eq;
      same = fs::exists(in.path, eq) && fs::equivalent(target, in.path, eq) && !eq;
    }
    if (same) {
      throw Error("refusing to write " + name + ": it is " + what +
                  " (an output may not replace an input of the same command)");
    }
    if (kind == OutputKind::kFolder) continue;  // entries written into it are checked one by one
    if (Inside(in.resolved, resolved)) {
      throw Error("refusing to write " + name + ": it contains " + what +
                  " (an output may not replace an input of the same command)");
    }
    if (in.tree && exists && Inside(resolved, in.resolved)) {
      throw Error("refusing to write " + name + ": it is an existing " +
                  (kind == OutputKind::kFile ? "file" : "folder") + " inside " + what +
                  " (an output may not replace an input of the same command)");
    }
  }
}

}  // namespace srmpc
