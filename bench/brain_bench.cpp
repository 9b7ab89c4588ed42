// brain_bench -- the BDI brain's embedded cycle in the simulator, per stage
// (render, perceive, revise, decide, act), against the Kinect's frame period
// (30 fps: 33.3 ms), in one run (issue 8).
//
//   brain_bench [--n N] [--quick] [--max-cycles C] [--log]
//   brain_bench --render [FRAMES]   the simulated Kinect alone (see render_mode)
//
// What it does: Find World Frame (examples/plans/find_world_frame.wp, the
// goals choose the plans) on a SimRig (services/embedded: the simulated
// Kinect and Create, perception, the belief store and motion in this process,
// no DDS; make_robot's embedded robot, services/robot) from N seeded start poses in the lab and N in the atrium
// (sensor::random_poses(world, N, 2026), drive seed 100 + i, as
// tests/executor/brain_e2e_test.cpp), each run to its end
// (Finish::Terminated; a run that hits --max-cycles, default 200, is left out
// of the statistics and makes the exit status 1). Every Executor::step is timed; a thin Ports wrapper
// times SimRig::run and reads SimRig's StageTimes before and after, so that
// per cycle:
//   render, perceive, revise, act  the SimRig's own stage times;
//   glue     SimRig::run minus its stages (the executor's BeliefView update
//            from the store's changes, the trajectory, copies);
//   decide   Executor::step minus SimRig::run: the executor's own time
//            (reactive check, goals, options, filter, FSM step, skills);
//   brain    perceive + revise + decide + act + glue: everything but render.
// A take-data cycle (render + perceive + revise) is the expensive one; store
// cycles (forget_non_floor, adopt_world_frame) and motion cycles are shown
// apart. The goal: the brain's time for a take-data cycle under 33.3 ms on one
// core, rendering aside; the ratio brain / 33.3 ms is printed for the mean,
// p50 and p95.
//
// One core: run it as `taskset -c 1 brain_bench`. Perception
// (services/perception, the organized segmenter by default) and the belief
// store are single-threaded (no OpenMP, no std::thread; libgomp comes in with
// PCL but no parallel region runs: the thread count printed at the end stays
// 1, so there is no OpenMP pool to size); the Kinect renderer
// splits rows over clamp(hardware_concurrency(), 1, 4) threads, which under
// taskset share the one core: rendering is aside from the goal but reported.
//
// N defaults to 10 per world; --quick or WPCA_BENCH_QUICK=1 makes it 2 (the
// ctest smoke run bench/brain_smoke).

#include <sched.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/robot/robot.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/sensor/source.hpp"

namespace {
using namespace wpca;
using Clock = std::chrono::steady_clock;

constexpr double kFramePeriodMs = 1000.0 / 30.0;  // the Kinect's 30 fps: the baseline
constexpr std::uint64_t kPoseSeed = 2026;         // as brain_e2e_test.cpp

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

enum class CycleKind { TakeData, Motion, Store, None };

// One Executor::step, in seconds.
struct Sample {
  CycleKind kind = CycleKind::None;
  std::uint64_t seq = 0;
  std::size_t planes = 0, points = 0;  // take data: what perception found (points: corners)
  double render = 0, perceive = 0, revise = 0, act = 0, glue = 0, decide = 0;
  [[nodiscard]] double brain() const { return perceive + revise + decide + act + glue; }
  [[nodiscard]] double full() const { return brain() + render; }
};

// SimRig behind a stopwatch: the time of each run() and its stages' share.
class TimedPorts final : public executor::Ports {
 public:
  explicit TimedPorts(embedded::SimRig& rig) : rig_(rig) {}

  Expected<executor::CycleResult> run(std::uint64_t seq, const executor::Command& command) override {
    const embedded::StageTimes before = rig_.times();
    const auto t0 = Clock::now();
    auto result = rig_.run(seq, command);
    const double run_s = seconds_since(t0);
    const embedded::StageTimes& after = rig_.times();
    const double render = after.render_s - before.render_s, perceive = after.perceive_s - before.perceive_s;
    const double revise = after.revise_s - before.revise_s, act = after.act_s - before.act_s;
    pending_.render += render;
    pending_.perceive += perceive;
    pending_.revise += revise;
    pending_.act += act;
    pending_.glue += run_s - (render + perceive + revise + act);
    run_s_ += run_s;
    using Kind = executor::Command::Kind;
    const CycleKind kind = command.kind == Kind::TakeData ? CycleKind::TakeData
                           : command.kind == Kind::Store  ? CycleKind::Store
                                                          : CycleKind::Motion;
    if (pending_.kind == CycleKind::None || kind == CycleKind::TakeData) pending_.kind = kind;
    pending_.seq = seq;
    if (result && result->percept) {
      pending_.planes = result->percept->planes.size();
      pending_.points = result->percept->points.size();
    }
    return result;
  }
  [[nodiscard]] const executor::BeliefView& beliefs() const override { return rig_.beliefs(); }

