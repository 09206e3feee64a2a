// srmpc::mpi with MPI (SRMPC_WITH_MPI); the build without it compiles mpi_absent.cpp instead.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <numeric>

#include "srmpc/common/error.h"
#include "srmpc/mpi/mpi.h"

namespace srmpc::mpi {

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int CheckedCount(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw srmpc::Error(std::string("mpi: ") + what + " of " + std::to_string(n) +
                       " bytes exceeds MPI's 2 GiB message limit; use fewer populations per rank");
  }
  return static_cast<int>(n);
}

// Every rank's `mine`, concatenated in rank order, on every rank (root_only: on rank 0 only).
std::vector<std::string> GatherStrings(const std::string& mine, int size, bool root_only) {
  const int len = CheckedCount(mine.size(), "a message");
  std::vector<int> lens(size);
  if (root_only) {
    MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  } else {
    MPI_Allgather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, MPI_COMM_WORLD);
  }
  std::vector<int> offsets(size, 0);
  std::size_t total = 0;
  for (int r = 0; r < size; ++r) {
    offsets[r] = CheckedCount(total, "a gathered message");
    total += static_cast<std::size_t>(lens[r]);
  }
  CheckedCount(total, "a gathered message");
  std::string all(total, '\0');
  if (root_only) {
    MPI_Gatherv(mine.data(), len, MPI_BYTE, all.data(), lens.data(), offsets.data(), MPI_BYTE, 0,
                MPI_COMM_WORLD);
  } else {
    MPI_Allgatherv(mine.data(), len, MPI_BYTE, all.data(), lens.data(), offsets.data(), MPI_BYTE,
                   MPI_COMM_WORLD);
  }
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (root_only && rank != 0) return {};
  std::vector<std::string> out(size);
  for (int r = 0; r < size; ++r) out[r] = all.substr(offsets[r], lens[r]);
  return out;
}

}  // namespace

bool Available() { return true; }

MpiSession::MpiSession() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) throw srmpc::Error("mpi: MPI is already initialised in this process");
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    throw srmpc::Error("mpi: MPI_Init_thread failed");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { Finish(0); }

