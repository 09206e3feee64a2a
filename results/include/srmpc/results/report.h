// The run report: one self-contained HTML page (inline CSS, figures embedded as base64 PNG
// data URIs, no external reference) that puts a set of closed-loop runs side by side — the
// summary.json of every run folder under a root, grouped by scenario, with the figures drawn by
// scripts/plots/plot_run.py. This is the engine of `srmpc report`.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "srmpc/rnmpc/metrics.h"

namespace srmpc::results {

// One run folder: its summary.json read back by RunSummaryFromJson (metrics.h), and where it is.
struct RunReport : rnmpc::RunSummary {
  std::filesystem::path dir;  // the run folder
  std::string name;           // the folder relative to the report's root ("." for the root)
};

// A figure to embed: the PNG bytes, the scenario group it belongs to ("" = the whole report).
struct ReportFigure {
  std::string group;
  std::string title;
  std::string png;  // raw PNG file content
};

struct ReportOptions {
  // Page title (<title> and the heading); escaped like every other text.
  std::string title = "srmpc run report";
  // Draw the figures with the plot script; false writes the tables only.
  bool plots = true;
  // scripts/plots/plot_run.py; empty = not found, the report then says plots were skipped.
  std::filesystem::path plot_script;
  // The Python interpreter; empty = ResolvePython("").
  std::string python;
  // The srmpc program the plot script calls for the envelope curves (`srmpc envelope`); empty
  // lets the script look for it itself.
  std::filesystem::path srmpc_program;
  // Keep the PNG files and plots.json in this folder; empty = a temporary folder, removed.
  std::filesystem::path plots_dir;

  bool IsValid(std::string* error) const;
};

struct ReportSummary {
  enum class Status {
    kNotRun,
    kSuccess,       // report written, with figures if plots were asked for
    kPlotsSkipped,  // report written without figures: no Python, no matplotlib or no script
  };
  Status status = Status::kNotRun;
  std::string message = "WriteReport was not called";
  int runs = 0;
  int figures = 0;
  std::filesystem::path html;  // the report written

  bool IsSolutionUsable() const {
    return status == Status::kSuccess || status == Status::kPlotsSkipped;
  }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

const char* ToString(ReportSummary::Status status);

// &, <, >, " and ' as HTML character references: safe in text and in quoted attributes.
std::string HtmlEscape(std::string_view text);

// Standard base64 (RFC 4648 section 4) with '=' padding.
std::string Base64Encode(std::string_view bytes);

// Every folder under `root` (root included) holding a summary.json, sorted by path. Does not
// follow symbolic links to folders. Throws srmpc::Error if root is not a folder.
std::vector<std::filesystem::path> FindRunFolders(const std::filesystem::path& root);

// Reads DIR/summary.json. Throws srmpc::Error naming the file (with line and column for a
// syntax error) and the field for a missing or mistyped key.
RunReport ReadRunReport(const std::filesystem::path& dir, const std::filesystem::path& root);

// Runs in report order: by scenario, then NMPC_MM, NMPC_SRM, RNMPC_SZ, RNMPC_MZ (others after,
// by name), then ensemble size and folder name.
void SortRuns(std::vector<RunReport>* runs);

// The whole page. `notes` are shown under the heading (e.g. why plots were skipped).
std::string RenderReportHtml(const std::vector<RunReport>& runs,
                             const std::vector<ReportFigure>& figures, const std::string& title,
                             const std::string& root_label, const std::vector<std::string>& notes);

// The plot script that ships with the program: the first `scripts/plots/plot_run.py` found in
// the executable's folder or one of its parents (a build folder inside the source tree, e.g.
// build/bin/srmpc), or `share/srmpc/plots/plot_run.py` beside an installed bin/ folder. Empty
// when there is none.
std::filesystem::path FindPlotScript(const std::filesystem::path& executable);

// The interpreter to run the plot script with: `flag` if given, else $SRMPC_PYTHON, else
// /usr/bin/python3 when it exists (the Debian interpreter that sees python3-matplotlib even
// when a virtualenv's or pyenv's python3 comes first on PATH), else "python3" from PATH.
std::string ResolvePython(const std::string& flag);

// Reads every run under `runs_root`, draws the figures (options.plots), renders the page and
// writes it atomically to `out_html`. Throws srmpc::Error (and writes nothing) for: no run
// folder, a malformed summary.json (named), invalid options, a plot script given explicitly
// that does not exist, or a plot script that fails (its stderr is quoted). A missing Python or
// matplotlib is not an error: the report is written without figures and says so.
ReportSummary WriteReport(const std::filesystem::path& runs_root,
                          const std::filesystem::path& out_html, const ReportOptions& options);

}  // namespace srmpc::results
