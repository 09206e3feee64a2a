// The search spread over several processes through RunControl::exchange (IslandExchange), here
// with "ranks" that are threads of one process exchanging through memory, so that the sync
// mode's determinism is checked in every build (the MPI implementation is tested through
// mpirun in tests/mpi/). Also: the byte form of island updates, and run fingerprints.
#include <barrier>
#include <bit>
#include <cmath>
#include <limits>
#include <thread>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

Dataset Data(double shift = 0) {
  std::vector<double> x0, x1, y;
  for (int i = 0; i < 150; ++i) {
    x0.push_back(std::sin(0.37 * i + shift) * 2);
    x1.push_back(std::cos(0.11 * i));
    y.push_back(2.5 * x0.back() * x0.back() - x1.back() + 0.7);
  }
  return MakeDataset({x0, x1}, y);
}

SearchOptions Opts() {
  SearchOptions o;
  o.populations = 5;
  o.population_size = 20;
  o.ncycles_per_iteration = 30;
  o.niterations = 4;
  o.maxsize = 15;
  o.seed = 4;
  return o;
}

// Every member of every island as bits, so that equality is bit equality.
bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void ExpectSameMember(const Member& a, const Member& b) {
  EXPECT_EQ(a.expr.nodes, b.expr.nodes);
  ASSERT_EQ(a.expr.constants.size(), b.expr.constants.size());
  for (std::size_t i = 0; i < a.expr.constants.size(); ++i)
    EXPECT_TRUE(SameBits(a.expr.constants[i], b.expr.constants[i]));
  EXPECT_TRUE(SameBits(a.loss, b.loss));
  EXPECT_TRUE(SameBits(a.cost, b.cost));
  EXPECT_EQ(a.complexity, b.complexity);
  EXPECT_EQ(a.birth, b.birth);
  ASSERT_EQ(a.parts.subs.size(), b.parts.subs.size());
  for (std::size_t i = 0; i < a.parts.subs.size(); ++i)
    EXPECT_EQ(a.parts.subs[i].nodes, b.parts.subs[i].nodes);
  ASSERT_EQ(a.parts.params.size(), b.parts.params.size());
  for (std::size_t i = 0; i < a.parts.params.size(); ++i)
    EXPECT_TRUE(SameBits(a.parts.params[i], b.parts.params[i]));
}

TEST(SrIslandExchange, UpdatesSurviveTheirByteFormBitForBit) {
  const std::vector<std::string> names = {"x0", "x1"};
  Member odd;
  odd.expr = ParseInfix("x0 * 0.5 + x1", names);
  odd.expr.constants[0] = -0.0;
  odd.loss = std::numeric_limits<double>::quiet_NaN();
  odd.cost = std::numeric_limits<double>::infinity();
  odd.complexity = 5;
  odd.birth = 123456789012LL;
  Member templated;
  templated.expr = ParseInfix("x0 - 1.25", names);
  templated.parts.subs = {ParseInfix("x0", names)};
  templated.parts.params = {std::nextafter(1.0, 2.0), -std::numeric_limits<double>::infinity()};
  templated.loss = 1e-300;
  templated.complexity = 3;
  std::vector<IslandUpdate> updates(3);
  updates[1].island.members = {odd, templated};
  updates[1].island.rng.Seed(42, 7);
  updates[1].island.next_birth = 99;
  updates[1].evaluations = 1234;
  updates[1].best_seen = {templated};
  const std::string bytes = EncodeIslandUpdates(updates, {1});

  std::vector<IslandUpdate> got(3);
  got[0].evaluations = 5;  // entries the bytes do not name are left alone
  EXPECT_EQ(DecodeIslandUpdates(bytes, 2, &got), std::vector<int>{1});
  EXPECT_EQ(got[0].evaluations, 5);
  EXPECT_TRUE(got[2].island.members.empty());
  const IslandUpdate& u = got[1];
  EXPECT_EQ(u.island.rng.state(), updates[1].island.rng.state());
  EXPECT_EQ(u.island.next_birth, 99);
  EXPECT_EQ(u.evaluations, 1234);
  ASSERT_EQ(u.island.members.size(), 2u);
  ExpectSameMember(u.island.members[0], odd);
  ExpectSameMember(u.island.members[1], templated);
  ASSERT_EQ(u.best_seen.size(), 1u);
  ExpectSameMember(u.best_seen[0], templated);
}

