// The belief store on disk (wpca::belief_db, persistence.hpp): the cost of
// one frame's commit and of load() against the store's size.
//   BM_Commit/N   one frame into a store of N beliefs: 15 updates of random
//                 stored beliefs + 5 new ones (20 upserts) + 5 removals, so
//                 the store keeps its size; WAL, synchronous=NORMAL (the
//                 default), checkpoints included as they fall
//   BM_CommitRecent/N     the same, the updates among the 500 newest beliefs
//   BM_CommitNoCheckpoint/N  the same without autocheckpoints (checkpoint() at idle times)
//   BM_CommitPowerLoss/N  the same with synchronous=FULL (one fsync per frame)
//   BM_Load/N     load() of the whole store
//   BM_Open/N     open() with verify_on_open (PRAGMA quick_check) and without
// N = 1k, 10k, 100k. Files live in a fresh folder under $TMPDIR (the
// machine's disk, not memory). Prints the ratios N=100k / N=1k.
// Run: build/bin/belief_db_bench   (CI: --benchmark_min_time=0.01 as a smoke test)
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>

#include "wpca/beliefs/persistence.hpp"

namespace {

namespace fs = std::filesystem;
using namespace wpca::beliefs;

constexpr BeliefId kFirst = 13;  // after the innate beliefs 1..12

[[noreturn]] void fail(const std::string& message) {
  fmt::print(stderr, "belief_db_bench: {}\n", message);
  std::exit(1);
}
const fs::path& folder() {
  static const fs::path dir = [] {
    std::string tmpl = (fs::temp_directory_path() / "wpca_belief_db_bench_XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) fail("cannot create a temporary folder");
    return fs::path(tmpl);
  }();
  return dir;
}

Belief plane(BeliefId id, std::uint64_t seq) {
  Belief b;
  b.id = id;
  b.name = fmt::format("plane_{}", id);
  b.set(PlaneValue{{0.0, 0.0, 1.0}, 0.25, {1.0, 2.0, 0.0}, 3.5});
  b.set_sigma(PlaneSigma{0.01, 0.002});
  b.wp = "e wr R2{normal:(0, 0, 1), offset:0.25 m}";
  b.source_robot = "bench";
  b.revision = 1;
  b.observations = 1;
  b.first_seq = b.last_seq = seq;
  return b;
}

void check(const BeliefDb::Result& r) {
  if (!r) fail(r.error().message);
}

// A store file of n beliefs (innate 1..12 as poses, then planes), made once.
struct Store {
  std::string path;
  BeliefId lo = kFirst, hi = kFirst;  // live planes are [lo, hi)
  std::uint64_t seq = 1;
};
Store& store(std::int64_t n, const std::string& tag) {
  static std::map<std::string, Store> stores;
  const std::string key = fmt::format("{}_{}", tag, n);
  auto it = stores.find(key);
  if (it != stores.end()) return it->second;
  Store s;
  s.path = (folder() / (key + ".db")).string();
  auto db = BeliefDb::open(s.path, "bench");
  if (!db) fail(db.error().message);
  std::vector<Belief> chunk;
  for (BeliefId id = 1; id < kFirst; ++id) {
    Belief b = plane(id, 0);
    b.set(PoseValue{Eigen::Isometry3d::Identity()});
    chunk.push_back(b);
  }
  const auto planes = static_cast<BeliefId>(n) - (kFirst - 1);
  while (s.hi < kFirst + planes) {
    chunk.push_back(plane(s.hi++, s.seq));
    if (chunk.size() == 10'000 || s.hi == kFirst + planes) {
      StoreState st;
      st.next_id = s.hi;
      st.has_last_seq = true;
      st.last_seq = s.seq;
      FrameRecord f;
      f.seq = s.seq++;
      f.added = static_cast<std::uint32_t>(chunk.size());
      check(db->commit(chunk, {}, st, f));
      chunk.clear();
    }
  }
  return stores.emplace(key, std::move(s)).first->second;
}

// recent > 0: the 15 updates pick among the `recent` newest beliefs (what a
// robot re-observes frame after frame) instead of the whole store.
void run_commits(benchmark::State& state, Durability durability, const std::string& tag, int autocheckpoint = 1000,
                 BeliefId recent = 0) {
  Store& s = store(state.range(0), tag);
  DbOptions options;
  options.durability = durability;
  options.verify_on_open = false;
  options.autocheckpoint_pages = autocheckpoint;
  auto db = BeliefDb::open(s.path, "bench", options);
  if (!db) fail(db.error().message);
  std::mt19937 rng(20161213);
  std::vector<Belief> up;
  std::vector<BeliefId> removed;
  for (auto _ : state) {
    state.PauseTiming();
    up.clear();
    removed.clear();
    for (int k = 0; k < 5; ++k) removed.push_back(s.lo++);
    for (int k = 0; k < 15; ++k) {
      const BeliefId from = recent > 0 && s.hi - s.lo > recent ? s.hi - recent : s.lo;
      Belief b = plane(std::uniform_int_distribution<BeliefId>(from, s.hi - 1)(rng), s.seq);
      b.revision = 2;
      up.push_back(std::move(b));
    }
    for (int k = 0; k < 5; ++k) up.push_back(plane(s.hi++, s.seq));
    StoreState st;
    st.next_id = s.hi;
    st.has_last_seq = true;
    st.last_seq = s.seq;
    FrameRecord f;
    f.seq = s.seq++;
    f.added = 5;
    f.merged = 15;
    f.removed = 5;
    f.belief_count = static_cast<std::uint32_t>(state.range(0));
    state.ResumeTiming();
    check(db->commit(up, removed, st, f));
  }
  state.counters["beliefs"] = static_cast<double>(state.range(0));
}

void BM_Commit(benchmark::State& state) { run_commits(state, Durability::Process, "normal"); }
void BM_CommitPowerLoss(benchmark::State& state) { run_commits(state, Durability::PowerLoss, "full"); }
void BM_CommitRecent(benchmark::State& state) { run_commits(state, Durability::Process, "recent", 1000, 500); }
// Autocheckpoint off: what a frame costs when checkpoint() runs at idle moments (not timed here).
void BM_CommitNoCheckpoint(benchmark::State& state) { run_commits(state, Durability::Process, "nockpt", 0); }

void BM_Load(benchmark::State& state) {
  Store& s = store(state.range(0), "normal");
  auto db = BeliefDb::open(s.path, "bench");
  if (!db) fail(db.error().message);
  std::size_t n = 0;
  for (auto _ : state) {
    auto loaded = db->load();
    if (!loaded) fail(loaded.error().message);
    n = loaded->beliefs.size();
    benchmark::DoNotOptimize(loaded->beliefs.data());
  }
  state.counters["beliefs"] = static_cast<double>(n);
  state.counters["us_per_belief"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                                                  benchmark::Counter::kInvert);
}

void BM_Open(benchmark::State& state) {
  Store& s = store(state.range(0), "normal");
  const bool verify = state.range(1) != 0;
  for (auto _ : state) {
    auto db = BeliefDb::open(s.path, "bench", DbOptions{Durability::Process, verify});
    if (!db) fail(db.error().message);
  }
  state.SetLabel(verify ? "verify_on_open" : "no verify");
}

BENCHMARK(BM_Commit)->Arg(1'000)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CommitRecent)->Arg(1'000)->Arg(100'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CommitNoCheckpoint)->Arg(1'000)->Arg(100'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CommitPowerLoss)->Arg(1'000)->Arg(100'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Load)->Arg(1'000)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Open)->Args({1'000, 1})->Args({100'000, 1})->Args({100'000, 0})->Unit(benchmark::kMillisecond);

class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      us[r.benchmark_name()] = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit) * 1e6;
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> us;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  fmt::print("belief store files in {}\n", folder().string());
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  auto row = [&](const char* what, const std::string& a, const std::string& b) {
    if (reporter.us.count(a) && reporter.us.count(b))
      fmt::print("{:<36} {:>10.1f} us {:>10.1f} us   100k/1k = {:.2f}x\n", what, reporter.us.at(a), reporter.us.at(b),
                 reporter.us.at(b) / reporter.us.at(a));
  };
  fmt::print("\n{:<36} {:>13} {:>13}\n", "", "1k beliefs", "100k beliefs");
  row("commit, 20 upserts (NORMAL)", "BM_Commit/1000", "BM_Commit/100000");
  row("commit, updates among 500 newest", "BM_CommitRecent/1000", "BM_CommitRecent/100000");
  row("commit, no autocheckpoint", "BM_CommitNoCheckpoint/1000", "BM_CommitNoCheckpoint/100000");
  row("commit, 20 upserts (FULL, fsync)", "BM_CommitPowerLoss/1000", "BM_CommitPowerLoss/100000");
  row("load()", "BM_Load/1000", "BM_Load/100000");
  row("open() with quick_check", "BM_Open/1000/1", "BM_Open/100000/1");
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all(folder(), ec);
  return 0;
}
