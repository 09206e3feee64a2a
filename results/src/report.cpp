#include "srmpc/results/report.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/process.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"
#include "srmpc/common/version.h"

namespace srmpc::results {

// The results are made of the controllers' types (run summaries, metrics, bench runs).
using namespace srmpc::rnmpc;  // NOLINT(google-build-using-namespace): .cpp only

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The plot script's exit code for "matplotlib is missing" (scripts/plots/srmpc_plots.py).
constexpr int kPlotExitNoMatplotlib = 3;

// --- formatting ------------------------------------------------------------------------

std::string Printf(const char* format, double v) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

// The formats the report promises (docs/rnmpc.md): times and iteration counts with two
// decimals, metres with four, IAE with three, offsets and costs in %g.
std::string Ms(double v) { return Printf("%.2f", v); }
std::string Iter(double v) { return Printf("%.2f", v); }
std::string Metres(double v) { return Printf("%.4f", v); }
std::string Iae(double v) { return Printf("%.3f", v); }
std::string Offset(double v) { return Printf("%.3g", v); }
std::string Cost(double v) { return Printf("%.6g", v); }

std::string EnsembleText(const std::vector<int>& ensemble) {
  if (ensemble.empty()) return "-";
  std::string s;
  for (size_t i = 0; i < ensemble.size(); ++i) s += (i ? "," : "") + std::to_string(ensemble[i]);
  return s;
}

std::string RunLabel(const RunReport& r) {
  std::string label = r.controller;
  if (!r.ensemble.empty()) label += " [" + EnsembleText(r.ensemble) + "]";
  return label;
}

int ControllerRank(const std::string& controller) {
  static const std::vector<std::string> order = {"NMPC_MM", "NMPC_SRM", "RNMPC_SZ", "RNMPC_MZ"};
  const auto it = std::find(order.begin(), order.end(), controller);
  return it == order.end() ? static_cast<int>(order.size()) : static_cast<int>(it - order.begin());
}

constexpr const char* kCss = R"css(
body { font-family: "DejaVu Sans", Arial, Helvetica, sans-serif; margin: 2em; color: #222;
       max-width: 1200px; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.3em; border-bottom: 2px solid #888; padding-bottom: 0.2em; margin-top: 2em; }
h3 { font-size: 1.05em; margin-top: 1.4em; }
p.meta { color: #555; margin-top: 0; }
div.note { background: #fff4d6; border-left: 4px solid #e0a800; padding: 0.5em 1em;
           margin: 0.5em 0; }
table { border-collapse: collapse; margin: 0.5em 0 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; }
th { background: #eef1f5; text-align: left; font-weight: 600; }
td { text-align: right; font-variant-numeric: tabular-nums; }
td.text { text-align: left; }
tr.bad td { background: #fde2e2; }
table.verdict td.bad { background: #f8c9c9; font-weight: 600; }
table.verdict td.ok { background: #e3f4e3; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 0.9em; }
)css";

// --- the plot script -------------------------------------------------------------------

// A temporary folder removed on destruction (unless it was given by the user).
class ScratchDir {
 public:
  explicit ScratchDir(const fs::path& keep) {
    if (!keep.empty()) {
      path_ = keep;
      owned_ = false;
    } else {
      static std::atomic<int> counter{0};
      path_ = fs::temp_directory_path() /
              ("srmpc_report_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
      fs::remove_all(path_);
    }
    std::error_code ec;
    fs::create_directories(path_, ec);
    if (ec) throw Error("cannot create plot folder '" + path_.string() + "': " + ec.message());
  }
  ~ScratchDir() {
    std::error_code ec;
    if (owned_) fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  bool owned_ = true;
};

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Tail(const std::string& text, size_t max_chars) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t.size() <= max_chars ? t : "..." + t.substr(t.size() - max_chars);
}

struct PlotResult {
  std::vector<ReportFigure> figures;
  std::string skipped;                // why no figures, "" if they were drawn
  std::vector<std::string> warnings;  // the script's "warning: ..." lines (e.g. a run not drawn)
};

PlotResult DrawFigures(const std::vector<RunReport>& runs, const ReportOptions& options) {
  PlotResult result;
  if (options.plot_script.empty()) {
    result.skipped = "the plot script scripts/plots/plot_run.py was not found (give --plot-script)";
    return result;
  }
  std::error_code ec;
  if (!fs::is_regular_file(options.plot_script, ec)) {
    throw Error("plot script '" + options.plot_script.string() + "' does not exist");
  }
  ScratchDir scratch(options.plots_dir);
  const fs::path log = scratch.path() / "plot_run.log";
  std::vector<std::string> args = {options.python.empty() ? ResolvePython("") : options.python,
                                   options.plot_script.string()};
  for (const auto& r : runs) args.push_back(r.dir.string());
  args.insert(args.end(), {"--out", scratch.path().string()});
  if (!options.srmpc_program.empty())
    args.insert(args.end(), {"--srmpc", options.srmpc_program.string()});
  const int code = RunProcess(args, log);
  const std::string output = fs::exists(log) ? ReadBytes(log) : "";
  if (code == kExitCannotExec) {
    result.skipped = "no Python interpreter '" + args[0] + "' (install python3)";
    return result;
  }
  if (code == kPlotExitNoMatplotlib) {
    result.skipped = "matplotlib is missing (install the Debian package python3-matplotlib)";
    return result;
  }
  if (code != 0) {
    throw Error("plot script " + options.plot_script.string() + " failed (exit " +
                std::to_string(code) + "): " + Tail(output, 2000) +
                "\n(use --no-plots to write the report without figures)");
  }
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("warning: ", 0) == 0) result.warnings.push_back("Plot script " + line);
  }
  const fs::path manifest_path = scratch.path() / "plots.json";
  const json manifest = ReadJsonFile(manifest_path);
  CheckSchema(manifest, "srmpc.plots", 1, manifest_path.string());
  for (const JsonReader& f :
       JsonReader(manifest, manifest_path.string()).Array("figures").Elements()) {
    ReportFigure figure;
    figure.group = f.String("group");
    figure.title = f.String("title");
    figure.png = ReadBytes(scratch.path() / f.String("file"));
    result.figures.push_back(std::move(figure));
  }
  return result;
}

// --- HTML pieces -----------------------------------------------------------------------

void Row(std::ostringstream& h, const std::string& header, const std::vector<std::string>& cells,
         bool text = false, bool bad = false) {
  h << "<tr" << (bad ? " class=\"bad\"" : "") << "><th>" << HtmlEscape(header) << "</th>";
  for (const auto& c : cells) {
    h << "<td" << (text ? " class=\"text\"" : "") << ">" << HtmlEscape(c) << "</td>";
  }
  h << "</tr>\n";
}

template <typename F>
std::vector<std::string> Cells(const std::vector<const RunReport*>& runs, F f) {
  std::vector<std::string> cells;
  for (const RunReport* r : runs) cells.push_back(f(*r));
  return cells;
}

double SumIae(const RunReport& r, int output) {
  double s = 0;
  for (const auto& seg : r.metrics.segments) s += seg.iae[output];
  return s;
}

void ComparisonTable(std::ostringstream& h, const std::vector<const RunReport*>& runs) {
  const RunReport* reference = nullptr;
  for (const RunReport* r : runs) {
    if (r->controller == "NMPC_MM" && !reference) reference = r;
  }
  h << "<table class=\"comparison\">\n";
  Row(h, "controller", Cells(runs, [](const RunReport& r) { return RunLabel(r); }), true);
  Row(h, "folder", Cells(runs, [](const RunReport& r) { return r.name; }), true);
  Row(h, "solver", Cells(runs, [](const RunReport& r) { return r.solver; }), true);
  Row(h, "ensemble (zones)",
      Cells(runs, [](const RunReport& r) { return EnsembleText(r.ensemble); }), true);
  Row(h, "measurement noise",
      Cells(runs, [](const RunReport& r) { return std::string(r.noise ? "yes" : "no"); }), true);
  Row(h, "samples", Cells(runs, [](const RunReport& r) { return std::to_string(r.samples); }));
  Row(h, "solve time mean [ms]",
      Cells(runs, [](const RunReport& r) { return Ms(r.metrics.solve_time_mean_ms); }));
  Row(h, "solve time median [ms]",
      Cells(runs, [](const RunReport& r) { return Ms(r.metrics.solve_time_median_ms); }));
  Row(h, "solve time p99 [ms]",
      Cells(runs, [](const RunReport& r) { return Ms(r.metrics.solve_time_p99_ms); }));
  Row(h, "solve time max [ms]",
      Cells(runs, [](const RunReport& r) { return Ms(r.metrics.solve_time_max_ms); }));
  if (reference) {
    // The paper's speed-up ratio: NMPC_MM's mean time over this controller's.
    Row(h, "speed-up vs NMPC_MM (mean)", Cells(runs, [&](const RunReport& r) {
          return Printf("%.2f",
                        reference->metrics.solve_time_mean_ms / r.metrics.solve_time_mean_ms);
        }));
  }
  Row(h, "SQP iterations (mean)",
      Cells(runs, [](const RunReport& r) { return Iter(r.metrics.sqp_iterations_mean); }));
  Row(h, "QP iterations (mean)",
      Cells(runs, [](const RunReport& r) { return Iter(r.metrics.qp_iterations_mean); }));
  bool any_fallback = false, any_violation = false;
  for (const RunReport* r : runs) {
    any_fallback |= r->metrics.fallbacks > 0;
    any_violation |= r->metrics.violation_samples > 0;
  }
  Row(h, "fallbacks",
      Cells(runs, [](const RunReport& r) { return std::to_string(r.metrics.fallbacks); }), false,
      any_fallback);
  Row(h, "violation samples",
      Cells(runs, [](const RunReport& r) { return std::to_string(r.metrics.violation_samples); }),
      false, any_violation);
  Row(h, "worst violation [m]",
      Cells(runs, [](const RunReport& r) { return Metres(r.metrics.worst_violation_m); }), false,
      any_violation);
  Row(h, "min margin [m]",
      Cells(runs, [](const RunReport& r) { return Metres(r.metrics.min_margin_m); }));
  Row(h, "IAE H [m x samples]", Cells(runs, [](const RunReport& r) { return Iae(SumIae(r, 0)); }));
  Row(h, "IAE q_c [m3/h x samples]",
      Cells(runs, [](const RunReport& r) { return Iae(SumIae(r, 1)); }));
  auto last_offset = [](const RunReport& r, int i) {
    return r.metrics.segments.empty() ? std::string("n/a")
                                      : Offset(r.metrics.segments.back().final_offset[i]);
  };
  Row(h, "final offset H [m]", Cells(runs, [&](const RunReport& r) { return last_offset(r, 0); }));
  Row(h, "final offset q_c [m3/h]",
      Cells(runs, [&](const RunReport& r) { return last_offset(r, 1); }));
  Row(h, "total cost", Cells(runs, [](const RunReport& r) { return Cost(r.metrics.total_cost); }));
  h << "</table>\n";
}

// The verdict, first on the page: one row per run (scenario x controller) with what decides
// it — violations, worst violation, least margin, IAE, mean and p99 solve time — and the
// violation cells coloured where the controller left the envelope.
void VerdictTable(std::ostringstream& h, const std::vector<RunReport>& runs) {
  h << "<table class=\"verdict\">\n<tr><th>scenario</th><th>controller</th><th>form</th>"
       "<th>violation samples</th><th>worst violation [m]</th><th>min margin [m]</th>"
       "<th>IAE H</th><th>IAE q_c</th><th>mean [ms]</th><th>p99 [ms]</th></tr>\n";
  for (const auto& r : runs) {
    const bool bad = r.metrics.violation_samples > 0;
    const char* cls = bad ? " class=\"bad\"" : " class=\"ok\"";
    h << "<tr><td class=\"text\"><a href=\"#scenario-" << HtmlEscape(r.scenario) << "\">"
      << HtmlEscape(r.scenario) << "</a></td><td class=\"text\">" << HtmlEscape(RunLabel(r))
      << "</td><td class=\"text\">" << HtmlEscape(r.constraint_correction) << "</td><td" << cls
      << ">" << r.metrics.violation_samples << "</td><td" << cls << ">"
      << Metres(r.metrics.worst_violation_m) << "</td><td>" << Metres(r.metrics.min_margin_m)
      << "</td><td>" << Iae(SumIae(r, 0)) << "</td><td>" << Iae(SumIae(r, 1)) << "</td><td>"
      << Ms(r.metrics.solve_time_mean_ms) << "</td><td>" << Ms(r.metrics.solve_time_p99_ms)
      << "</td></tr>\n";
  }
  h << "</table>\n";
}

void SegmentTable(std::ostringstream& h, const std::vector<const RunReport*>& runs) {
  // Two runs of one controller (e.g. two tunings) are told apart by their folder.
  auto label = [&](const RunReport& r) {
    int same = 0;
    for (const RunReport* o : runs) same += RunLabel(*o) == RunLabel(r);
    return same > 1 ? RunLabel(r) + " (" + r.name + ")" : RunLabel(r);
  };
  size_t segments = 0;
  for (const RunReport* r : runs) segments = std::max(segments, r->metrics.segments.size());
  h << "<table class=\"segments\">\n<tr><th>segment (k)</th><th>starts with</th>"
       "<th>set-point H [m], q_c [m3/h]</th>"
       "<th>controller</th><th>IAE H</th><th>IAE q_c</th><th>settling H [samples]</th>"
       "<th>settling q_c [samples]</th><th>final offset H [m]</th>"
       "<th>final offset q_c [m3/h]</th></tr>\n";
  for (size_t s = 0; s < segments; ++s) {
    bool first = true;
    for (const RunReport* r : runs) {
      if (s >= r->metrics.segments.size()) continue;
      const SegmentMetrics& m = r->metrics.segments[s];
      h << "<tr>";
      if (first) {
        // Runs of one scenario share its segments; the first run's bounds label the row.
        h << "<td class=\"text\">" << m.start_k << "&ndash;" << m.end_k
          << "</td><td class=\"text\">" << HtmlEscape(m.event.empty() ? "-" : m.event)
          << "</td><td class=\"text\">"
          << HtmlEscape(Printf("%g", m.setpoint[0]) + ", " + Printf("%g", m.setpoint[1]))
          << "</td>";
      } else {
        h << "<td></td><td></td><td></td>";
      }
      first = false;
      auto settle = [](int v) { return v < 0 ? std::string("not settled") : std::to_string(v); };
      h << "<td class=\"text\">" << HtmlEscape(label(*r)) << "</td><td>" << Iae(m.iae[0])
        << "</td><td>" << Iae(m.iae[1]) << "</td><td>" << settle(m.settling_samples[0])
        << "</td><td>" << settle(m.settling_samples[1]) << "</td><td>"
        << HtmlEscape(Offset(m.final_offset[0])) << "</td><td>"
        << HtmlEscape(Offset(m.final_offset[1])) << "</td></tr>\n";
    }
  }
  h << "</table>\n";
}

void Figures(std::ostringstream& h, const std::vector<ReportFigure>& figures,
             const std::string& group) {
  for (const auto& f : figures) {
    if (f.group != group) continue;
    h << "<figure><img alt=\"" << HtmlEscape(f.title) << "\" src=\"data:image/png;base64,"
      << Base64Encode(f.png) << "\"><figcaption>" << HtmlEscape(f.title)
      << "</figcaption></figure>\n";
  }
}

}  // namespace

bool ReportOptions::IsValid(std::string* error) const {
  if (title.empty()) return Fail(error, "report.title: must not be empty");
  if (plots && !plot_script.empty() && plot_script.filename().empty()) {
    return Fail(error, "report.plot_script: must name a file");
  }
  return true;
}

std::string ReportSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"runs", double(runs)}, {"figures", double(figures)}});
}

