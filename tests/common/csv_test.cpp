#include "srmpc/common/csv.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc {
namespace {

std::string ErrorOf(const std::string& text, CsvReadOptions o = {}) {
  try {
    ParseCsv(text, "in.csv", o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(CommonCsv, ParsesHeaderRowsAndLineNumbers) {
  const CsvTable t = ParseCsv("# comment\na, b ,c\n1,2,3\n\n4.5,-6e-3,7\n", "in.csv");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][1], -6e-3);
  EXPECT_EQ(t.line_numbers, (std::vector<int>{3, 5}));
  EXPECT_EQ(t.RequireColumn("c"), 2);
  EXPECT_EQ(t.FindColumn("zz"), -1);
}

TEST(CommonCsv, ErrorsNameFileLineAndColumn) {
  EXPECT_NE(ErrorOf("a,b\n1,2\n3\n").find("in.csv:3: expected 2 fields, found 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf("a,b\n1,x2\n").find("in.csv:2: column 'b': 'x2' is not a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf("a,b\n1,nan\n").find("in.csv:2: column 'b'"), std::string::npos);
  EXPECT_NE(ErrorOf("a,b\n1,\n").find("is empty"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("empty file"), std::string::npos);
  const CsvTable t = ParseCsv("a,b\n1,2\n", "in.csv");
  try {
    t.RequireColumn("f_Hz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing column 'f_Hz'"), std::string::npos);
  }
  // Non-finite values can be let through and then located.
  CsvReadOptions o;
  o.allow_non_finite = true;
  const CsvTable n = ParseCsv("a,b\n1,2\n3,inf\n", "in.csv", o);
  EXPECT_TRUE(std::isinf(n.rows[1][1]));
  try {
    n.RequireFinite();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in.csv:3: column 'b'"), std::string::npos);
  }
}

TEST(CommonCsv, UnreadableFileIsNamed) {
  try {
    ReadCsv("/nonexistent/dir/x.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.csv"), std::string::npos);
  }
}

TEST(CommonCsv, FormatNumberRoundTrips) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> mant(-1, 1);
  std::uniform_int_distribution<int> ex(-300, 300);
  for (int i = 0; i < 10000; ++i) {
    const double v = std::ldexp(mant(rng), ex(rng));
    EXPECT_EQ(std::strtod(FormatNumber(v).c_str(), nullptr), v);
  }
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
}

TEST(CommonCsv, FormatFiniteNumberRefusesNonFiniteValues) {
  EXPECT_EQ(FormatFiniteNumber(0.25, [] { return "x"; }), "0.25");
  for (const double v : {std::nan(""), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    try {
      FormatFiniteNumber(v, [] { return "out.csv: row 3, column H_m"; });
      FAIL() << v;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("out.csv: row 3, column H_m"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find(FormatNumber(v)), std::string::npos) << e.what();
    }
  }
}

TEST(CommonCsv, RepeatedColumnNamesAreAnError) {
  try {
    ParseCsv("a,b,a\n1,2,3\n", "in.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in.csv:1: header columns 1 and 3 are both named 'a'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace srmpc
