// srmpc report: the HTML run report over synthetic run folders written here with known numbers,
// its escaping, self-containment, embedded figures (when matplotlib is there), its errors, and a
// render in headless Chromium (when it is installed).
#include "srmpc/results/report.h"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::results {
using namespace srmpc::rnmpc;  // NOLINT(google-build-using-namespace): the report reads run
                               // summaries
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::ReadFile;
using test::RunSrmpc;
using test::TempDir;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// The numbers of one synthetic run; the test formats them itself (docs/rnmpc.md formats).
struct Known {
  std::string controller;
  std::vector<int> ensemble;
  double mean, median, p99, max, sqp, qp;
  int fallbacks, violations;
  double worst, min_margin;
  double iae[2][2];     // [segment][output]
  double offset[2][2];  // [segment][output]
  int settling[2][2];
  double total_cost;
};

json SummaryOf(const Known& k) {
  json segments = json::array();
  const double sp[2][2] = {{38.0, 1.2}, {49.4, 2.3}};
  for (int s = 0; s < 2; ++s) {
    segments.push_back({{"start_k", s * 15},
                        {"event", s == 0 ? "setpoint" : "disturbance"},
                        {"end_k", s * 15 + 14},
                        {"setpoint", {sp[s][0], sp[s][1]}},
                        {"iae", {k.iae[s][0], k.iae[s][1]}},
                        {"settling_samples", {k.settling[s][0], k.settling[s][1]}},
                        {"final_offset", {k.offset[s][0], k.offset[s][1]}}});
  }
  return {
      {"scenario", "2"},
      {"controller", k.controller},
      {"solver", "sqp"},
      {"ensemble", k.ensemble},
      {"noise", false},
      {"samples", 30},
      {"solve_time_ms", {{"mean", k.mean}, {"median", k.median}, {"p99", k.p99}, {"max", k.max}}},
      {"sqp_iterations_mean", k.sqp},
      {"qp_iterations_mean", k.qp},
      {"fallbacks", k.fallbacks},
      {"violation_samples", k.violations},
      {"worst_violation_m", k.worst},
      {"min_margin_m", k.min_margin},
      {"segments", segments},
      {"total_cost", k.total_cost},
      {"a_key_from_a_newer_controller", 1}};
}

// samples.csv with the runner's columns plus one per-model column a newer controller may add
// (the plot script must read by header name and ignore it), and a scenario.json.
void WriteRun(const fs::path& dir, const Known& k, double gain) {
  WriteText(dir / "summary.json", SummaryOf(k).dump(2));
  std::string csv =
      "k,t_s,H_sp_m,qc_sp_m3h,f_cmd_Hz,zc_cmd,f_applied_Hz,zc_applied,H_m,qc_m3h,H_meas_m,"
      "qc_meas_m3h,H_nominal_m,qc_nominal_m3h,H_model_2_m,H_lower_m,H_upper_m,margin_m,"
      "solve_time_ms,sqp_iterations,qp_iterations,status,fallback,stage_cost\n";
  for (int i = 0; i < 30; ++i) {
    const bool second = i >= 15;
    const double hs = second ? 49.4 : 38.0, qs = second ? 2.3 : 1.2;
    const double a = second ? 1.0 - std::exp(-gain * (i - 14)) : 1.0;
    const double h = second ? 38.0 + (hs - 38.0) * a : hs;
    const double q = second ? 1.2 + (qs - 1.2) * a : qs;
    const double f = second ? 30.2 + 9.8 * a : 30.2, zc = second ? 0.22 + 0.14 * a : 0.22;
    const double lo = 5.175537 * q * q, hi = 699.1949 * q * q;
    std::ostringstream row;
    row << i << ',' << 30 * i << ',' << hs << ',' << qs << ',' << f << ',' << zc << ',' << f << ','
        << zc << ',' << h << ',' << q << ',' << h << ',' << q << ',' << h << ',' << q << ',' << h
        << ',' << lo << ',' << hi << ',' << std::min(h - lo, hi - h) << ',' << 5 + i % 7 << ",1,0,"
        << "converged,0," << (hs - h) * (hs - h) + 1e-3 << '\n';
    csv += row.str();
  }
  WriteText(dir / "samples.csv", csv);
  const json scenario = {{"schema", "srmpc.scenario"},
                         {"schema_version", 1},
                         {"id", "2"},
                         {"samples", 30},
                         {"envelope",
                          {{"name", "standard"},
                           {"q0_min_m3h", 0.5},
                           {"q0_max_m3h", 4.0},
                           {"f_min_Hz", 30.0},
                           {"f_max_Hz", 60.0},
                           {"H_max_m", nullptr}}},
                         {"tuning", {{"u_min", {30.0, 0.1}}, {"u_max", {60.0, 0.58}}}}};
  WriteText(dir / "scenario.json", scenario.dump(2));
}