const char* ToString(ReportSummary::Status status) {
  switch (status) {
    case ReportSummary::Status::kNotRun:
      return "not_run";
    case ReportSummary::Status::kSuccess:
      return "success";
    case ReportSummary::Status::kPlotsSkipped:
      return "plots_skipped";
  }
  return "unknown";
}

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Base64Encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const size_t rest = bytes.size() - i;
  if (rest > 0) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::vector<fs::path> FindRunFolders(const fs::path& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error("--runs '" + root.string() + "' is not a folder");
  std::vector<fs::path> found;
  if (fs::is_regular_file(root / "summary.json", ec)) found.push_back(root);
  for (fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec),
       end;
       it != end; it.increment(ec)) {
    if (ec) throw Error("cannot list '" + root.string() + "': " + ec.message());
    if (it->is_directory(ec) && !it->is_symlink(ec) &&
        fs::is_regular_file(it->path() / "summary.json", ec)) {
      found.push_back(it->path());
    }
  }
  if (ec) throw Error("cannot list '" + root.string() + "': " + ec.message());
  std::sort(found.begin(), found.end());
  return found;
}

RunReport ReadRunReport(const fs::path& dir, const fs::path& root) {
  const fs::path path = dir / "summary.json";
  RunReport r;
  static_cast<RunSummary&>(r) = RunSummaryFromJson(ReadJsonFile(path), path.string());
  r.dir = dir;
  const fs::path rel = dir.lexically_relative(root);
  r.name = rel.empty() ? dir.string() : rel.string();
  return r;
}

