// Reading and writing srmpc's JSON files. Each format we define carries a schema name and an
// integer version; ReadJsonFile checks both so that a wrong or newer file fails clearly.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "srmpc/common/json_reader.h"

namespace srmpc {

// Parses a JSON file; throws srmpc::Error with the file name, line and column on a syntax error.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

// Parses JSON text the same way; `source` names it in messages ("source:line:col: invalid
// JSON (...)"), e.g. "<pickle>" or an option string's origin.
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// Writes JSON atomically (2-space indent, doubles with round-trip precision).
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value);

// Throws srmpc::Error unless j["schema"] == schema and 1 <= j["schema_version"] <= max_version.
void CheckSchema(const nlohmann::json& j, const std::string& schema, int max_version,
                 const std::string& source);

// Typed field access: srmpc/common/json_reader.h (JsonReader).

}  // namespace srmpc
