// The strict CSV reader (common/csv.h) on arbitrary text, in both modes.
#include "fuzz_util.h"
#include "srmpc/common/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = srmpc::fuzz::Text(data, size);
  srmpc::fuzz::Guarded([&] { srmpc::ParseCsv(text, "fuzz.csv"); });
  srmpc::fuzz::Guarded([&] {
    srmpc::CsvReadOptions o;
    o.allow_non_finite = true;
    const srmpc::CsvTable t = srmpc::ParseCsv(text, "fuzz.csv", o);
    t.RequireFinite();
  });
  return 0;
}
