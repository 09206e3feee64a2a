// The one typed JSON field reader of srmpc. A JsonReader is a view of one JSON value that knows
// the file it came from and its path inside that file, so that every error a user can cause
// names both:
//   "front.json: models[2].scaler.variables.H.scale: must be a finite number (got "x")".
// Every format reader (fronts, options, manifests, data sets, scalers, scenarios, summaries,
// campaign configs, checkpoints) reads its fields through it; the required getters throw
// srmpc::Error, the optional ones return the fallback only when the field is absent (a field
// that is present with the wrong type is still an error).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace srmpc {

class JsonReader {
 public:
  // `value` must outlive the reader. `file` names the source in messages (a file name, or e.g.
  // "campaign config"); `path` is the JSON path of `value` inside it, "" for the document.
  JsonReader(const nlohmann::json& value, std::string file, std::string path = "");

  const nlohmann::json& json() const { return *value_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  // "file: path" ("file" at the document root): the prefix of every message.
  std::string Where() const;
  // Where() of member `key`.
  std::string Where(const std::string& key) const;
  // Throws srmpc::Error("<Where()>: <message>").
  [[noreturn]] void Fail(const std::string& message) const;
  // Throws srmpc::Error("<Where(key)>: <message>").
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  // --- This value itself.
  bool IsObject() const { return value_->is_object(); }
  bool IsArray() const { return value_->is_array(); }
  const JsonReader& RequireObject() const;  // throws unless an object
  const JsonReader& RequireArray() const;   // throws unless an array
  double AsNumber() const;                  // any JSON number
  double AsFiniteNumber() const;            // a number that is not nan/inf
  std::int64_t AsInteger(std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                         std::int64_t hi = std::numeric_limits<std::int64_t>::max()) const;
  std::uint64_t AsUnsigned() const;  // a non-negative integer up to 2^64 - 1 (seeds)
  std::string AsString() const;
  bool AsBool() const;
  // Number of elements of an array or members of an object (0 for other values).
  std::size_t size() const { return value_->size(); }
  // Element i of an array (path "path[i]"); throws when out of range.
  JsonReader operator[](std::size_t i) const;
  // Elements of an array, each with its path.
  std::vector<JsonReader> Elements() const;
  // Members of an object in the order nlohmann::json keeps them (sorted by key).
  std::vector<std::pair<std::string, JsonReader>> Members() const;

  // --- Members of an object (the reader must be an object for the required ones).
  bool Has(const std::string& key) const;
  JsonReader At(const std::string& key) const;  // required, any type
  std::optional<JsonReader> Find(const std::string& key) const;
  JsonReader Object(const std::string& key) const;  // required object
  std::optional<JsonReader> OptionalObject(const std::string& key) const;
  JsonReader Array(const std::string& key) const;  // required array
  std::optional<JsonReader> OptionalArray(const std::string& key) const;

  double Number(const std::string& key) const;
  double Number(const std::string& key, double fallback) const;
  // A required number where null stands for "not measured": null reads as NaN.
  double NumberOrNull(const std::string& key) const;
  double FiniteNumber(const std::string& key) const;
  double FiniteNumber(const std::string& key, double fallback) const;
  std::int64_t Integer(const std::string& key,
                       std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                       std::int64_t hi = std::numeric_limits<std::int64_t>::max()) const;
  std::int64_t Integer(const std::string& key, std::int64_t fallback, std::int64_t lo,
                       std::int64_t hi) const;
  // Integer() narrowed to int: the range is clamped to int's.
  int Int(const std::string& key, int lo = std::numeric_limits<int>::min(),
          int hi = std::numeric_limits<int>::max()) const;
  int Int(const std::string& key, int fallback, int lo, int hi) const;
  std::uint64_t Unsigned(const std::string& key) const;
  std::uint64_t Unsigned(const std::string& key, std::uint64_t fallback) const;
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  bool Bool(const std::string& key) const;
  bool Bool(const std::string& key, bool fallback) const;
  // A required array of strings / finite numbers.
  std::vector<std::string> StringArray(const std::string& key) const;
  std::vector<double> FiniteNumberArray(const std::string& key) const;

 private:
  JsonReader Child(const std::string& key) const;  // no checks
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

}  // namespace srmpc
