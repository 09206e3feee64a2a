#include "srmpc/common/json_reader.h"

#include <algorithm>
#include <cmath>

#include "srmpc/common/error.h"

namespace srmpc {
namespace {

// The offending value as the user wrote it, cut short so that a large array does not flood
// the message.
std::string Shown(const nlohmann::json& v) {
  std::string s = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

JsonReader::JsonReader(const nlohmann::json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

std::string JsonReader::Where() const {
  if (path_.empty()) return file_;
  if (file_.empty()) return path_;
  return file_ + ": " + path_;
}

std::string JsonReader::Where(const std::string& key) const { return Child(key).Where(); }

void JsonReader::Fail(const std::string& message) const { throw Error(Where() + ": " + message); }

void JsonReader::Fail(const std::string& key, const std::string& message) const {
  throw Error(Where(key) + ": " + message);
}

JsonReader JsonReader::Child(const std::string& key) const {
  static const nlohmann::json kNull;
  const nlohmann::json* v = &kNull;
  if (value_->is_object()) {
    const auto it = value_->find(key);
    if (it != value_->end()) v = &*it;
  }
  return JsonReader(*v, file_, path_.empty() ? key : path_ + "." + key);
}

const JsonReader& JsonReader::RequireObject() const {
  if (!IsObject()) Fail("must be an object (got " + Shown(*value_) + ")");
  return *this;
}

const JsonReader& JsonReader::RequireArray() const {
  if (!IsArray()) Fail("must be an array (got " + Shown(*value_) + ")");
  return *this;
}

double JsonReader::AsNumber() const {
  if (!value_->is_number()) Fail("must be a number (got " + Shown(*value_) + ")");
  return value_->get<double>();
}

double JsonReader::AsFiniteNumber() const {
  // A JSON document cannot spell nan or inf, but a value built in memory can hold them.
  if (!value_->is_number() || !std::isfinite(value_->get<double>())) {
    Fail("must be a finite number (got " + Shown(*value_) + ")");
  }
  return value_->get<double>();
}

std::int64_t JsonReader::AsInteger(std::int64_t lo, std::int64_t hi) const {
  using Limits = std::numeric_limits<std::int64_t>;
  const std::string range = lo == Limits::min() && hi == Limits::max()
                                ? std::string("an integer")
                                : "an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
  if (!value_->is_number_integer()) Fail("must be " + range + " (got " + Shown(*value_) + ")");
  const bool too_big = value_->is_number_unsigned() &&
                       value_->get<std::uint64_t>() >
                           static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::int64_t v = too_big ? 0 : value_->get<std::int64_t>();
  if (too_big || v < lo || v > hi) Fail("must be " + range + " (got " + Shown(*value_) + ")");
  return v;
}

std::uint64_t JsonReader::AsUnsigned() const {
  // JSON built in memory holds non-negative integers as signed ones.
  if (value_->is_number_integer() && !value_->is_number_unsigned() &&
      value_->get<std::int64_t>() >= 0) {
    return static_cast<std::uint64_t>(value_->get<std::int64_t>());
  }
  if (!value_->is_number_unsigned()) {
    Fail("must be a non-negative integer (got " + Shown(*value_) + ")");
  }
  return value_->get<std::uint64_t>();
}

std::string JsonReader::AsString() const {
  if (!value_->is_string()) Fail("must be a string (got " + Shown(*value_) + ")");
  return value_->get<std::string>();
}

bool JsonReader::AsBool() const {
  if (!value_->is_boolean()) Fail("must be true or false (got " + Shown(*value_) + ")");
  return value_->get<bool>();
}

JsonReader JsonReader::operator[](std::size_t i) const {
  RequireArray();
  if (i >= value_->size()) {
    Fail("has " + std::to_string(value_->size()) + " elements, no element " + std::to_string(i));
  }
  return JsonReader((*value_)[i], file_, path_ + "[" + std::to_string(i) + "]");
}

std::vector<JsonReader> JsonReader::Elements() const {
  RequireArray();
  std::vector<JsonReader> out;
  out.reserve(value_->size());
  for (std::size_t i = 0; i < value_->size(); ++i) out.push_back((*this)[i]);
  return out;
}

std::vector<std::pair<std::string, JsonReader>> JsonReader::Members() const {
  RequireObject();
  std::vector<std::pair<std::string, JsonReader>> out;
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    out.emplace_back(it.key(), Child(it.key()));
  }
  return out;
}

bool JsonReader::Has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonReader JsonReader::At(const std::string& key) const {
  RequireObject();
  if (!Has(key)) Fail(key, "is missing (a required field)");
  return Child(key);
}

std::optional<JsonReader> JsonReader::Find(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return Child(key);
}

JsonReader JsonReader::Object(const std::string& key) const {
  JsonReader r = At(key);
  r.RequireObject();
  return r;
}

std::optional<JsonReader> JsonReader::OptionalObject(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return Object(key);
}

JsonReader JsonReader::Array(const std::string& key) const {
  JsonReader r = At(key);
  r.RequireArray();
  return r;
}

std::optional<JsonReader> JsonReader::OptionalArray(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return Array(key);
}

double JsonReader::Number(const std::string& key) const { return At(key).AsNumber(); }
double JsonReader::Number(const std::string& key, double fallback) const {
  return Has(key) ? Child(key).AsNumber() : fallback;
}
double JsonReader::NumberOrNull(const std::string& key) const {
  const JsonReader v = At(key);
  if (v.json().is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.json().is_number()) v.Fail("must be a number or null (got " + Shown(v.json()) + ")");
  return v.json().get<double>();
}
double JsonReader::FiniteNumber(const std::string& key) const { return At(key).AsFiniteNumber(); }
double JsonReader::FiniteNumber(const std::string& key, double fallback) const {
  return Has(key) ? Child(key).AsFiniteNumber() : fallback;
}

std::int64_t JsonReader::Integer(const std::string& key, std::int64_t lo, std::int64_t hi) const {
  return At(key).AsInteger(lo, hi);
}
std::int64_t JsonReader::Integer(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                 std::int64_t hi) const {
  return Has(key) ? Child(key).AsInteger(lo, hi) : fallback;
}

int JsonReader::Int(const std::string& key, int lo, int hi) const {
  return static_cast<int>(Integer(key, lo, hi));
}
int JsonReader::Int(const std::string& key, int fallback, int lo, int hi) const {
  return static_cast<int>(Integer(key, fallback, lo, hi));
}

std::uint64_t JsonReader::Unsigned(const std::string& key) const { return At(key).AsUnsigned(); }
std::uint64_t JsonReader::Unsigned(const std::string& key, std::uint64_t fallback) const {
  return Has(key) ? Child(key).AsUnsigned() : fallback;
}

std::string JsonReader::String(const std::string& key) const { return At(key).AsString(); }
std::string JsonReader::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? Child(key).AsString() : fallback;
}

bool JsonReader::Bool(const std::string& key) const { return At(key).AsBool(); }
bool JsonReader::Bool(const std::string& key, bool fallback) const {
  return Has(key) ? Child(key).AsBool() : fallback;
}

std::vector<std::string> JsonReader::StringArray(const std::string& key) const {
  std::vector<std::string> out;
  for (const JsonReader& e : Array(key).Elements()) out.push_back(e.AsString());
  return out;
}

std::vector<double> JsonReader::FiniteNumberArray(const std::string& key) const {
  std::vector<double> out;
  for (const JsonReader& e : Array(key).Elements()) out.push_back(e.AsFiniteNumber());
  return out;
}

}  // namespace srmpc