TEST(SrIslandExchange, BadBytesAreAnError) {
  std::vector<IslandUpdate> got(2);
  EXPECT_THROW(DecodeIslandUpdates("not an update", 2, &got), srmpc::Error);
  std::vector<IslandUpdate> updates(4);
  updates[3].island.members.push_back(Member{ParseInfix("x1", {"x0", "x1"}), {}, 0, 0, 1, 0});
  const std::string bytes = EncodeIslandUpdates(updates, {3});
  EXPECT_THROW(DecodeIslandUpdates(bytes, 2, &got), srmpc::Error);  // island 3 of 2
  std::vector<IslandUpdate> four(4);
  EXPECT_THROW(DecodeIslandUpdates(bytes, 1, &four), srmpc::Error);  // feature 1 of 1
  for (std::size_t cut : {std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    EXPECT_THROW(DecodeIslandUpdates(bytes.substr(0, cut), 2, &four), srmpc::Error)
        << cut;  // truncated
  }
  EXPECT_THROW(DecodeIslandUpdates(bytes + "x", 2, &four), srmpc::Error);  // trailing bytes
}

// `size` ranks as threads in sync mode: the updates go through a shared table and a barrier.
class ThreadExchange : public IslandExchange {
 public:
  struct Shared {
    explicit Shared(int n) : size(n), barrier(n), bytes(n), flags(n) {}
    int size;
    std::barrier<> barrier;
    std::vector<std::string> bytes;
    std::vector<unsigned> flags;
  };
  ThreadExchange(Shared* s, int rank) : s_(s), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return s_->size; }
  bool synchronous() const override { return true; }
  void Finish(std::vector<IslandUpdate>*, std::vector<char>*) override {
    ADD_FAILURE() << "sync runs need no Finish";
  }
  void Exchange(std::vector<IslandUpdate>* updates, std::vector<char>* fresh) override {
    std::vector<int> owned;
    for (int p = rank_; p < static_cast<int>(updates->size()); p += s_->size) owned.push_back(p);
    fresh->assign(updates->size(), 1);
    s_->bytes[rank_] = EncodeIslandUpdates(*updates, owned);
    s_->barrier.arrive_and_wait();
    for (int r = 0; r < s_->size; ++r) {
      if (r != rank_) DecodeIslandUpdates(s_->bytes[r], 2, updates);
    }
    s_->barrier.arrive_and_wait();  // nobody overwrites bytes still being read
  }
  unsigned AnyOf(unsigned flags) override {
    s_->flags[rank_] = flags;
    s_->barrier.arrive_and_wait();
    unsigned out = 0;
    for (unsigned f : s_->flags) out |= f;
    s_->barrier.arrive_and_wait();
    ++calls;
    return out;
  }
  int calls = 0;

 private:
  Shared* s_;
  int rank_;
};

std::vector<SearchResult> RunOnRanks(int size, const Dataset& d, const SearchOptions& o) {
  ThreadExchange::Shared shared(size);
  std::vector<SearchResult> results(size);
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r) {
    threads.emplace_back([&, r] {
      ThreadExchange ex(&shared, r);
      RunControl control;
      control.threads = 1;
      control.exchange = &ex;
      results[r] = RunSearch(d, o, control);
    });
  }
  for (auto& t : threads) t.join();
  return results;
}

void ExpectSameFront(const std::vector<Member>& a, const std::vector<Member>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ExpectSameMember(a[i], b[i]);
}

