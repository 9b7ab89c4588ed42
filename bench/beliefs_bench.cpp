// The belief store at scale (wpca::beliefs): a corner query and one
// revision step against stores of ~1k, 10k and 100k beliefs.
//
// The stores grow the way a robot's does: by mapping more space at the same
// density. A synthetic one-storey building, a grid of 5 x 4 m rooms (2.5 m
// high, 0.2 m walls, so the walls of a row or column of rooms are coplanar
// and the floor is one plane, as in a real building), each with two boxes
// (one axis-aligned, one at a yaw of its own). Every room is seen in two
// frames (from its north end looking south and from its south end looking
// north); a frame holds what the Kinect would see (the floor, three walls,
// each box's top and the sides facing the robot: ~10 planes) with a little
// noise, and the lines and points perception derives from them
// (primitives.cpp: every non-parallel pair, every well-conditioned triple:
// ~20-30 of each). Rooms are added in square shells around the first, so
// the mapped area stays square. The stores are filled by revise() itself, so
// they are exactly what a run reaches (indexes, combined WPs, ids).
//
//   BM_CornerQuery/N         `e wr [R x R] wr Z3`, at most 4096 matches (the node's reply bound)
//   BM_ConcaveCornerQuery/N  `... where kind == concave`
//   BM_ReviseKnownRoom/N     one frame re-observing a room in the middle of the building (merges)
//   BM_ReviseNewRoom/N       one frame in a room next to the building, never seen (adds)
// Each revise iteration starts from a fresh copy of the store (made while
// the timer is paused), so every frame meets the same store.
// N = 1k, 10k, 100k (the store's size, approximately: whole frames).
// Prints a table at the end: per case the time at each size and 100k/1k.
// Run: build/bin/beliefs_bench   (CI: --benchmark_min_time=0.01 as a smoke test)
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/beliefs/store.hpp"

namespace {

using namespace wpca;
using namespace wpca::beliefs;

[[noreturn]] void fail(const std::string& message) {
  fmt::print(stderr, "beliefs_bench: {}\n", message);
  std::exit(1);
}

constexpr double kRoomX = 5.0, kRoomY = 4.0, kRoomZ = 2.5, kWall = 0.2;
constexpr double kDeg = M_PI / 180.0;

// A plane of the building (world frame): normal facing into the free space.
struct WorldPlane {
  Eigen::Vector3d normal;
  double offset_m;
  Eigen::Vector3d centroid;
  double area_m2;
};

struct Box {
  Eigen::Vector2d at;  // footprint centre
  Eigen::Vector3d size;
  double yaw_rad;
};

struct Room {
  int i = 0, j = 0;
  [[nodiscard]] Eigen::Vector3d origin() const { return {i * (kRoomX + kWall), j * (kRoomY + kWall), 0.0}; }
  [[nodiscard]] std::array<Box, 2> boxes() const {
    std::mt19937 rng(static_cast<unsigned>(7919 * (i + 1000) + 104729 * (j + 1000)));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Eigen::Vector3d o = origin();
    // Away from the walls and from each other: one in the west half, one in the east half.
    Box a{{o.x() + 1.0 + 1.0 * u(rng), o.y() + 1.2 + 1.6 * u(rng)}, {0.6, 0.5, 0.4}, 0.0};
    Box b{{o.x() + 3.2 + 0.8 * u(rng), o.y() + 1.2 + 1.6 * u(rng)}, {0.8, 0.4, 0.7}, (10.0 + 60.0 * u(rng)) * kDeg};
    return {a, b};
  }
};

WorldPlane plane_through(const Eigen::Vector3d& n, const Eigen::Vector3d& c, double area) { return {n, n.dot(c), c, area}; }

// What a robot at `eye` (looking at the room's far end) sees of the room:
// floor, the side walls and the far wall, each box's top and the sides
// facing it. The floor comes first (index 0).
std::vector<WorldPlane> visible(const Room& r, const Eigen::Vector3d& eye, bool looking_north) {
  const Eigen::Vector3d o = r.origin();
  const double cx = o.x() + kRoomX / 2, cy = o.y() + kRoomY / 2, h = kRoomZ / 2;
  std::vector<WorldPlane> out;
  out.push_back(plane_through({0, 0, 1}, {cx, cy, 0}, kRoomX * kRoomY));
  out.push_back(plane_through({1, 0, 0}, {o.x(), cy, h}, kRoomY * kRoomZ));
  out.push_back(plane_through({-1, 0, 0}, {o.x() + kRoomX, cy, h}, kRoomY * kRoomZ));
  if (looking_north) out.push_back(plane_through({0, -1, 0}, {cx, o.y() + kRoomY, h}, kRoomX * kRoomZ));
  else out.push_back(plane_through({0, 1, 0}, {cx, o.y(), h}, kRoomX * kRoomZ));
  for (const Box& b : r.boxes()) {
    const Eigen::Vector3d c(b.at.x(), b.at.y(), b.size.z() / 2);
    out.push_back(plane_through({0, 0, 1}, {b.at.x(), b.at.y(), b.size.z()}, b.size.x() * b.size.y()));
    const Eigen::Vector3d ex(std::cos(b.yaw_rad), std::sin(b.yaw_rad), 0), ey(-std::sin(b.yaw_rad), std::cos(b.yaw_rad), 0);
    for (int s : {-1, 1}) {
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::Vector3d n = s * (axis == 0 ? ex : ey);
        const double half = (axis == 0 ? b.size.x() : b.size.y()) / 2, width = axis == 0 ? b.size.y() : b.size.x();
        const Eigen::Vector3d face = c + half * n;
        if (n.dot(eye - face) <= 0) continue;  // facing away
        out.push_back(plane_through(n, face, width * b.size.z()));
      }
    }
  }
  return out;
}

