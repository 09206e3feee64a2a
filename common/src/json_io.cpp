#include "srmpc/common/json_io.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/errno_text.h"
#include "srmpc/common/error.h"

namespace srmpc {

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("cannot read '" + path.string() + "': it is a directory");
  }
  errno = 0;
  std::ifstream in(path);
  if (!in) {
    const int e = errno;
    throw Error("cannot read '" + path.string() + "': " + ErrnoText(e, "open failed"));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return ParseJsonText(buffer.str(), path.string());
}

nlohmann::json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Turn the byte offset into line:column for the user.
    const size_t offset = e.byte == 0 ? 0 : std::min<size_t>(e.byte - 1, text.size());
    int line = 1, col = 1;
    for (size_t i = 0; i < offset; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw Error(source + ":" + std::to_string(line) + ":" + std::to_string(col) +
                ": invalid JSON (" + e.what() + ")");
  } catch (const nlohmann::json::exception& e) {
    // E.g. out_of_range 406 for a number like 1e400 that does not fit a double.
    throw Error(source + ": invalid JSON (" + e.what() + ")");
  }
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value) {
  WriteFileAtomically(path, value.dump(2) + "\n");
}

void CheckSchema(const nlohmann::json& j, const std::string& schema, int max_version,
                 const std::string& source) {
  if (!j.is_object() || !j.contains("schema") || !j["schema"].is_string()) {
    throw Error(source + ": field 'schema' is missing (expected \"" + schema + "\")");
  }
  if (j["schema"].get<std::string>() != schema) {
    throw Error(source + ": field 'schema' is \"" + j["schema"].get<std::string>() +
                "\", expected \"" + schema + "\"");
  }
  if (!j.contains("schema_version") || !j["schema_version"].is_number_integer()) {
    throw Error(source + ": field 'schema_version' is missing or not an integer");
  }
  // Compared as a 64-bit integer: a huge version must not wrap into the supported range.
  const nlohmann::json& version = j["schema_version"];
  const bool huge = version.is_number_unsigned() &&
                    version.get<std::uint64_t>() > static_cast<std::uint64_t>(max_version);
  const std::int64_t v = huge ? std::int64_t{max_version} + 1 : version.get<std::int64_t>();
  if (v < 1 || v > max_version) {
    throw Error(source + ": schema_version " + version.dump() + " is not supported (this is " +
                "srmpc reading versions 1.." + std::to_string(max_version) + ")");
  }
}

}  // namespace srmpc