void SortRuns(std::vector<RunReport>* runs) {
  std::stable_sort(runs->begin(), runs->end(), [](const RunReport& a, const RunReport& b) {
    if (a.scenario != b.scenario) return a.scenario < b.scenario;
    const int ra = ControllerRank(a.controller), rb = ControllerRank(b.controller);
    if (ra != rb) return ra < rb;
    if (a.controller != b.controller) return a.controller < b.controller;
    if (a.ensemble.size() != b.ensemble.size()) return a.ensemble.size() < b.ensemble.size();
    if (a.ensemble != b.ensemble) return a.ensemble < b.ensemble;
    return a.name < b.name;
  });
}

std::string RenderReportHtml(const std::vector<RunReport>& runs,
                             const std::vector<ReportFigure>& figures, const std::string& title,
                             const std::string& root_label, const std::vector<std::string>& notes) {
  std::vector<std::string> groups;
  for (const auto& r : runs) {
    if (std::find(groups.begin(), groups.end(), r.scenario) == groups.end()) {
      groups.push_back(r.scenario);
    }
  }
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << HtmlEscape(title) << "</title>\n<style>" << kCss << "</style>\n</head>\n<body>\n<h1>"
    << HtmlEscape(title) << "</h1>\n<p class=\"meta\">" << runs.size() << " run(s) under <code>"
    << HtmlEscape(root_label) << "</code> in " << groups.size() << " scenario(s); written by "
    << HtmlEscape(kProducer) << ".</p>\n";
  h << "<h2 id=\"verdict\">Verdict</h2>\n";
  VerdictTable(h, runs);
  for (const auto& n : notes) h << "<div class=\"note\">" << HtmlEscape(n) << "</div>\n";
  for (const auto& g : groups) {
    std::vector<const RunReport*> members;
    for (const auto& r : runs) {
      if (r.scenario == g) members.push_back(&r);
    }
    h << "<h2 id=\"scenario-" << HtmlEscape(g) << "\">Scenario " << HtmlEscape(g) << "</h2>\n"
      << "<h3>Controllers side by side</h3>\n";
    ComparisonTable(h, members);
    h << "<h3>Tracking per set-point segment</h3>\n";
    SegmentTable(h, members);
    bool any = false;
    for (const auto& f : figures) any |= f.group == g;
    if (any) {
      h << "<h3>Figures</h3>\n";
      Figures(h, figures, g);
    }
  }
  // Figures of groups without a run (none today) still belong in the page.
  for (const auto& f : figures) {
    if (std::find(groups.begin(), groups.end(), f.group) == groups.end()) {
      h << "<figure><img alt=\"" << HtmlEscape(f.title) << "\" src=\"data:image/png;base64,"
        << Base64Encode(f.png) << "\"><figcaption>" << HtmlEscape(f.title)
        << "</figcaption></figure>\n";
    }
  }
  h << "</body>\n</html>\n";
  return h.str();
}