const Known kMm = {"NMPC_MM",
                   {},
                   12.5,
                   11.25,
                   47.75,
                   50.5,
                   1.5,
                   0.25,
                   0,
                   0,
                   0.0,
                   0.0123,
                   {{1.5, 0.25}, {2.0, 0.5}},
                   {{0.0, 0.0}, {-6.2e-06, 1.5e-3}},
                   {{0, 0}, {7, -1}},
                   31234.5};
const Known kMz = {"RNMPC_MZ",
                   {1, 2},
                   2.5,
                   2.25,
                   9.5,
                   10.25,
                   2.75,
                   3.5,
                   2,
                   3,
                   0.0456,
                   -0.0456,
                   {{3.25, 0.125}, {4.0, 0.375}},
                   {{0.0, 0.0}, {0.00123, -2.5e-4}},
                   {{1, 2}, {9, 11}},
                   40000.0};

// Two runs of scenario 2; the folder names sort the other way round from the report's
// controller order, so the column order is the report's doing.
void WriteTwoRuns(const fs::path& root) {
  WriteRun(root / "a_mz", kMz, 0.5);
  WriteRun(root / "b_mm", kMm, 0.3);
}

std::string Row(const std::string& header, const std::vector<std::string>& cells,
                bool bad = false) {
  std::string s = std::string("<tr") + (bad ? " class=\"bad\"" : "") + "><th>" + header + "</th>";
  for (const auto& c : cells) s += "<td>" + c + "</td>";
  return s + "</tr>";
}

bool PythonHasMatplotlib() {
  const std::string cmd = "'" + ResolvePython("") + "' -c 'import matplotlib' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

bool HavePython() {
  const std::string cmd = "'" + ResolvePython("") + "' -c 'pass' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

int Shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Base64Decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) break;  // '=' padding or the closing quote
    buffer = (buffer << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xFF);
    }
  }
  return out;
}

// The decoded images of every data URI in the page.
std::vector<std::string> EmbeddedPngs(const std::string& html) {
  const std::string marker = "src=\"data:image/png;base64,";
  std::vector<std::string> images;
  for (size_t at = html.find(marker); at != std::string::npos; at = html.find(marker, at + 1)) {
    const size_t start = at + marker.size();
    images.push_back(Base64Decode(html.substr(start, html.find('"', start) - start)));
  }
  return images;
}

const std::string kPngMagic("\x89PNG\r\n\x1a\n", 8);

