#include "srmpc/common/run_identity.h"

#include <cstdio>
#include <fstream>
#include <set>

#include "srmpc/common/error.h"

namespace srmpc {

void Fnv1a::Add(const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001b3ULL;
}

void Fnv1a::Add(const std::string& s) {
  const std::uint64_t n = s.size();
  Add(&n, sizeof n);
  Add(s.data(), s.size());
}

std::string Fnv1a::Hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
  return buf;
}

std::string FileContentHash(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read it to hash its content");
  Fnv1a h;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    h.Add(buf, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw Error(file.string() + ": read failed while hashing its content");
  return "fnv1a64:" + h.Hex();
}

namespace {

std::string Brief(const nlohmann::json& j) {
  if (j.is_null()) return "nothing";
  std::string s = j.dump();
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

// The path of the first difference between a and b below `path`.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b,
                            const std::string& path) {
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const nlohmann::json& va = a.contains(k) ? a[k] : nlohmann::json();
      const nlohmann::json& vb = b.contains(k) ? b[k] : nlohmann::json();
      if (va != vb) return FirstDifference(va, vb, path + "." + k);
    }
  }
  return path + ": " + Brief(a) + " in the stored run, " + Brief(b) + " now";
}

}  // namespace

std::string IdentityDifference(const nlohmann::json& stored, const nlohmann::json& current,
                               const std::vector<std::string>& keys) {
  for (const std::string& k : keys) {
    const nlohmann::json a =
        stored.is_object() && stored.contains(k) ? stored[k] : nlohmann::json();
    const nlohmann::json b =
        current.is_object() && current.contains(k) ? current[k] : nlohmann::json();
    if (a != b) return FirstDifference(a, b, k);
  }
  return "";
}

}  // namespace srmpc