Eigen::Isometry3d pose(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

// One frame of room r: planes seen from the robot's pose with noise (~0.5°,
// ~1 cm), then lines and points as perception derives them (primitives.cpp).
Observation frame(const Room& r, bool looking_north, std::uint64_t seq, bool with_world_frame) {
  const Eigen::Vector3d o = r.origin();
  const double y = looking_north ? o.y() + 0.6 : o.y() + kRoomY - 0.6;
  const Eigen::Isometry3d world_T_robot = pose(o.x() + kRoomX / 2, y, looking_north ? M_PI / 2 : -M_PI / 2);
  const Eigen::Vector3d eye = world_T_robot * Eigen::Vector3d(0, 0, 1.0);
  const Eigen::Isometry3d robot_T_world = world_T_robot.inverse();
  std::mt19937 rng(static_cast<unsigned>(seq * 2654435761u + 17));
  std::normal_distribution<double> noise(0.0, 1.0);

  Observation ob;
  ob.robot_id = "bench";
  ob.seq = seq;
  ob.has_odometry = true;
  ob.odom_T_robot = world_T_robot;  // ground-truth odometry
  auto& w = ob.wps;
  for (const WorldPlane& wp : visible(r, eye, looking_north)) {
    wp::Plane p;
    const Eigen::Vector3d n =
        (wp.normal + 0.5 * kDeg * Eigen::Vector3d(noise(rng), noise(rng), noise(rng))).normalized();
    static_cast<geom::Plane&>(p) = geom::Plane{n, n.dot(wp.centroid) + 0.01 * noise(rng)}.transformed(robot_T_world);
    p.centroid = robot_T_world * wp.centroid;
    p.area_m2 = wp.area_m2;
    p.rms_m = 0.01;
    p.support = 1000;
    w.planes.push_back(p);
  }
  w.floor = 0;
  const auto& planes = w.planes;
  constexpr double parallel_dot = 0.95;  // PerceptionConfig::parallel_dot
  for (std::size_t i = 0; i < planes.size(); ++i)
    for (std::size_t j = i + 1; j < planes.size(); ++j) {
      const Eigen::Vector3d &a = planes[i].normal, &b = planes[j].normal;
      if (std::abs(a.dot(b)) > parallel_dot) continue;
      const Eigen::Vector3d dir = a.cross(b).normalized();
      Eigen::Matrix3d m;
      m << a.transpose(), b.transpose(), dir.transpose();
      const Eigen::Vector3d rhs(planes[i].offset_m, planes[j].offset_m, dir.dot((planes[i].centroid + planes[j].centroid) / 2));
      w.lines.push_back({{m.colPivHouseholderQr().solve(rhs), dir}, static_cast<int>(i), static_cast<int>(j), std::hypot(planes[i].rms_m, planes[j].rms_m)});
      for (std::size_t k = j + 1; k < planes.size(); ++k) {
        const Eigen::Vector3d& c = planes[k].normal;
        if (std::abs(a.dot(c)) > parallel_dot || std::abs(b.dot(c)) > parallel_dot) continue;
        Eigen::Matrix3d abc;
        abc << a.transpose(), b.transpose(), c.transpose();
        if (std::abs(abc.determinant()) < 0.2) continue;
        const Eigen::Vector3d x = abc.colPivHouseholderQr().solve(Eigen::Vector3d(planes[i].offset_m, planes[j].offset_m, planes[k].offset_m));
        w.points.push_back({x, static_cast<int>(i), static_cast<int>(j), static_cast<int>(k), std::sqrt(3.0) * 0.01, geom::CornerKind::Unknown});
      }
    }
  if (with_world_frame) {
    // The first room's (0, 0) corner: floor, west wall, south wall (looking south).
    wp::WorldFrame f;
    f.robot_T_world = robot_T_world;
    f.planes = {0, 1, 3};
    f.uncertainty = {0.01, 0.01, 0.01};
    w.world_frame = f;
  }
  return ob;
}

// Rooms in square shells around (0, 0): shell k holds the rooms with max(i, j) = k.
Room room_at(std::size_t index) {
  int k = 0;
  while (static_cast<std::size_t>((k + 1) * (k + 1)) <= index) ++k;
  const int at = static_cast<int>(index) - k * k;  // 0 .. 2k
  return at <= k ? Room{k, at} : Room{at - k - 1, k};
}

struct Building {
  BeliefStore store{"bench"};
  std::size_t rooms = 0;  // rooms 0 .. rooms-1 are mapped
  std::uint64_t seq = 0;
  double build_s = 0;
};

const std::vector<std::int64_t> kSizes{1'000, 10'000, 100'000};

// The stores, built once: one building grown room by room, copied as it passes each size.
const std::map<std::int64_t, Building>& buildings() {
  static const std::map<std::int64_t, Building> all = [] {
    std::map<std::int64_t, Building> out;
    Building b;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::int64_t n : kSizes) {
      while (static_cast<std::int64_t>(b.store.size()) < n) {
        const Room r = room_at(b.rooms);
        for (bool north : {false, true}) {
          auto rep = b.store.revise(frame(r, north, ++b.seq, b.rooms == 0 && !north));
          if (!rep) fail(rep.error().message);
        }
        ++b.rooms;
      }
      b.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.emplace(n, b);
    }
    return out;
  }();
  return all;
}

const Building& building(benchmark::State& state) { return buildings().at(state.range(0)); }

void describe(benchmark::State& state, const Building& b) {
  state.counters["beliefs"] = static_cast<double>(b.store.size());
  state.counters["rooms"] = static_cast<double>(b.rooms);
}

void run_query(benchmark::State& state, const char* text) {
  const Building& b = building(state);
  std::size_t total = 0, returned = 0;
  for (auto _ : state) {
    auto q = b.store.query(text, 4096);
    if (!q) fail(q.error().message);
    total = q->total_matches;
    returned = q->matches.size();
    benchmark::DoNotOptimize(q->matches.data());
  }
  describe(state, b);
  state.counters["matches"] = static_cast<double>(total);
  state.counters["returned"] = static_cast<double>(returned);
}

void BM_CornerQuery(benchmark::State& state) { run_query(state, "e wr [R x R] wr Z3"); }
void BM_ConcaveCornerQuery(benchmark::State& state) { run_query(state, "e wr [R x R] wr Z3 where kind == concave"); }

// One frame on a fresh copy of the store each iteration (copied untimed).
void run_revise(benchmark::State& state, bool known_room) {
  const Building& b = building(state);
  // Known: a room in the middle of the mapped area. New: the next room of the shell order.
  const std::size_t side = static_cast<std::size_t>(std::sqrt(static_cast<double>(b.rooms)));
  const Room r = known_room ? Room{static_cast<int>(side / 2), static_cast<int>(side / 2)} : room_at(b.rooms);
  std::uint64_t seq = b.seq;
  BeliefStore work = b.store;
  FrameReport last;
  for (auto _ : state) {
    state.PauseTiming();
    work = b.store;
    // Known: the room's looking-south view again, with noise of its own (the seq).
    const Observation o = frame(r, !known_room, ++seq, false);
    state.ResumeTiming();
    auto rep = work.revise(o);
    if (!rep) fail(rep.error().message);
    last = std::move(*rep);
  }
  describe(state, b);
  state.counters["wps_in"] = static_cast<double>(last.wps_in);
  state.counters["added"] = static_cast<double>(last.added);
  state.counters["merged"] = static_cast<double>(last.merged);
  state.counters["updated"] = static_cast<double>(last.updated);
  state.counters["removed"] = static_cast<double>(last.removed);
}

void BM_ReviseKnownRoom(benchmark::State& state) { run_revise(state, true); }
void BM_ReviseNewRoom(benchmark::State& state) { run_revise(state, false); }

void sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t n : kSizes) b->Arg(n);
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_CornerQuery)->Apply(sizes);
BENCHMARK(BM_ConcaveCornerQuery)->Apply(sizes);
BENCHMARK(BM_ReviseKnownRoom)->Apply(sizes);
BENCHMARK(BM_ReviseNewRoom)->Apply(sizes);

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
  // --dump_stores=PREFIX: write each grown store's describe() to PREFIX<N>.txt
  // (a change to the store must leave these files unchanged).
  std::string dump;
  for (int i = 1; i < argc; ++i)
    if (std::string_view a = argv[i]; a.starts_with("--dump_stores=")) {
      dump = std::string(a.substr(14));
      for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
      --argc;
      break;
    }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  (void)buildings();  // grown before any timing
  if (!dump.empty())
    for (const auto& [n, b] : buildings()) {
      const std::string path = fmt::format("{}{}.txt", dump, n);
      std::FILE* f = std::fopen(path.c_str(), "w");
      if (!f) fail("cannot write " + path);
      fmt::print(f, "{}", b.store.describe());
      std::fclose(f);
    }
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  fmt::print("\nthe building (grown by revise(), two frames per room):\n");
  for (const auto& [n, b] : buildings()) {
    std::size_t planes = b.store.ids_of(BeliefType::Plane).size(), lines = b.store.ids_of(BeliefType::Line).size(),
                points = b.store.ids_of(BeliefType::Point).size(), pairs = b.store.ids_of(BeliefType::PlanePair).size(),
                corners = b.store.ids_of(BeliefType::Corner).size(), cubes = b.store.ids_of(BeliefType::Cube).size();
    fmt::print("  {:>7} beliefs: {:>4} rooms ({:.0f} m2), {} planes, {} lines, {} points, {} pairs, {} corners, {} cubes (built in {:.1f} s so far)\n",
               b.store.size(), b.rooms, static_cast<double>(b.rooms) * kRoomX * kRoomY, planes, lines, points, pairs, corners, cubes,
               b.build_s);
  }
  auto row = [&](const char* what, const std::string& name) {
    std::vector<double> t;
    for (std::int64_t n : kSizes) {
      auto it = reporter.us.find(fmt::format("{}/{}", name, n));
      if (it == reporter.us.end()) return;
      t.push_back(it->second);
    }
    fmt::print("{:<34} {:>10.1f} us {:>10.1f} us {:>10.1f} us   100k/1k = {:.2f}x\n", what, t[0], t[1], t[2], t[2] / t[0]);
  };
  fmt::print("\n{:<34} {:>13} {:>13} {:>13}\n", "", "1k beliefs", "10k beliefs", "100k beliefs");
  row("corner query (<= 4096)", "BM_CornerQuery");
  row("concave corner query (<= 4096)", "BM_ConcaveCornerQuery");
  row("revise, a known room (merges)", "BM_ReviseKnownRoom");
  row("revise, a new room (adds)", "BM_ReviseNewRoom");
  benchmark::Shutdown();
  return 0;
}
