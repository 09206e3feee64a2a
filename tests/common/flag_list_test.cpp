// The comma-list flag parser: every malformed list is a FlagError that names the flag.
#include "srmpc/common/flag_list.h"

#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"

namespace srmpc {
namespace {

TEST(CommonFlagList, ParsesWellFormedLists) {
  EXPECT_EQ(ParseNameList("scenarios", "1,1n,3t"), (std::vector<std::string>{"1", "1n", "3t"}));
  EXPECT_EQ(ParseNumberList("x0", "150,-2.5e6,1e-3"), (std::vector<double>{150, -2.5e6, 1e-3}));
  EXPECT_EQ(ParseIntList("ensemble", "1,4", 1, 4), (std::vector<int>{1, 4}));
  EXPECT_EQ(ParseNumberList("fractions", "0,1", 0.0, 1.0), (std::vector<double>{0, 1}));
}

TEST(CommonFlagList, BadListsNameTheFlag) {
  struct Case {
    std::function<void()> parse;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {[] { ParseNameList("scenarios", ""); }, "--scenarios: the list is empty"},
      {[] { ParseNameList("scenarios", "1,,2"); }, "--scenarios: element 2 is empty"},
      {[] { ParseNameList("scenarios", "1,"); }, "--scenarios: element 2 is empty"},
      {[] { ParseNumberList("x0", "1,abc,3"); }, "--x0: element 2 ('abc') is not a finite"},
      {[] { ParseNumberList("x0", "1,nan"); }, "--x0: element 2 ('nan') is not a finite"},
      {[] { ParseNumberList("x0", "1.5x"); }, "--x0: element 1 ('1.5x') is not a finite"},
      {[] { ParseNumberList("fractions", "0.5,1.5", 0, 1); }, "('1.5') is outside 0..1"},
      {[] { ParseIntList("ensemble", "1,5", 1, 4); },
       "--ensemble: element 2 ('5') is outside 1..4"},
      {[] { ParseIntList("ensemble", "1,2.0", 1, 4); }, "('2.0') is not an integer"},
      {[] { ParseIntList("sizes", "99999999999"); },
       "--sizes: element 1 ('99999999999') is outside"},
  };
  for (const Case& c : cases) {
    const std::string m = srmpc::test::ErrorMessageOf<FlagError>(c.parse);
    EXPECT_NE(m.find(c.expect), std::string::npos) << "got '" << m << "', want " << c.expect;
  }
}

}  // namespace
}  // namespace srmpc