  // The sample of the step that just took `step_s`; starts the next one.
  Sample finish_step(double step_s) {
    Sample s = pending_;
    s.decide = step_s - run_s_;
    pending_ = {};
    run_s_ = 0;
    return s;
  }

 private:
  embedded::SimRig& rig_;
  Sample pending_;
  double run_s_ = 0;
};

struct Run {
  std::string world;
  std::size_t index = 0;
  robot::sim::Pose2 start;
  executor::Finish finish = executor::Finish::Running;
  std::string why;
  std::vector<Sample> samples;
};

Run run_one(const executor::LoadedProgram& program, const std::string& world_name, const std::string& world_path,
            const robot::sim::Pose2& start, std::size_t index, std::uint64_t max_cycles, bool log) {
  Run out;
  out.world = world_name;
  out.index = index;
  out.start = start;
  embedded::RigOptions options;
  options.world_path = world_path;
  options.start = start;
  options.seed = 100 + index;
  wpca::robot::RobotConfig config;
  config.embedded = wpca::robot::EmbeddedConfig{&program.program, options};
  auto bot = wpca::robot::make_robot(std::move(config));
  if (!bot) throw std::runtime_error(world_name + ": " + bot.error().message);
  TimedPorts ports(*(*bot)->embedded());
  executor::ExecutorOptions eo;
  eo.max_cycles = max_cycles;
  auto brain = executor::Executor::create(program.plans, ports, eo);
  if (!brain) throw std::runtime_error(brain.error().message);
  executor::CycleReport report;
  for (;;) {
    const auto t0 = Clock::now();
    const executor::Finish finish = (*brain)->step(report);
    const double step_s = seconds_since(t0);
    out.samples.push_back(ports.finish_step(step_s));
    if (log)
      std::printf("    %llu %s/%s/%s %s%s\n", static_cast<unsigned long long>(report.seq), report.goal.c_str(), report.plan.c_str(),
                  report.state.c_str(), report.action.c_str(), report.result.bumped ? " BUMP" : "");
    if (finish != executor::Finish::Running) {
      out.finish = finish;
      out.why = (*brain)->why();
      break;
    }
  }
  return out;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

// Means (ms) of the samples `keep` selects.
struct Means {
  std::size_t count = 0;
  double render = 0, perceive = 0, revise = 0, decide = 0, act = 0, glue = 0, brain = 0, full = 0;
};

template <typename Keep>
Means means(const std::vector<const Sample*>& samples, Keep keep) {
  Means m;
  for (const Sample* s : samples) {
    if (!keep(*s)) continue;
    ++m.count;
    m.render += s->render;
    m.perceive += s->perceive;
    m.revise += s->revise;
    m.decide += s->decide;
    m.act += s->act;
    m.glue += s->glue;
    m.brain += s->brain();
    m.full += s->full();
  }
  const double k = m.count == 0 ? 0.0 : 1000.0 / static_cast<double>(m.count);
  for (double* x : {&m.render, &m.perceive, &m.revise, &m.decide, &m.act, &m.glue, &m.brain, &m.full}) *x *= k;
  return m;
}

// The process's thread count (/proc/self/status): 1 when no library left a
// thread pool behind (libgomp and libtbb are linked in through PCL).
int threads_now() {
  std::FILE* status = std::fopen("/proc/self/status", "r");
  if (status == nullptr) return -1;
  char line[256];
  int threads = -1;
  while (std::fgets(line, sizeof line, status) != nullptr)
    if (std::strncmp(line, "Threads:", 8) == 0) threads = std::atoi(line + 8);
  std::fclose(status);
  return threads;
}

const char* met(double ms) { return ms < kFramePeriodMs ? "goal met" : "NOT met"; }

// --render: the simulated Kinect alone on ONE thread, ms per 512x424 frame,
// the reference (World::intersect per pixel, libm noise) beside the tiled
// renderer (the default), at the brain runs' start poses (random_poses seed
// 2026) with seed i; each frame the best of `repeats` (the machine is shared),
// and whether the two frames are the same bytes.
int render_mode(const std::string& source, std::size_t frames, int repeats) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const int cpus = sched_getaffinity(0, sizeof(allowed), &allowed) == 0 ? CPU_COUNT(&allowed) : -1;
  std::printf("brain_bench --render: the simulated Kinect, 512x424 depth + RGB + labels, ONE render thread, %zu frames per world,\n"
              "best of %d per frame; this process may run on %d CPU(s)%s\n\n",
              frames, repeats, cpus, cpus == 1 ? "" : " -- NOT pinned; run `taskset -c 0 brain_bench --render`");
  std::printf("%-8s %22s %18s %8s %16s\n", "world", "per-pixel BVH (ms)", "tiled (ms)", "ratio", "same bytes");
  for (const char* name : {"lab", "atrium"}) {
    auto world = robot::sim::World::load(source + "/examples/worlds/" + name + ".wp");
    if (!world) throw std::runtime_error(world.error().message);
    const auto poses = sensor::random_poses(*world, frames, kPoseSeed);
    robot::sim::KinectSimulator reference(*world), tiled(*world);
    reference.set_options({1, robot::sim::KinectRenderer::PerPixelRay});
    tiled.set_options({1, robot::sim::KinectRenderer::Tiled});
    double ms_reference = 0, ms_tiled = 0;
    std::size_t same = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      std::vector<int> labels_reference, labels_tiled;
      robot::DepthFrame a, b;
      double best_reference = 1e9, best_tiled = 1e9;
      for (int r = 0; r < repeats; ++r) {
        auto t0 = Clock::now();
        a = reference.render(poses[i].isometry(), i, 0.0, &labels_reference);
        best_reference = std::min(best_reference, seconds_since(t0));
        t0 = Clock::now();
        b = tiled.render(poses[i].isometry(), i, 0.0, &labels_tiled);
        best_tiled = std::min(best_tiled, seconds_since(t0));
      }
      ms_reference += best_reference * 1000.0;
      ms_tiled += best_tiled * 1000.0;
      same += std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)) == 0 && a.rgb == b.rgb &&
              labels_reference == labels_tiled;
    }
    const double k = poses.empty() ? 0.0 : 1.0 / static_cast<double>(poses.size());
    std::printf("%-8s %22.2f %18.2f %7.1fx %10zu of %zu\n", name, ms_reference * k, ms_tiled * k, ms_reference / std::max(ms_tiled, 1e-9), same,
                poses.size());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 10;
  std::uint64_t max_cycles = 200;
  bool log = false, quick = false;
  std::size_t render_frames = 0;  // --render: the Kinect alone
  const char* quick_env = std::getenv("WPCA_BENCH_QUICK");
  if (quick_env != nullptr && std::strcmp(quick_env, "0") != 0) n = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--quick") {
      n = 2;
      quick = true;
    } else if (arg == "--n" && has_value) {
      n = static_cast<std::size_t>(std::max(1, std::atoi(argv[++i])));
    } else if (arg == "--log") {
      log = true;
    } else if (arg == "--render") {
      render_frames = has_value && std::isdigit(static_cast<unsigned char>(argv[i + 1][0])) ? static_cast<std::size_t>(std::max(1, std::atoi(argv[++i]))) : 20;
    } else if (arg == "--max-cycles" && has_value) {
      max_cycles = static_cast<std::uint64_t>(std::max(1, std::atoi(argv[++i])));
    } else {
      std::fprintf(stderr, "usage: brain_bench [--n N] [--quick] [--max-cycles C] [--log] | --render [FRAMES]\n");
      return 2;
    }
  }

  if (render_frames > 0) {
    try {
      return render_mode(WPCA_SOURCE_DIR, render_frames, quick ? 1 : 3);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "brain_bench: %s\n", e.what());
      return 1;
    }
  }

  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const int cpus = sched_getaffinity(0, sizeof(allowed), &allowed) == 0 ? CPU_COUNT(&allowed) : -1;
  const unsigned hw = std::thread::hardware_concurrency();
  const unsigned render_threads = std::clamp(hw, 1u, 4u);  // robot/sim/src/kinect.cpp

  const std::string source = WPCA_SOURCE_DIR;
  try {
    auto program = executor::load_program(source + "/examples/plans/find_world_frame.wp");
    if (!program) throw std::runtime_error(program.error().message);

    std::printf("brain_bench: Find World Frame (goals choose) on SimRig, %zu seeded start poses each in the lab and the atrium\n", n);
    std::printf("(sensor::random_poses seed %llu, drive seed 100 + i), each run to its end, at most %llu cycles\n",
                static_cast<unsigned long long>(kPoseSeed), static_cast<unsigned long long>(max_cycles));
    std::printf("one core: this process may run on %d CPU(s)%s\n", cpus,
                cpus == 1 ? "" : " -- NOT pinned; for the one-core figure run `taskset -c 1 brain_bench`");
    std::printf("threads: perception and the belief store single-threaded (no OpenMP, no std::thread); the Kinect renderer\n"
                "uses %u thread(s) (clamp(hardware_concurrency() = %u, 1, 4))%s\n\n",
                render_threads, hw, cpus == 1 && render_threads > 1 ? ", sharing the one core" : "");

    // One warm-up run, not counted (first-touch allocations, caches).
    {
      const std::string lab = source + "/examples/worlds/lab.wp";
      auto loaded = robot::sim::World::load(lab);
      if (!loaded) throw std::runtime_error(loaded.error().message);
      const auto starts = sensor::random_poses(*loaded, 1, kPoseSeed);
      if (starts.empty()) throw std::runtime_error("no start pose in the lab");
      (void)run_one(*program, "lab", lab, starts[0], 0, max_cycles, false);
    }
    std::vector<Run> runs;
    for (const char* name : {"lab", "atrium"}) {
      const std::string world = name;
      const std::string world_path = source + "/examples/worlds/" + world + ".wp";
      auto loaded = robot::sim::World::load(world_path);
      if (!loaded) throw std::runtime_error(loaded.error().message);
      const auto starts = sensor::random_poses(*loaded, n, kPoseSeed);
      if (starts.size() < n) throw std::runtime_error(fmt::format("only {} start poses in {}", starts.size(), world));
      for (std::size_t i = 0; i < n; ++i) {
        runs.push_back(run_one(*program, world, world_path, starts[i], i, max_cycles, log));
        const Run& r = runs.back();
        std::size_t frames = 0;
        double brain = 0, render = 0;
        for (const Sample& s : r.samples) {
          frames += s.kind == CycleKind::TakeData;
          brain += s.brain();
          render += s.render;
        }
        std::printf("  %-6s %zu start (%5.2f, %5.2f, %4.0f deg): %-10s %3zu cycles, %2zu take-data; brain %6.1f ms, render %6.1f ms%s%s\n",
                    world.c_str(), i, r.start.x_m, r.start.y_m, r.start.yaw_rad * 180.0 / M_PI, executor::finish_name(r.finish),
                    r.samples.size(), frames, brain * 1000.0, render * 1000.0, r.why.empty() ? "" : ": ", r.why.c_str());
        std::fflush(stdout);
      }
    }

    // The statistics are over the runs that reached their end; a run that hit
    // the cycle limit (the plan looping) is listed and makes the exit status 1.
    std::vector<const Sample*> all;
    std::size_t failed = 0;
    for (const Run& r : runs) {
      if (r.finish != executor::Finish::Terminated) {
        ++failed;
        std::printf("  excluded from the statistics: %s %zu (%s after %zu cycles)\n", r.world.c_str(), r.index,
                    executor::finish_name(r.finish), r.samples.size());
        continue;
      }
      for (const Sample& s : r.samples) all.push_back(&s);
    }
    if (all.empty()) throw std::runtime_error("no run terminated");
    const auto any = [](const Sample&) { return true; };
    const auto of = [](CycleKind kind) { return [kind](const Sample& s) { return s.kind == kind; }; };
    const Means m_all = means(all, any), m_take = means(all, of(CycleKind::TakeData)), m_motion = means(all, of(CycleKind::Motion)),
                m_store = means(all, of(CycleKind::Store)), m_none = means(all, of(CycleKind::None));

    std::printf("\nmean ms per cycle (%zu runs, %zu cycles: %zu take-data, %zu motion, %zu store, %zu without an action)\n\n", runs.size() - failed, m_all.count,
                m_take.count, m_motion.count, m_store.count, m_none.count);
    std::printf("| stage | every cycle | take-data cycle | motion cycle | store cycle |\n");
    std::printf("|---|---|---|---|---|\n");
    const auto row = [&](const char* name, double Means::*field) {
      std::printf("| %s | %.3f | %.3f | %.3f | %.3f |\n", name, m_all.*field, m_take.*field, m_motion.*field, m_store.*field);
    };
    row("render (simulated Kinect; aside)", &Means::render);
    row("perceive", &Means::perceive);
    row("revise (belief store)", &Means::revise);
    row("decide (executor's own time)", &Means::decide);
    row("act (motion)", &Means::act);
    row("glue (view update, copies)", &Means::glue);
    row("**brain** (all but render)", &Means::brain);
    row("full cycle with render", &Means::full);

    std::printf("\nbrain time per take-data cycle (perceive + revise + decide + glue, rendering aside) against the Kinect's %.1f ms:\n\n",
                kFramePeriodMs);
    std::printf("| world | take-data cycles | mean (ms) | p50 (ms) | p95 (ms) | max (ms) | p95 / %.1f ms | goal (p95) |\n", kFramePeriodMs);
    std::printf("|---|---|---|---|---|---|---|---|\n");
    double p95_all = 0;
    for (const char* name : {"lab", "atrium", "both"}) {
      const std::string world = name;
      std::vector<double> ms;
      for (const Run& r : runs)
        if ((world == "both" || r.world == world) && r.finish == executor::Finish::Terminated)
          for (const Sample& s : r.samples)
            if (s.kind == CycleKind::TakeData) ms.push_back(s.brain() * 1000.0);
      if (ms.empty()) continue;
      double mean = 0;
      for (double x : ms) mean += x;
      mean /= static_cast<double>(ms.size());
      const double p50 = percentile(ms, 0.50), p95 = percentile(ms, 0.95), max = *std::max_element(ms.begin(), ms.end());
      if (world == "both") p95_all = p95;
      std::printf("| %s | %zu | %.2f | %.2f | %.2f | %.2f | %.3f | %s |\n", world.c_str(), ms.size(), mean, p50, p95, max,
                  p95 / kFramePeriodMs, met(p95));
    }

    // The slowest take-data cycles: where the tail comes from.
    struct Slow {
      const Run* run;
      const Sample* sample;
    };
    std::vector<Slow> slow;
    for (const Run& r : runs)
      if (r.finish == executor::Finish::Terminated)
        for (const Sample& s : r.samples)
          if (s.kind == CycleKind::TakeData) slow.push_back({&r, &s});
    std::sort(slow.begin(), slow.end(), [](const Slow& a, const Slow& b) { return a.sample->brain() > b.sample->brain(); });
    std::printf("\nslowest take-data cycles (brain ms = perceive + revise + decide + glue):\n");
    for (std::size_t i = 0; i < std::min<std::size_t>(5, slow.size()); ++i)
      std::printf("  %s %zu cycle %llu: %.1f ms (perceive %.1f, revise %.2f; %zu planes, %zu points)\n", slow[i].run->world.c_str(),
                  slow[i].run->index, static_cast<unsigned long long>(slow[i].sample->seq), slow[i].sample->brain() * 1000.0,
                  slow[i].sample->perceive * 1000.0, slow[i].sample->revise * 1000.0, slow[i].sample->planes, slow[i].sample->points);

    double brain_s = 0, full_s = 0;
    for (const Sample* s : all) {
      brain_s += s->brain();
      full_s += s->full();
    }
    std::printf("\ncycles per second of the brain: %.0f over all cycles (%zu cycles in %.3f s of brain time), %.1f take-data cycles/s\n",
                static_cast<double>(all.size()) / brain_s, all.size(), brain_s, 1000.0 / m_take.brain);
    std::printf("with rendering: %.0f cycles/s over all cycles, %.1f take-data cycles/s (render %.2f ms per frame)\n",
                static_cast<double>(all.size()) / full_s, 1000.0 / m_take.full, m_take.render);
    std::printf("ratio brain / %.1f ms per take-data cycle: mean %.3f (%s), p95 %.3f (%s); with render: mean %.3f (%s)\n", kFramePeriodMs,
                m_take.brain / kFramePeriodMs, met(m_take.brain), p95_all / kFramePeriodMs, met(p95_all), m_take.full / kFramePeriodMs,
                met(m_take.full));
    std::printf("(result for %s; threads in this process now: %d)\n",
                cpus == 1 ? "one core" : "an unpinned process: run `taskset -c 1 brain_bench` for one core", threads_now());

    std::fflush(stdout);
    if (failed > 0) {
      std::fprintf(stderr, "brain_bench: %zu of %zu runs did not terminate\n", failed, runs.size());
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "brain_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