TEST(SrIslandExchange, SyncRanksGiveTheOneProcessResult) {
  const Dataset d = Data();
  for (SearchOptions o : {Opts(), [] {
                            SearchOptions t = Opts();
                            t.batching = true;
                            t.batch_size = 40;
                            t.guesses = nlohmann::json::array({"x0 * x0"});
                            return t;
                          }()}) {
    RunControl one;
    one.threads = 2;
    const SearchResult ref = RunSearch(d, o, one);
    ASSERT_FALSE(ref.front.empty());
    for (int size : {2, 3}) {  // 3 ranks for 5 islands: uneven shares
      const std::vector<SearchResult> ranks = RunOnRanks(size, d, o);
      // Rank 0's front is refitted and pruned as the one process's (the others skip that).
      ExpectSameFront(ranks[0].front, ref.front);
      EXPECT_EQ(ranks[0].summary.evaluations, ref.summary.evaluations);
      for (const SearchResult& r : ranks) {
        ExpectSameFront(r.state.hall_of_fame.ParetoFront(), ref.state.hall_of_fame.ParetoFront());
        EXPECT_EQ(r.summary.iterations, ref.summary.iterations);
        ASSERT_EQ(r.state.islands.size(), ref.state.islands.size());
        for (std::size_t p = 0; p < ref.state.islands.size(); ++p) {
          EXPECT_EQ(r.state.islands[p].rng.state(), ref.state.islands[p].rng.state())
              << "island " << p;
        }
      }
    }
  }
}

TEST(SrIslandExchange, AStopOnOneRankStopsAllAtTheSamePoint) {
  const Dataset d = Data();
  SearchOptions o = Opts();
  o.niterations = 1000000;
  ThreadExchange::Shared shared(2);
  std::atomic<bool> stop{false};
  std::vector<SearchResult> results(2);
  std::vector<std::thread> threads;
  for (int r = 0; r < 2; ++r) {
    threads.emplace_back([&, r] {
      ThreadExchange ex(&shared, r);
      RunControl control;
      control.threads = 1;
      control.exchange = &ex;
      if (r == 1) control.stop = &stop;  // only rank 1 is told to stop
      results[r] = RunSearch(d, o, control);
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop = true;
  for (auto& t : threads) t.join();
  for (const SearchResult& r : results) EXPECT_EQ(r.summary.status, SearchStatus::kInterrupted);
  EXPECT_EQ(results[0].summary.iterations, results[1].summary.iterations);
  ExpectSameFront(results[0].state.hall_of_fame.ParetoFront(),
                  results[1].state.hall_of_fame.ParetoFront());
}

TEST(SrRunFingerprint, DataHashSeesOneUlpAndNames) {
  const Dataset a = Data();
  Dataset b = a;
  EXPECT_EQ(DataFingerprint(a), DataFingerprint(b));
  b.y[17] = std::nextafter(b.y[17], 1e9);
  EXPECT_NE(DataFingerprint(a), DataFingerprint(b));
  Dataset c = a;
  c.feature_names[1] = "z";
  EXPECT_NE(DataFingerprint(a), DataFingerprint(c));
}

TEST(SrRunFingerprint, StopCriteriaAreNotPartOfTheOptionsHash) {
  const SearchOptions o = Opts();
  SearchOptions more = o;
  more.niterations = 50;
  more.timeout_in_seconds = 10;
  more.max_evals = 1000;
  more.early_stop_condition = 1e-9;
  EXPECT_EQ(OptionsFingerprint(o), OptionsFingerprint(more));
  SearchOptions warm = o, warm_more = o;
  warm.warmup_maxsize_by = 0.5;
  warm_more.warmup_maxsize_by = 0.5;
  warm_more.niterations = 50;  // with the warm-up, niterations sets how fast maxsize grows
  EXPECT_NE(OptionsFingerprint(warm), OptionsFingerprint(warm_more));
  SearchOptions other = o;
  other.topn = 3;
  EXPECT_NE(OptionsFingerprint(o), OptionsFingerprint(other));
}

TEST(SrRunFingerprint, ResumeWithOtherDataOrOptionsThrowsNamingIt) {
  const Dataset d = Data();
  SearchOptions o = Opts();
  const SearchResult first = RunSearch(d, o);
  ASSERT_TRUE(first.state.run.has_value());
  RunControl control;
  control.resume = &first.state;
  try {
    RunSearch(Data(0.5), o, control);
    FAIL() << "resume with other data was accepted";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("training data differs"), std::string::npos) << e.what();
  }
  SearchOptions other = o;
  other.crossover_probability = 0.5;
  try {
    RunSearch(d, other, control);
    FAIL() << "resume with other options was accepted";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("crossover_probability (checkpoint 0.0259, now 0.5)"),
              std::string::npos)
        << e.what();
  }
  o.niterations = 6;
  EXPECT_EQ(RunSearch(d, o, control).summary.iterations, 6);
}

}  // namespace
}  // namespace srmpc::sr
