// The infix parser (sr_engine/parser.h) on arbitrary text over three variable names; a parsed
// expression must print back (ToInfix) and re-parse.
#include "fuzz_util.h"
#include "srmpc/sr_engine/parser.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> names = {"x0", "H_t1", "zc_t0"};
  const std::string text = srmpc::fuzz::Text(data, size);
  return srmpc::fuzz::Guarded([&] {
    const srmpc::sr::Expression e = srmpc::sr::ParseInfix(text, names);
    srmpc::sr::ParseInfix(srmpc::sr::ToInfix(e, names), names);
  });
}
