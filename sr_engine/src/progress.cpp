#include "srmpc/sr_engine/progress.h"

#include <cstdio>
#include <string>

namespace srmpc::sr {

void ProgressPrinter::operator()(const ProgressInfo& info) {
  char head[256];
  const double best = info.front.empty() ? 0.0 : info.front.back().loss;
  std::snprintf(head, sizeof head,
                "iteration %d/%d  evals %lld  %.3g evals/s  %.1f s  best loss %.6g", info.iteration,
                info.niterations, info.evaluations, info.evaluations_per_second, info.seconds,
                best);
  const std::vector<std::string> empty;
  const auto& names = info.feature_names ? *info.feature_names : empty;
  if (!live_) {
    out_ << "[sr] " << head;
    if (!info.front.empty()) out_ << "  " << ToInfix(info.front.back().expr, names);
    out_ << "\n";
    out_.flush();
    return;
  }
  std::string block;
  if (lines_drawn_ > 0) block += "\033[" + std::to_string(lines_drawn_) + "A\033[J";
  block += head;
  block += "\n";
  char line[128];
  std::snprintf(line, sizeof line, "%-10s %-13s %s\n", "complexity", "loss", "equation");
  block += line;
  int lines = 2;
  for (const Member& m : info.front) {
    std::snprintf(line, sizeof line, "%-10d %-13.6g ", m.complexity, m.loss);
    std::string eq = ToInfix(m.expr, names);
    if (eq.size() > 100) eq = eq.substr(0, 97) + "...";
    block += line + eq + "\n";
    ++lines;
  }
  out_ << block;
  out_.flush();
  lines_drawn_ = info.final ? 0 : lines;
}

}  // namespace srmpc::sr