void ExpectSelfContained(const std::string& html) {
  EXPECT_EQ(html.find("http:"), std::string::npos);
  EXPECT_EQ(html.find("https:"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  for (size_t at = html.find("src=\""); at != std::string::npos; at = html.find("src=\"", at + 1)) {
    EXPECT_EQ(html.compare(at + 5, 5, "data:"), 0) << html.substr(at, 60);
  }
}

TEST(RnmpcReport, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(ReportOptions{}.IsValid(&error)) << error;
  ReportOptions bad;
  bad.title = "";
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_EQ(ToString(ReportSummary{}.status), std::string("not_run"));
}

TEST(RnmpcReport, HtmlEscapeReplacesTheFiveSpecialCharacters) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c'd"), "a&lt;b&gt;&amp;&quot;c&#39;d");
  EXPECT_EQ(HtmlEscape("&amp;"), "&amp;amp;");  // escaping is not idempotent: applied once
  EXPECT_EQ(HtmlEscape("plain 1.2 m3/h"), "plain 1.2 m3/h");
}

TEST(RnmpcReport, Base64MatchesTheRfc4648TestVectors) {
  // RFC 4648 section 10.
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
  std::string all;
  for (int i = 0; i < 256; ++i) all += static_cast<char>(i);
  EXPECT_EQ(Base64Decode(Base64Encode(all)), all);
}

TEST(RnmpcReport, FindsEveryRunFolderRecursively) {
  TempDir dir;
  WriteText(dir / "s2" / "mm" / "summary.json", "{}");
  WriteText(dir / "s2" / "mz" / "deeper" / "summary.json", "{}");
  WriteText(dir / "s3" / "mm" / "samples.csv", "k\n");  // no summary.json: not a run
  WriteText(dir / "s3" / "summary.json.tmp", "{}");
  const auto found = FindRunFolders(dir.path());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0], dir.path() / "s2" / "mm");
  EXPECT_EQ(found[1], dir.path() / "s2" / "mz" / "deeper");
  EXPECT_THROW(FindRunFolders(dir / "absent"), Error);
}

TEST(RnmpcReport, ReadsBackEverySummaryField) {
  TempDir dir;
  WriteRun(dir / "mz", kMz, 0.5);
  const RunReport r = ReadRunReport(dir / "mz", dir.path());
  EXPECT_EQ(r.name, "mz");
  EXPECT_EQ(r.scenario, "2");
  EXPECT_EQ(r.controller, "RNMPC_MZ");
  EXPECT_EQ(r.ensemble, (std::vector<int>{1, 2}));
  EXPECT_EQ(r.samples, 30);
  EXPECT_EQ(r.metrics.solve_time_p99_ms, 9.5);
  EXPECT_EQ(r.metrics.violation_samples, 3);
  EXPECT_EQ(r.metrics.min_margin_m, -0.0456);
  ASSERT_EQ(r.metrics.segments.size(), 2u);
  EXPECT_EQ(r.metrics.segments[1].settling_samples[1], 11);
  EXPECT_EQ(r.metrics.segments[1].final_offset[0], 0.00123);
  EXPECT_EQ(r.metrics.segments[1].event, "disturbance");
  // Summaries written before segments had an event still load.
  json old = SummaryOf(kMz);
  for (auto& seg : old["segments"]) seg.erase("event");
  WriteText(dir / "mz" / "summary.json", old.dump());
  EXPECT_EQ(ReadRunReport(dir / "mz", dir.path()).metrics.segments[0].event, "");
}