void MpiSession::Finish(int exit_code) {
  if (finished_) return;
  finished_ = true;
  if (exit_code != 0 && size_ > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
  MPI_Finalize();
}

void MpiSession::Broadcast(std::string* text) const {
  unsigned long long n = text->size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  text->resize(n);
  MPI_Bcast(text->data(), CheckedCount(n, "a broadcast"), MPI_BYTE, 0, MPI_COMM_WORLD);
}

std::vector<std::string> MpiSession::GatherToRoot(const std::string& text) const {
  return GatherStrings(text, size_, /*root_only=*/true);
}

SyncIslandExchange::SyncIslandExchange(const MpiSession& session, int num_features)
    : session_(session), num_features_(num_features) {}

void SyncIslandExchange::Exchange(std::vector<sr::IslandUpdate>* updates,
                                  std::vector<char>* fresh) {
  std::vector<int> owned;
  for (int p = rank(); p < static_cast<int>(updates->size()); p += size()) owned.push_back(p);
  const auto tc = Clock::now();
  const std::string mine = sr::EncodeIslandUpdates(*updates, owned);
  stats_.codec_seconds += Since(tc);
  const auto t0 = Clock::now();
  MPI_Barrier(MPI_COMM_WORLD);  // separates waiting for the slowest rank from moving the data
  stats_.wait_seconds += Since(t0);
  const auto t1 = Clock::now();
  const std::vector<std::string> all = GatherStrings(mine, size(), /*root_only=*/false);
  stats_.comm_seconds += Since(t1);
  ++stats_.exchanges;
  const auto td = Clock::now();
  for (int r = 0; r < size(); ++r) {
    stats_.bytes += static_cast<long long>(all[r].size());
    if (r != rank()) {
      stats_.islands_decoded +=
          static_cast<long long>(sr::DecodeIslandUpdates(all[r], num_features_, updates).size());
    }
  }
  stats_.codec_seconds += Since(td);
  fresh->assign(updates->size(), 1);
}

void SyncIslandExchange::Finish(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) {
  for (int p = rank(); p < static_cast<int>(updates->size()); p += size()) (*fresh)[p] = 1;
}

unsigned SyncIslandExchange::AnyOf(unsigned flags) {
  unsigned out = 0;
  MPI_Allreduce(&flags, &out, 1, MPI_UNSIGNED, MPI_BOR, MPI_COMM_WORLD);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Async mode. A message is 4 bytes of stop flags followed by EncodeIslandUpdates' bytes; tag
// kData during the run, kFinal for a rank's last message.

namespace {
constexpr int kDataTag = 71, kFinalTag = 72;
}  // namespace

struct AsyncIslandExchange::Impl {
  std::vector<std::shared_ptr<const std::string>>
      buffers;  // per request: its data, kept until it completes
  std::vector<MPI_Request> requests;
  std::vector<char> final_from;  // per rank: its kFinal message has arrived
  unsigned remote_flags = 0;
  unsigned announced = 0;  // flags already sent to the others

  void Reap() {
    for (std::size_t i = 0; i < requests.size();) {
      int done = 0;
      MPI_Test(&requests[i], &done, MPI_STATUS_IGNORE);
      if (done) {
        requests[i] = requests.back();
        requests.pop_back();
        buffers[i] = std::move(buffers.back());
        buffers.pop_back();
      } else {
        ++i;
      }
    }
  }
  void SendToOthers(int rank, int size, int tag, unsigned flags, const std::string& body) {
    auto buf = std::make_shared<std::string>(sizeof flags, '\0');
    std::copy_n(reinterpret_cast<const char*>(&flags), sizeof flags, buf->data());
    *buf += body;
    const int n = CheckedCount(buf->size(), "an island message");
    for (int r = 0; r < size; ++r) {
      if (r == rank) continue;
      MPI_Request req;
      MPI_Isend(buf->data(), n, MPI_BYTE, r, tag, MPI_COMM_WORLD, &req);
      requests.push_back(req);
      buffers.push_back(buf);
    }
  }
};

AsyncIslandExchange::AsyncIslandExchange(const MpiSession& session, int num_features)
    : session_(session), num_features_(num_features), impl_(std::make_unique<Impl>()) {
  impl_->final_from.assign(session.size(), 0);
}

// Finish completes every send of a run that ended normally; after a failure the session ends
// with MPI_Abort, so sends still under way are not waited for here (that could wait forever).
AsyncIslandExchange::~AsyncIslandExchange() = default;

namespace {

// Takes one waiting message (blocking: waits for one) into updates/fresh; returns false when
// none is waiting. Several updates of one island since the last call add up: evaluations and
// candidates are summed, the island is the latest.
bool ReceiveOne(bool blocking, int num_features, std::vector<sr::IslandUpdate>* updates,
                std::vector<char>* fresh, unsigned* flags, std::vector<char>* final_from,
                long long* bytes) {
  MPI_Status st;
  int waiting = 0;
  if (blocking) {
    MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    waiting = 1;
  } else {
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &waiting, &st);
  }
  if (!waiting) return false;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  std::string msg(static_cast<std::size_t>(n), '\0');
  MPI_Recv(msg.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  *bytes += n;
  if (st.MPI_TAG == kFinalTag) (*final_from)[st.MPI_SOURCE] = 1;
  unsigned f = 0;
  if (msg.size() < sizeof f) throw srmpc::Error("mpi: truncated island message");
  std::copy_n(msg.data(), sizeof f, reinterpret_cast<char*>(&f));
  *flags |= f;
  std::vector<sr::IslandUpdate> got(updates->size());
  for (int p : sr::DecodeIslandUpdates(msg.substr(sizeof f), num_features, &got)) {
    sr::IslandUpdate& u = (*updates)[p];
    const long long evaluations = (*fresh)[p] ? u.evaluations : 0;
    if ((*fresh)[p])
      got[p].best_seen.insert(got[p].best_seen.begin(), u.best_seen.begin(), u.best_seen.end());
    u.island = std::move(got[p].island);
    u.evaluations = evaluations + got[p].evaluations;
    u.best_seen = std::move(got[p].best_seen);
    (*fresh)[p] = 1;
  }
  return true;
}

}  // namespace

void AsyncIslandExchange::Exchange(std::vector<sr::IslandUpdate>* updates,
                                   std::vector<char>* fresh) {
  const auto t0 = Clock::now();
  std::vector<int> owned;
  for (int p = rank(); p < static_cast<int>(updates->size()); p += size()) {
    owned.push_back(p);
    (*fresh)[p] = 1;
  }
  impl_->Reap();
  impl_->SendToOthers(rank(), size(), kDataTag, impl_->announced,
                      sr::EncodeIslandUpdates(*updates, owned));
  while (ReceiveOne(false, num_features_, updates, fresh, &impl_->remote_flags, &impl_->final_from,
                    &stats_.bytes)) {
  }
  ++stats_.exchanges;
  stats_.comm_seconds += Since(t0);
}

void AsyncIslandExchange::Finish(std::vector<sr::IslandUpdate>* updates, std::vector<char>* fresh) {
  const auto t0 = Clock::now();
  std::vector<int> owned;
  for (int p = rank(); p < static_cast<int>(updates->size()); p += size()) {
    owned.push_back(p);
    (*fresh)[p] = 1;
  }
  impl_->SendToOthers(rank(), size(), kFinalTag, impl_->announced,
                      sr::EncodeIslandUpdates(*updates, owned));
  impl_->final_from[rank()] = 1;
  auto all_final = [&] {
    return std::all_of(impl_->final_from.begin(), impl_->final_from.end(),
                       [](char c) { return c != 0; });
  };
  while (!all_final()) {
    ReceiveOne(true, num_features_, updates, fresh, &impl_->remote_flags, &impl_->final_from,
               &stats_.bytes);
  }
  if (!impl_->requests.empty()) {
    MPI_Waitall(static_cast<int>(impl_->requests.size()), impl_->requests.data(),
                MPI_STATUSES_IGNORE);
    impl_->requests.clear();
    impl_->buffers.clear();
  }
  stats_.wait_seconds += Since(t0);
}

unsigned AsyncIslandExchange::AnyOf(unsigned flags) {
  if (flags & ~impl_->announced) {  // a new stop request here: tell the others at once
    impl_->announced |= flags;
    impl_->SendToOthers(rank(), size(), kDataTag, impl_->announced,
                        sr::EncodeIslandUpdates({}, {}));
  }
  return flags | impl_->remote_flags;
}

std::size_t DistributedFor(
    const MpiSession& session, std::size_t n, std::size_t per_rank,
    const std::function<void(const std::vector<std::size_t>&, std::vector<std::string>*)>& run,
    const std::function<bool(std::size_t, const std::string&)>& sink) {
  const std::size_t size = static_cast<std::size_t>(session.size());
  const std::size_t round = std::max<std::size_t>(1, per_rank) * size;
  std::size_t handed = 0;
  for (std::size_t begin = 0; begin < n; begin += round) {
    const std::size_t end = std::min(n, begin + round);
    std::vector<std::size_t> mine;
    for (std::size_t i = begin + static_cast<std::size_t>(session.rank()); i < end; i += size)
      mine.push_back(i);
    std::vector<std::string> results(mine.size());
    run(mine, &results);
    // One message per rank: the results as length-prefixed records, in the order of `mine`.
    std::string packed;
    for (const std::string& r : results) {
      const unsigned long long len = r.size();
      packed.append(reinterpret_cast<const char*>(&len), sizeof len);
      packed += r;
    }
    const std::vector<std::string> all = session.GatherToRoot(packed);
    int go_on = 1;
    if (session.root()) {
      // Unpack each rank's records; rank r's k-th record is task begin + r + k * size.
      std::vector<std::vector<std::string>> per(size);
      for (std::size_t r = 0; r < size; ++r) {
        std::size_t at = 0;
        while (at + sizeof(unsigned long long) <= all[r].size()) {
          unsigned long long len = 0;
          std::copy_n(all[r].data() + at, sizeof len, reinterpret_cast<char*>(&len));
          at += sizeof len;
          per[r].push_back(all[r].substr(at, len));
          at += len;
        }
      }
      for (std::size_t i = begin; i < end && go_on; ++i) {
        const std::size_t r = (i - begin) % size, k = (i - begin) / size;
        ++handed;
        if (!sink(i, per[r].at(k))) go_on = 0;
      }
    }
    MPI_Bcast(&go_on, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (!go_on) break;
  }
  return handed;
}

}  // namespace srmpc::mpi
