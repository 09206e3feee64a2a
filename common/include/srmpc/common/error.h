// The one exception type srmpc throws at its boundaries (file and option errors a user can
// cause). Algorithms report their outcome in a Summary instead; the control loop never throws.
#pragma once

#include <stdexcept>
#include <string>

namespace srmpc {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace srmpc
