// Progress output of long searches: on a terminal a live block (iteration, evaluations/s and
// the best equation per complexity, like PySR's), redrawn in place; otherwise one plain log
// line per report, so that logs stay readable.
#pragma once

#include <ostream>

#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {

class ProgressPrinter {
 public:
  // `live` = redraw in place with ANSI escapes (use it only on a TTY).
  ProgressPrinter(std::ostream& out, bool live) : out_(out), live_(live) {}
  void operator()(const ProgressInfo& info);

 private:
  std::ostream& out_;
  bool live_;
  int lines_drawn_ = 0;
};

}  // namespace srmpc::sr