fs::path FindPlotScript(const fs::path& executable) {
  std::error_code ec;
  fs::path dir = fs::weakly_canonical(executable, ec).parent_path();
  if (ec || dir.empty()) dir = executable.parent_path();
  const fs::path installed = dir.parent_path() / "share" / "srmpc" / "plots" / "plot_run.py";
  if (fs::is_regular_file(installed, ec)) return installed;
  for (fs::path p = dir; !p.empty(); p = p.parent_path()) {
    const fs::path candidate = p / "scripts" / "plots" / "plot_run.py";
    if (fs::is_regular_file(candidate, ec)) return candidate;
    if (p == p.root_path()) break;
  }
  return {};
}

std::string ResolvePython(const std::string& flag) {
  if (!flag.empty()) return flag;
  if (const char* env = std::getenv("SRMPC_PYTHON"); env && *env) return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

ReportSummary WriteReport(const fs::path& runs_root, const fs::path& out_html,
                          const ReportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("report options: " + why);
  ReportSummary summary;
  const std::vector<fs::path> dirs = FindRunFolders(runs_root);
  if (dirs.empty()) {
    throw Error("no run folder (a folder with summary.json) under '" + runs_root.string() + "'");
  }
  // Every summary is read before anything is drawn or written, so a bad one fails fast and
  // leaves no report behind.
  std::vector<RunReport> runs;
  for (const auto& d : dirs) runs.push_back(ReadRunReport(d, runs_root));
  SortRuns(&runs);
  std::vector<std::string> notes;
  std::vector<ReportFigure> figures;
  summary.status = ReportSummary::Status::kSuccess;
  if (options.plots) {
    PlotResult plots = DrawFigures(runs, options);
    figures = std::move(plots.figures);
    notes.insert(notes.end(), plots.warnings.begin(), plots.warnings.end());
    if (!plots.skipped.empty()) {
      summary.status = ReportSummary::Status::kPlotsSkipped;
      notes.push_back("Figures skipped: " + plots.skipped + ".");
    }
  }
  const std::string html =
      RenderReportHtml(runs, figures, options.title, runs_root.string(), notes);
  if (out_html.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(out_html.parent_path(), ec);
    if (ec)
      throw Error("cannot create folder '" + out_html.parent_path().string() +
                  "': " + ec.message());
  }
  WriteFileAtomically(out_html, html);
  summary.runs = static_cast<int>(runs.size());
  summary.figures = static_cast<int>(figures.size());
  summary.html = out_html;
  summary.message =
      summary.status == ReportSummary::Status::kSuccess ? "report written" : notes.front();
  return summary;
}

}  // namespace srmpc::results
