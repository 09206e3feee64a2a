// srmpc::mpi — the search and the robustness campaigns over MPI ranks (docs/mpi.md).
//
// Built with OpenMPI when SRMPC_WITH_MPI is ON (the default when CMake finds MPI); without it
// the same functions exist and MpiSession's constructor throws srmpc::Error saying that this
// srmpc was built without MPI, so that `--mpi` is refused with a clear message.
//
// Threads: MPI is called only from the thread that created the session (the one that calls
// RunSearch or DistributedFor), never from the TBB workers (MPI_THREAD_FUNNELED).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "srmpc/sr_engine/search.h"

namespace srmpc::mpi {

// True when this build has MPI (SRMPC_WITH_MPI).
bool Available();

// The MPI environment of one program run: MPI_Init_thread in the constructor; Finish() ends
// it. A program makes at most one session.
class MpiSession {
 public:
  MpiSession();   // throws srmpc::Error without MPI or when MPI cannot start
  ~MpiSession();  // Finish(0) if not called
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  // Ends the session: exit code 0 -> MPI_Finalize; any other -> MPI_Abort with that code, which
  // ends every rank (a rank that failed alone would leave the others waiting in a collective).
  void Finish(int exit_code);

  // Rank 0's *text replaces every other rank's.
  void Broadcast(std::string* text) const;
  // Rank 0 receives every rank's `text`, in rank order; the other ranks receive {}.
  std::vector<std::string> GatherToRoot(const std::string& text) const;

 private:
  int rank_ = 0, size_ = 1;
  bool finished_ = false;
};

// Communication statistics of an exchange (for the scaling model of docs/mpi.md).
struct ExchangeStats {
  long long exchanges = 0;   // Exchange calls
  double wait_seconds = 0;   // sync: waiting for the slowest rank; async: in Finish only
  double comm_seconds = 0;   // moving the island updates (sync: once all ranks are there)
  long long bytes = 0;       // bytes received by this rank
  double codec_seconds = 0;  // encoding the own and decoding the received island updates
  long long islands_decoded = 0;
};

// The sync mode of `srmpc fit --mpi`: every synchronisation point is an MPI_Allgatherv of the
// island updates (EncodeIslandUpdates) and an MPI_Allreduce of the stop flags, so that every
// rank merges the same state and the result depends on (seed, populations) only.
class SyncIslandExchange : public sr::IslandExchange {
 public:
  SyncIslandExchange(const MpiSession& session, int num_features);
  int rank() const override { return session_.rank(); }
  int size() const override { return session_.size(); }
  bool synchronous() const override { return true; }
  void Exchange(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) override;
  void Finish(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) override;
  unsigned AnyOf(unsigned flags) override;
  const ExchangeStats& stats() const { return stats_; }

 private:
  const MpiSession& session_;
  int num_features_;
  ExchangeStats stats_;
};

// The async mode: at its own synchronisation points a rank sends its islands' updates to every
// other rank with MPI_Isend and takes whatever has arrived (MPI_Iprobe), never waiting for a
// slow rank; stop requests travel with the messages. Finish sends a last message and waits for
// every other rank's, so that rank 0 ends with every island and every hall-of-fame candidate.
// The result depends on the timing of the ranks.
class AsyncIslandExchange : public sr::IslandExchange {
 public:
  AsyncIslandExchange(const MpiSession& session, int num_features);
  ~AsyncIslandExchange() override;
  int rank() const override { return session_.rank(); }
  int size() const override { return session_.size(); }
  bool synchronous() const override { return false; }
  void Exchange(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) override;
  void Finish(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) override;
  unsigned AnyOf(unsigned flags) override;
  const ExchangeStats& stats() const { return stats_; }

 private:
  struct Impl;
  const MpiSession& session_;
  int num_features_;
  ExchangeStats stats_;
  std::unique_ptr<Impl> impl_;
};

// Runs tasks 0..n-1 over the ranks in rounds of `per_rank` tasks per rank: in each round rank r
// computes, with `run(indices, &results)` (its own threads), the round's tasks i with
// i % size == r; then rank 0 receives the round's results and calls sink(i, result) for them
// in task order. sink returning false ends the loop after that round on every rank. Returns
// the number of tasks handed to sink (on rank 0; 0 elsewhere).
std::size_t DistributedFor(
    const MpiSession& session, std::size_t n, std::size_t per_rank,
    const std::function<void(const std::vector<std::size_t>&, std::vector<std::string>*)>& run,
    const std::function<bool(std::size_t, const std::string&)>& sink);

}  // namespace srmpc::mpi
