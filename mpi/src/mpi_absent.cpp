// srmpc::mpi in a build without MPI (SRMPC_WITH_MPI OFF or MPI not found): the session cannot
// start, so nothing else can be reached; `--mpi` gets a clear error (docs/mpi.md).
#include "srmpc/common/error.h"
#include "srmpc/mpi/mpi.h"

namespace srmpc::mpi {

namespace {
[[noreturn]] void NotBuilt() {
  throw srmpc::Error(
      "--mpi: this srmpc was built without MPI (SRMPC_WITH_MPI is OFF or MPI was not found); "
      "install libopenmpi-dev (scripts/install_deps.sh) and rebuild");
}
}  // namespace

bool Available() { return false; }
MpiSession::MpiSession() { NotBuilt(); }
MpiSession::~MpiSession() = default;
void MpiSession::Finish(int) {}
void MpiSession::Broadcast(std::string*) const { NotBuilt(); }
std::vector<std::string> MpiSession::GatherToRoot(const std::string&) const { NotBuilt(); }
SyncIslandExchange::SyncIslandExchange(const MpiSession& session, int num_features)
    : session_(session), num_features_(num_features) {}
void SyncIslandExchange::Exchange(std::vector<sr::IslandUpdate>*, std::vector<char>*) {
  NotBuilt();
}
void SyncIslandExchange::Finish(std::vector<sr::IslandUpdate>*, std::vector<char>*) { NotBuilt(); }
unsigned SyncIslandExchange::AnyOf(unsigned) { NotBuilt(); }
struct AsyncIslandExchange::Impl {};
AsyncIslandExchange::AsyncIslandExchange(const MpiSession& session, int num_features)
    : session_(session), num_features_(num_features) {}
AsyncIslandExchange::~AsyncIslandExchange() = default;
void AsyncIslandExchange::Exchange(std::vector<sr::IslandUpdate>*, std::vector<char>*) {
  NotBuilt();
}
void AsyncIslandExchange::Finish(std::vector<sr::IslandUpdate>*, std::vector<char>*) { NotBuilt(); }
unsigned AsyncIslandExchange::AnyOf(unsigned) { NotBuilt(); }
std::size_t DistributedFor(
    const MpiSession&, std::size_t, std::size_t,
    const std::function<void(const std::vector<std::size_t>&, std::vector<std::string>*)>&,
    const std::function<bool(std::size_t, const std::string&)>&) {
  NotBuilt();
}

}  // namespace srmpc::mpi
