// The identity of a resumable run: the content hashes and settings that shape its rows or its
// state, stored with the run and compared before a resume (`fit --resume`, `robustness
// --resume`; docs/reliability.md). One hash serves every such record: FNV-1a over the bytes, a
// stable hash (the same on every platform and version) that tells inputs apart, not a secure
// one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace srmpc {

// FNV-1a, 64 bits.
class Fnv1a {
 public:
  void Add(const void* data, std::size_t n);
  // The length first, then the bytes, so that ("ab", "c") and ("a", "bc") differ.
  void Add(const std::string& s);
  std::string Hex() const;  // 16 lower-case hex digits

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

// "fnv1a64:<hex>" of a file's bytes; throws srmpc::Error naming the file when it cannot be read.
std::string FileContentHash(const std::filesystem::path& file);

// "" when `stored` and `current` agree in every key of `keys`, else a message naming the first
// key that differs and, inside objects, the path to the first differing member
// ("models.fronts.fronts/single_H.json: 'fnv1a64:...' in the folder, 'fnv1a64:...' now").
std::string IdentityDifference(const nlohmann::json& stored, const nlohmann::json& current,
                               const std::vector<std::string>& keys);

}  // namespace srmpc
