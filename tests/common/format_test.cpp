// FormatNumber must print the shortest text that reads back as the same bits; checked against
// strtod (an independent parser) over edge values and against known shortest spellings.
#include "srmpc/common/format.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

namespace srmpc {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(CommonFormat, EdgeValuesRoundTripBitExactly) {
  using L = std::numeric_limits<double>;
  const double values[] = {0.0,
                           -0.0,
                           1.0,
                           -1.0,
                           0.1,
                           1.0 / 3.0,
                           L::denorm_min(),
                           -L::denorm_min(),
                           L::min(),
                           L::min() / 3.0,  // a denormal that is not a power of two
                           1e308,
                           L::max(),
                           -L::max(),
                           L::epsilon(),
                           0.30000000000000004,
                           9007199254740993.0,
                           123456789.12345678};
  for (const double v : values) {
    const std::string s = FormatNumber(v);
    EXPECT_TRUE(SameBits(std::strtod(s.c_str(), nullptr), v)) << s;
  }
}

TEST(CommonFormat, ShortestSpellings) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");  // %.17g would give 0.10000000000000001
  EXPECT_EQ(FormatNumber(-0.0), "-0");
  EXPECT_EQ(FormatNumber(1e308), "1e+308");
  EXPECT_EQ(FormatNumber(5e-324), "5e-324");
  EXPECT_EQ(FormatNumber(2.0), "2");
  // 0.1 + 0.2 needs all 17 significant digits to read back.
  EXPECT_EQ(FormatNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatNumber(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(CommonFormat, AppendNumberAppendsTheSameText) {
  std::string s = "x=";
  AppendNumber(&s, 0.30000000000000004);
  EXPECT_EQ(s, "x=0.30000000000000004");
}

TEST(CommonFormat, DigitsAreForPeople) {
  EXPECT_EQ(FormatNumberDigits(1.0 / 3.0, 3), "0.333");
  EXPECT_EQ(FormatNumberDigits(123456.0, 2), "1.2e+05");
  EXPECT_EQ(FormatNumberDigits(1.0 / 3.0, 99), "0.33333333333333331");  // clamped to 17
  EXPECT_EQ(FormatNumberDigits(-std::numeric_limits<double>::infinity(), 3), "-inf");
}

TEST(CommonFormat, FiniteOnlyFormatsRefuseNan) {
  EXPECT_EQ(FormatFiniteNumber(0.5, [] { return "f.csv"; }), "0.5");
  try {
    FormatFiniteNumber(std::nan(""), [] { return "f.csv: row 3"; });
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f.csv: row 3: would be nan"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace srmpc
