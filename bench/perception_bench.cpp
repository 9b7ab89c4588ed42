// Plane segmentation on the same 100 seeded simulated frames (issue 3, §4):
//   (a) PCL RANSAC at full resolution, (b) PCL RANSAC on every 3rd pixel in u
//   and v (1/9 of the points, this project's default), (b') PCL RANSAC on
//   every 3rd point in row-major order (1/3: the thesis's 72,363 of 217,088,
//   §3.7.1), and (c) the pixel-based organized segmenter; plus the
//   simulator's render time.
// Per-frame time, mean normal-angle and offset error of matched planes and
// plane recall (planes > 0.5 m² in view). Prints the ratios.
// Run: build/bin/perception_bench
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <map>
#include <random>

#include "support/plane_truth.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace {

using namespace wpca;

constexpr int kFrames = 100;  // 50 per world

struct Scene {
  const robot::sim::World* world;
  robot::DepthFrame frame;
  std::vector<truth::TruePlane> truths;
};

struct Data {
  std::map<std::string, robot::sim::World> worlds;
  std::vector<Scene> scenes;
  Data() {
    for (const char* name : {"lab", "atrium"}) {
      auto w = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/" + name + ".wp");
      if (!w) throw std::runtime_error(w.error().message);
      worlds.emplace(name, std::move(*w));
    }
    std::mt19937_64 rng(20161213);
    for (auto& [name, w] : worlds) {
      const robot::sim::KinectSimulator kinect(w);
      Eigen::AlignedBox2d box;
      for (const auto& p : w.outline()) box.extend(p);
      std::uniform_real_distribution<double> ux(box.min().x(), box.max().x()), uy(box.min().y(), box.max().y()), yaw(-M_PI, M_PI);
      for (int i = 0; i < kFrames / 2;) {
        const robot::sim::Pose2 pose{ux(rng), uy(rng), yaw(rng)};
        if (w.collides({pose.x_m, pose.y_m}, 0.4)) continue;
        std::vector<int> labels;
        Scene s{&w, kinect.render(pose.isometry(), 500 + static_cast<std::uint64_t>(i), 0.0, &labels), {}};
        s.truths = truth::true_planes(w, s.frame, labels);
        scenes.push_back(std::move(s));
        ++i;
      }
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

std::map<std::string, truth::Score> scores;

template <typename Segment>
void run_segmenter(benchmark::State& state, const char* key, Segment&& segment) {
  const Data& d = data();
  std::vector<perception::Cloud> clouds;
  for (const auto& s : d.scenes) clouds.push_back(perception::back_project(s.frame));
  truth::Score total;
  for (auto _ : state) {
    total = {};
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      auto planes = segment(clouds[i]);
      state.PauseTiming();
      total.add(truth::score(planes, d.scenes[i].truths));
      state.ResumeTiming();
    }
  }
  scores[key] = total;
  state.counters["recall"] = total.recall();
  state.counters["normal_err_deg"] = total.mean_angle_deg();
  state.counters["offset_err_mm"] = total.mean_offset_m() * 1000.0;
}

void BM_RansacFull(benchmark::State& state) {
  perception::RansacConfig c;
  c.subsample = 1;
  c.min_support = 800 * 9;  // the same plane size as the subsampled run
  run_segmenter(state, "ransac_full", [&](const perception::Cloud& cloud) { return perception::ransac_planes(cloud, c); });
}
void BM_RansacSubsampled(benchmark::State& state) {
  run_segmenter(state, "ransac_sub", [](const perception::Cloud& cloud) { return perception::ransac_planes(cloud); });
}
void BM_RansacThesis(benchmark::State& state) {
  const perception::RansacConfig c = perception::thesis_ransac();  // §3.7.1: 1/3
  run_segmenter(state, "ransac_thesis", [&](const perception::Cloud& cloud) { return perception::ransac_planes(cloud, c); });
}
void BM_Organized(benchmark::State& state) {
  run_segmenter(state, "organized", [](const perception::Cloud& cloud) { return perception::organized_planes(cloud); });
}
void BM_SimRender(benchmark::State& state) {
  const Data& d = data();
  const robot::sim::KinectSimulator kinect(d.worlds.at("lab"));
  std::uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kinect.render(d.scenes[seed % 50].frame.world_T_robot, seed));
    ++seed;
  }
}

BENCHMARK(BM_RansacFull)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_RansacSubsampled)->Unit(benchmark::kSecond)->Iterations(2);
BENCHMARK(BM_RansacThesis)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Organized)->Unit(benchmark::kSecond)->Iterations(5);
BENCHMARK(BM_SimRender)->Unit(benchmark::kMillisecond)->MinTime(2.0);

class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string name = r.benchmark_name().substr(0, r.benchmark_name().find('/'));
      const double seconds = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
      ms[name] = seconds * 1000.0 / (name == "BM_SimRender" ? 1.0 : static_cast<double>(kFrames));
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> ms;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  fmt::print("rendering {} seeded frames (lab and atrium, 512x424)...\n", kFrames);
  fmt::print("{} frames ready\n", data().scenes.size());
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  fmt::print("\n{:<28} {:>10} {:>8} {:>14} {:>14}\n", "method", "ms/frame", "recall", "normal err deg", "offset err mm");
  const std::pair<const char*, const char*> rows[] = {{"BM_RansacFull", "ransac_full"}, {"BM_RansacSubsampled", "ransac_sub"},
                                                      {"BM_RansacThesis", "ransac_thesis"}, {"BM_Organized", "organized"}};
  for (const auto& [bench, key] : rows) {
    if (!reporter.ms.count(bench) || !scores.count(key)) continue;
    const auto& s = scores.at(key);
    fmt::print("{:<28} {:>10.2f} {:>8.3f} {:>14.3f} {:>14.2f}\n", bench, reporter.ms.at(bench), s.recall(), s.mean_angle_deg(), s.mean_offset_m() * 1000);
  }
  auto ratio = [&](const char* a, const char* b) {
    if (reporter.ms.count(a) && reporter.ms.count(b)) fmt::print("{} / {}: {:.1f}x\n", a, b, reporter.ms.at(a) / reporter.ms.at(b));
  };
  ratio("BM_RansacFull", "BM_Organized");
  ratio("BM_RansacSubsampled", "BM_Organized");
  ratio("BM_RansacFull", "BM_RansacSubsampled");
  ratio("BM_RansacThesis", "BM_RansacSubsampled");
  if (reporter.ms.count("BM_SimRender")) fmt::print("simulator render: {:.2f} ms/frame (goal < 33 ms, the Kinect's 30 fps)\n", reporter.ms.at("BM_SimRender"));
  benchmark::Shutdown();
  return 0;
}
