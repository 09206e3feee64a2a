// The one comma-list flag parser of srmpc ("--x0 1,2,3", "--ensemble 1,2"): typed lists with
// the flag's name in every error. A bad list is a flag error, so programs exit 2 on it
// (srmpc::cli::RunGuarded turns FlagError into kExitUsage).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "srmpc/common/error.h"

namespace srmpc {

// A flag value that is malformed in a way boost::program_options cannot see (a bad comma
// list): srmpc::cli::RunGuarded prints it and returns kExitUsage, like a flag ParseFlags refuses.
class FlagError : public Error {
 public:
  using Error::Error;
};

// The one comma-list flag parser. `flag` is the flag's name without "--"; every error is a
// FlagError naming it: "--x0: element 2 ('abc') is not a finite number". Elements are taken as
// written (no trimming); an empty list or an empty element ("a,,b", "a,") is an error.
std::vector<std::string> ParseNameList(const std::string& flag, const std::string& text);
// Finite numbers in [lo, hi].
std::vector<double> ParseNumberList(const std::string& flag, const std::string& text,
                                    double lo = -std::numeric_limits<double>::max(),
                                    double hi = std::numeric_limits<double>::max());
// Integers in [lo, hi] (decimal digits with an optional leading '-').
std::vector<int> ParseIntList(const std::string& flag, const std::string& text,
                              int lo = std::numeric_limits<int>::min(),
                              int hi = std::numeric_limits<int>::max());

}  // namespace srmpc