TEST(RnmpcReport, TablesHoldEachRunsNumbersSideBySide) {
  TempDir dir;
  WriteTwoRuns(dir.path());
  const fs::path out = dir / "out" / "r.html";
  const auto r = RunSrmpc({"report", "--runs", dir.path().string(), "--out", out.string(),
                           "--title", "Runs <2> & \"tight\"", "--no-plots"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(out);
  ASSERT_FALSE(html.empty());
  // The title, escaped in <title> and in the heading; the raw '<' never reaches the page.
  EXPECT_NE(html.find("<title>Runs &lt;2&gt; &amp; &quot;tight&quot;</title>"), std::string::npos);
  EXPECT_NE(html.find("<h1>Runs &lt;2&gt; &amp; &quot;tight&quot;</h1>"), std::string::npos);
  EXPECT_EQ(html.find("Runs <2>"), std::string::npos);
  // NMPC_MM first (the paper's reference column), then RNMPC_MZ.
  EXPECT_NE(html.find("<tr><th>controller</th><td class=\"text\">NMPC_MM</td>"
                      "<td class=\"text\">RNMPC_MZ [1,2]</td></tr>"),
            std::string::npos);
  for (const auto& row : {
           Row("solve time mean [ms]", {"12.50", "2.50"}),
           Row("solve time median [ms]", {"11.25", "2.25"}),
           Row("solve time p99 [ms]", {"47.75", "9.50"}),
           Row("solve time max [ms]", {"50.50", "10.25"}),
           Row("speed-up vs NMPC_MM (mean)", {"1.00", "5.00"}),  // 12.5 / 2.5
           Row("SQP iterations (mean)", {"1.50", "2.75"}),
           Row("QP iterations (mean)", {"0.25", "3.50"}),
           Row("fallbacks", {"0", "2"}, true),
           Row("violation samples", {"0", "3"}, true),
           Row("worst violation [m]", {"0.0000", "0.0456"}, true),
           Row("min margin [m]", {"0.0123", "-0.0456"}),
           Row("IAE H [m x samples]", {"3.500", "7.250"}),       // 1.5 + 2.0, 3.25 + 4.0
           Row("IAE q_c [m3/h x samples]", {"0.750", "0.500"}),  // 0.25 + 0.5, 0.125 + 0.375
           Row("final offset H [m]", {"-6.2e-06", "0.00123"}),   // the last segment's
           Row("final offset q_c [m3/h]", {"0.0015", "-0.00025"}),
           Row("total cost", {"31234.5", "40000"}),
           Row("samples", {"30", "30"}),
       }) {
    EXPECT_NE(html.find(row), std::string::npos) << "missing row " << row;
  }
  // The segment table: one row per (segment, run), the settling "-1" spelled out.
  EXPECT_NE(html.find("<td class=\"text\">15&ndash;29</td><td class=\"text\">disturbance</td>"
                      "<td class=\"text\">49.4, 2.3</td>"
                      "<td class=\"text\">NMPC_MM</td><td>2.000</td><td>0.500</td><td>7</td>"
                      "<td>not settled</td><td>-6.2e-06</td><td>0.0015</td></tr>"),
            std::string::npos);
  EXPECT_NE(
      html.find("<td></td><td></td><td></td><td class=\"text\">RNMPC_MZ [1,2]</td><td>4.000</td>"
                "<td>0.375</td><td>9</td><td>11</td><td>0.00123</td><td>-0.00025</td></tr>"),
      std::string::npos);
  ExpectSelfContained(html);
  EXPECT_EQ(EmbeddedPngs(html).size(), 0u);
  // Written atomically: nothing but the report in its folder.
  EXPECT_EQ(test::ListDir(dir / "out"), std::vector<std::string>{"r.html"});
  EXPECT_NE(r.out.find("2 run(s), 0 figure(s)"), std::string::npos) << r.out;
}

TEST(RnmpcReport, DefaultOutputIsReportHtmlInTheRunsFolder) {
  TempDir dir;
  WriteTwoRuns(dir.path());
  const auto r = RunSrmpc({"report", "--runs", dir.path().string(), "--no-plots", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["runs"], 2);
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  // A second report over the same folder does not count the first one's file as a run.
  EXPECT_EQ(RunSrmpc({"report", "--runs", dir.path().string(), "--no-plots"}).exit_code, 0);
}

TEST(RnmpcReport, SameControllerRunsAreToldApartByFolder) {
  TempDir dir;
  WriteRun(dir / "tuning_a", kMm, 0.3);
  WriteRun(dir / "tuning_b", kMm, 0.5);
  ASSERT_EQ(RunSrmpc({"report", "--runs", dir.path().string(), "--no-plots"}).exit_code, 0);
  const std::string html = ReadFile(dir / "report.html");
  EXPECT_NE(html.find("<td class=\"text\">NMPC_MM (tuning_a)</td>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"text\">NMPC_MM (tuning_b)</td>"), std::string::npos);
  // Against the first NMPC_MM run: both means are equal.
  EXPECT_NE(html.find(Row("speed-up vs NMPC_MM (mean)", {"1.00", "1.00"})), std::string::npos);
}

TEST(RnmpcReport, EmbedsTheFiguresWhenMatplotlibIsAvailable) {
  if (!PythonHasMatplotlib()) {
    GTEST_SKIP() << ResolvePython("") << " has no matplotlib (Debian python3-matplotlib); "
                 << "the figures cannot be drawn here";
  }
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  // A summary-only folder gets its table but nothing to draw, and the page says so.
  json lone = SummaryOf(kMm);
  lone["scenario"] = "3";
  WriteText(dir / "runs" / "summary_only" / "summary.json", lone.dump());
  const fs::path out = dir / "r.html";
  const fs::path pngs = dir / "pngs";
  const auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(),
                           "--plots-dir", pngs.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(out);
  const auto images = EmbeddedPngs(html);
  // One scenario with samples: envelope, time series, solve time and cost figures.
  ASSERT_EQ(images.size(), 4u);
  EXPECT_NE(html.find("<h2 id=\"scenario-3\">"), std::string::npos);
  EXPECT_NE(html.find("summary_only: no samples.csv"), std::string::npos);
  for (const auto& png : images) {
    EXPECT_EQ(png.compare(0, kPngMagic.size(), kPngMagic), 0);
    EXPECT_GT(png.size(), 5000u);  // a drawn figure, not an empty canvas
  }
  // The embedded bytes are exactly the files the script drew.
  const json manifest = json::parse(ReadFile(pngs / "plots.json"));
  ASSERT_EQ(manifest["figures"].size(), 4u);
  EXPECT_EQ(images[0], ReadFile(pngs / manifest["figures"][0]["file"].get<std::string>()));
  EXPECT_EQ(manifest["figures"][0]["runs"],
            (json{"NMPC_MM", "RNMPC_MZ [1,2]"}));  // the report's order, both runs overlaid
  ExpectSelfContained(html);
  EXPECT_NE(r.out.find("4 figure(s)"), std::string::npos) << r.out;
  // The verdict table opens the page: before every figure and every other table, one row per
  // run (three folders) after its header row.
  const auto verdict = html.find("<table class=\"verdict\">");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("<figure"));
  EXPECT_LT(verdict, html.find("<table class=\"comparison\">"));
  EXPECT_EQ(html.find("<table"), verdict);
  const std::string table = html.substr(verdict, html.find("</table>", verdict) - verdict);
  std::size_t rows = 0;
  for (auto at = table.find("<tr>"); at != std::string::npos; at = table.find("<tr>", at + 1)) {
    ++rows;
  }
  EXPECT_EQ(rows, 4u);
}

// A run whose samples.csv carries constraint traces (H_pred_<model>, qc_pred_<model>, empty at
// k = 0) gets a fifth figure, the constraint margins of its models, listing only that run.
TEST(RnmpcReport, ConstraintTracesGetTheirOwnFigure) {
  if (!PythonHasMatplotlib()) {
    GTEST_SKIP() << ResolvePython("") << " has no matplotlib (Debian python3-matplotlib); "
                 << "the figures cannot be drawn here";
  }
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  const fs::path csv = dir / "runs" / "a_mz" / "samples.csv";
  std::istringstream in(ReadFile(csv));
  std::string line, out;
  for (int row = 0; std::getline(in, line); ++row) {
    if (row == 0) {
      out += line + ",H_pred_zone1,qc_pred_zone1,H_pred_zone2,qc_pred_zone2\n";
    } else if (row == 1) {
      out += line + ",,,,\n";  // no prediction before the first controller iteration
    } else {
      out += line + ",40.5,1.9,41.5,1.95\n";
    }
  }
  WriteText(csv, out);
  const fs::path pngs = dir / "pngs";
  const auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out",
                           (dir / "r.html").string(), "--plots-dir", pngs.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json manifest = json::parse(ReadFile(pngs / "plots.json"));
  ASSERT_EQ(manifest["figures"].size(), 5u);
  int found = 0;
  for (const auto& f : manifest["figures"]) {
    if (f["kind"] != "constraints") continue;
    ++found;
    EXPECT_EQ(f["runs"], (json{"NMPC_MM", "RNMPC_MZ [1,2]"}));  // the group's runs
    const std::string png = ReadFile(pngs / f["file"].get<std::string>());
    EXPECT_EQ(png.compare(0, kPngMagic.size(), kPngMagic), 0);
    EXPECT_GT(png.size(), 5000u);
  }
  EXPECT_EQ(found, 1);
  EXPECT_EQ(EmbeddedPngs(ReadFile(dir / "r.html")).size(), 5u);
}

TEST(RnmpcReport, MissingPythonOrMatplotlibSkipsTheFiguresAndSaysSo) {
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  const fs::path out = dir / "r.html";
  auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(), "--python",
                     (dir / "no_such_python").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(ReadFile(out).find("Figures skipped: no Python interpreter"), std::string::npos);
  if (!HavePython()) GTEST_SKIP() << "no Python: the matplotlib protocol is not exercised";
  // The plot script's exit code 3 means "matplotlib is missing".
  WriteText(dir / "fake_plot.py", "import sys\nsys.exit(3)\n");
  r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(), "--plot-script",
                (dir / "fake_plot.py").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(out).find("Figures skipped: matplotlib is missing"), std::string::npos);
}

TEST(RnmpcReport, FailingPlotScriptIsAnErrorAndWritesNothing) {
  if (!HavePython()) GTEST_SKIP() << "no Python interpreter";
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  WriteText(dir / "fake_plot.py",
            "import sys\nsys.stderr.write('samples.csv:7: 3 fields, the header has 24\\n')\n"
            "sys.exit(1)\n");
  const fs::path out = dir / "out" / "r.html";
  auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(),
                     "--plot-script", (dir / "fake_plot.py").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("samples.csv:7: 3 fields"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(), "--plot-script",
                (dir / "absent.py").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("absent.py"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// plots.json, the plot script's list of figures, is read through JsonReader: a bad field is an
// error naming the file and the field's path, and no report is written.
TEST(RnmpcReport, BadPlotsJsonFailsNamingTheFieldAndWritesNothing) {
  if (!HavePython()) GTEST_SKIP() << "no Python interpreter";
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  WriteText(dir / "fake_plot.py",
            "import json, sys\nout = sys.argv[sys.argv.index('--out') + 1]\n"
            "json.dump({'schema': 'srmpc.plots', 'schema_version': 1, 'figures': "
            "[{'group': 'g', 'title': 7, 'file': 'a.png'}]}, open(out + '/plots.json', 'w'))\n");
  const fs::path out = dir / "out" / "r.html";
  const auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string(),
                           "--plot-script", (dir / "fake_plot.py").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("plots.json: figures[0].title: must be a string"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(RnmpcReport, BadSummaryFailsNamingTheFileAndWritesNothing) {
  struct Case {
    std::string summary;
    std::string expected;  // in the message besides the file name
  };
  json missing = SummaryOf(kMm);
  missing.erase("min_margin_m");
  json mistyped = SummaryOf(kMm);
  mistyped["fallbacks"] = "two";
  json bad_segment = SummaryOf(kMm);
  bad_segment["segments"][1]["iae"] = {1.0};
  const std::vector<Case> cases = {
      {"{\"scenario\": \"2\", \"controller\": ", "summary.json"},
      {missing.dump(), "min_margin_m"},
      {mistyped.dump(), "fallbacks"},
      {bad_segment.dump(), "segments[1].iae"},
      {"[1, 2, 3]", "not a JSON object"},
  };
  for (const auto& c : cases) {
    TempDir dir;
    WriteRun(dir / "runs" / "good", kMz, 0.5);
    WriteRun(dir / "runs" / "bad", kMm, 0.3);
    WriteText(dir / "runs" / "bad" / "summary.json", c.summary);
    const fs::path out = dir / "out" / "report.html";
    const auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--out", out.string()});
    EXPECT_EQ(r.exit_code, 1) << c.summary;
    EXPECT_NE(r.err.find((dir / "runs" / "bad" / "summary.json").string()), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << "a report was written for " << c.summary;
  }
}

TEST(RnmpcReport, NoRunFolderIsAnError) {
  TempDir dir;
  auto r = RunSrmpc({"report", "--runs", dir.path().string(), "--no-plots"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no run folder"), std::string::npos) << r.err;
  EXPECT_TRUE(test::ListDir(dir.path()).empty());
  r = RunSrmpc({"report", "--runs", (dir / "absent").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(RunSrmpc({"report"}).exit_code, 2);  // --runs is required
}

TEST(RnmpcReport, FindsThePlotScriptFromTheBuiltProgram) {
  const fs::path source = SRMPC_SOURCE_DIR;
  const fs::path bin = test::SrmpcBinary();
  const auto rel = fs::weakly_canonical(bin).lexically_relative(fs::weakly_canonical(source));
  if (rel.empty() || *rel.begin() == "..") {
    GTEST_SKIP() << "the build folder is outside the source tree";
  }
  const fs::path found = FindPlotScript(bin);
  ASSERT_FALSE(found.empty());
  EXPECT_TRUE(fs::equivalent(found, source / "scripts" / "plots" / "plot_run.py")) << found;
  EXPECT_TRUE(FindPlotScript("/nonexistent/bin/srmpc").empty());
}

TEST(RnmpcReport, LhsPlotScriptDrawsEveryFigure) {
  if (!PythonHasMatplotlib()) GTEST_SKIP() << ResolvePython("") << " has no matplotlib";
  TempDir dir;
  std::string csv = "t_s,f_Hz,zc,pm_Pa,pr_Pa,H_m,qc_m3h,extra\n";
  for (int i = 0; i < 200; ++i) {
    const double f = 45 + 15 * ((i * 37) % 200) / 200.0, zc = 0.1 + 0.2 * ((i * 91) % 200) / 200.0;
    csv += std::to_string(30 * i) + "," + std::to_string(f) + "," + std::to_string(zc) +
           ",13394,217880," + std::to_string(f * f / 25) + "," + std::to_string(zc * 8) + ",0\n";
  }
  WriteText(dir / "dg" / "zone1" / "campaign.csv", csv);
  WriteText(dir / "dg" / "zone1" / "campaign.json",
            R"({"campaign": "zone1", "box": {"f_min_Hz": 45, "f_max_Hz": 60, "zc_min": 0.1,)"
            R"( "zc_max": 0.3}})");
  const fs::path script = fs::path(SRMPC_SOURCE_DIR) / "scripts" / "plots" / "plot_lhs.py";
  const int code = Shell("'" + ResolvePython("") + "' '" + script.string() + "' '" +
                         (dir / "dg").string() + "' --out '" + (dir / "png").string() +
                         "' --srmpc '" + test::SrmpcBinary().string() + "' >/dev/null 2>&1");
  ASSERT_EQ(code, 0);
  const json manifest = json::parse(ReadFile(dir / "png" / "plots.json"));
  std::vector<std::string> kinds;
  for (const auto& f : manifest["figures"]) {
    kinds.push_back(f["kind"]);
    const std::string png = ReadFile(dir / "png" / f["file"].get<std::string>());
    EXPECT_EQ(png.compare(0, kPngMagic.size(), kPngMagic), 0) << f["file"];
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"lhs_envelope", "lhs_input_space", "lhs_signals",
                                             "lhs_boxplots"}));
  // A missing column is an error naming the file.
  WriteText(dir / "bad" / "campaign.csv", "t_s,f_Hz\n0,50\n");
  EXPECT_EQ(
      Shell("'" + ResolvePython("") + "' '" + script.string() + "' '" + (dir / "bad").string() +
            "' --out '" + (dir / "png2").string() + "' >/dev/null 2>&1"),
      1);
}

TEST(RnmpcReport, RendersInHeadlessChromium) {
  if (Shell("command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1") !=
      0) {
    GTEST_SKIP() << "chromium is not installed (Debian package chromium): render check skipped";
  }
  TempDir dir;
  WriteTwoRuns(dir / "runs");
  const bool plots = PythonHasMatplotlib();
  std::vector<std::string> args = {"report", "--runs", (dir / "runs").string(), "--out",
                                   (dir / "r.html").string()};
  if (!plots) args.push_back("--no-plots");
  ASSERT_EQ(RunSrmpc(args).exit_code, 0);
  const std::string check =
      "bash '" + (fs::path(SRMPC_SOURCE_DIR) / "scripts" / "check_report_renders.sh").string() +
      "' ";
  EXPECT_EQ(Shell(check + "'" + (dir / "r.html").string() + "' --min-images " +
                  (plots ? "4" : "0") + " >/dev/null 2>&1"),
            0);
  // The check can fail: a blank page does not pass.
  WriteText(dir / "blank.html", "<!DOCTYPE html><html><body><table></table></body></html>");
  EXPECT_EQ(Shell(check + "'" + (dir / "blank.html").string() + "' >/dev/null 2>&1"), 1);
}

}  // namespace
}  // namespace srmpc::results
