#include "srmpc/narx/series_csv.h"

#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

using srmpc::test::TempDir;

std::filesystem::path Write(const TempDir& dir, const std::string& name, const std::string& text) {
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// Header on line 1, data rows on lines 2..: t = 30 (line - 2).
std::string Good(int rows) {
  std::string s = "t_s,f_Hz,zc,H_m,qc_m3h,extra\n";
  for (int i = 0; i < rows; ++i) {
    s += std::to_string(30 * i) + "," + std::to_string(40 + i) + ",0.3," + std::to_string(50 + i) +
         ",1.5,7\n";
  }
  return s;
}

std::string ErrorOf(const std::filesystem::path& p, const SeriesCsvOptions& o) {
  try {
    ReadSeriesCsv(p, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

SeriesCsvOptions WithTime() {
  SeriesCsvOptions o;
  o.time_column = "t_s";
  return o;
}

TEST(NarxSeriesCsv, ReadsNamesUnitsAndTheSampleTime) {
  TempDir dir;
  const TimeSeries ts = ReadSeriesCsv(Write(dir, "a.csv", Good(10)), WithTime());
  EXPECT_EQ(ts.size(), 10);
  EXPECT_EQ(ts.sample_time_s, 30.0);
  ASSERT_EQ(ts.outputs.size(), 2u);
  EXPECT_EQ(ts.outputs[0].name, "H");
  EXPECT_EQ(ts.outputs[0].unit, "m");
  EXPECT_EQ(ts.outputs[1].name, "qc");
  EXPECT_EQ(ts.outputs[1].unit, "m3/h");
  EXPECT_EQ(ts.inputs[0].name, "f");
  EXPECT_EQ(ts.inputs[1].name, "zc");
  EXPECT_EQ(ts.inputs[0].values[3], 43.0);
  EXPECT_EQ(ts.outputs[0].values[9], 59.0);
}

TEST(NarxSeriesCsv, GapsAndIrregularStepsAreReportedByLine) {
  TempDir dir;
  std::string text = Good(8);
  // Data line 5 (t = 90) becomes t = 105: a 45 s step before line 5, then a 15 s step.
  text.replace(text.find("\n90,") + 1, 2, "105");
  const std::string e = ErrorOf(Write(dir, "gap.csv", text), WithTime());
  EXPECT_NE(e.find("gap.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("gaps (step too long) before line 5"), std::string::npos) << e;
  EXPECT_NE(e.find("steps too short before line 6"), std::string::npos) << e;
  // A removed row is a gap too.
  std::string removed = Good(8);
  const auto at = removed.find("\n60,");
  removed.erase(at + 1, removed.find('\n', at + 1) - at);
  const std::string e2 = ErrorOf(Write(dir, "removed.csv", removed), WithTime());
  EXPECT_NE(e2.find("gaps (step too long) before line 4"), std::string::npos) << e2;
}

TEST(NarxSeriesCsv, TimeMustIncrease) {
  TempDir dir;
  std::string text = Good(5);
  text.replace(text.find("\n60,") + 1, 2, "30");  // line 4 repeats t = 30
  const std::string e = ErrorOf(Write(dir, "dup.csv", text), WithTime());
  EXPECT_NE(e.find("does not increase at line 4"), std::string::npos) << e;
}

TEST(NarxSeriesCsv, NanAndEmptyRowsAreReportedByLine) {
  TempDir dir;
  std::string text = "t_s,f_Hz,zc,H_m,qc_m3h,extra\n";
  text += "0,40,0.3,50,1.5,7\n";
  text += "30,40,0.3,nan,1.5,7\n";  // line 3
  text += "60,40,0.3,50,1.5,7\n";
  text += "90,,0.3,50,1.5,7\n";       // line 5
  text += "120,40,0.3,50,1.5,nan\n";  // unused column: fine
  const std::string e = ErrorOf(Write(dir, "nan.csv", text), WithTime());
  EXPECT_NE(e.find("2 row(s)"), std::string::npos) << e;
  EXPECT_NE(e.find("lines 3, 5"), std::string::npos) << e;
  EXPECT_NE(e.find("H_m"), std::string::npos) << e;
  EXPECT_NE(e.find("f_Hz"), std::string::npos) << e;
  EXPECT_EQ(e.find("extra"), std::string::npos) << e;
}

TEST(NarxSeriesCsv, MissingColumnsAreAllNamed) {
  TempDir dir;
  SeriesCsvOptions o = WithTime();
  o.inputs = {"f_Hz", "pm_Pa"};
  o.outputs = {"H_m", "p_c_Pa"};
  const std::string e = ErrorOf(Write(dir, "m.csv", Good(4)), o);
  EXPECT_NE(e.find("missing columns 'p_c_Pa', 'pm_Pa'"), std::string::npos) << e;
  EXPECT_NE(e.find("the header has: t_s,f_Hz"), std::string::npos) << e;
}

TEST(NarxSeriesCsv, WithoutATimeColumnTheGivenSampleTimeIsUsed) {
  TempDir dir;
  SeriesCsvOptions o;
  o.time_column.clear();
  EXPECT_FALSE(o.IsValid(nullptr));  // neither a time column nor a sample time
  o.sample_time_s = 10;
  const TimeSeries ts = ReadSeriesCsv(Write(dir, "n.csv", Good(3)), o);
  EXPECT_EQ(ts.sample_time_s, 10.0);
  EXPECT_EQ(ts.input_timing, InputTiming::kFromSample);
}

TEST(NarxSeriesCsv, ShortNames) {
  EXPECT_EQ(ShortNameAndUnit("H_m"), (std::pair<std::string, std::string>{"H", "m"}));
  EXPECT_EQ(ShortNameAndUnit("qc_m3h").first, "qc");
  EXPECT_EQ(ShortNameAndUnit("p_c_Pa"), (std::pair<std::string, std::string>{"p_c", "Pa"}));
  EXPECT_EQ(ShortNameAndUnit("level_m").first, "level");
  EXPECT_EQ(ShortNameAndUnit("valve"), (std::pair<std::string, std::string>{"valve", ""}));
  EXPECT_THROW(ShortNameAndUnit("2nd"), Error);
  EXPECT_THROW(ShortNameAndUnit("a b"), Error);
}

}  // namespace
}  // namespace srmpc::narx
