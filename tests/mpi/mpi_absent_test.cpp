// The stand-in of srmpc::mpi that builds without MPI use (mpi/src/mpi_absent.cpp): the session
// refuses to start with a message that says why and what to do.
#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/mpi/mpi.h"

namespace srmpc::mpi {
namespace {

TEST(MpiAbsent, SessionRefusesToStartSayingWhy) {
  EXPECT_FALSE(Available());
  try {
    MpiSession session;
    FAIL() << "a session started without MPI";
  } catch (const srmpc::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("built without MPI"), std::string::npos) << m;
    EXPECT_NE(m.find("libopenmpi-dev"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace srmpc::mpi
