// Plane (and cylinder) segmentation on real 640x480 frames and on the 100
// seeded simulated frames, side by side on one core (issue 9, §4):
//   organized     this project's organized segmenter (organized_segment)
//   ransac-1in9   PCL RANSAC on every 3rd pixel in u and v (the default)
//   ransac-1in3   PCL RANSAC on every 3rd point in row-major order (§3.7.1)
//   pcl_omps      PCL's OrganizedMultiPlaneSegmentation after
//                 IntegralImageNormalEstimation (what a PCL user would pick)
// Per data set and method: ms per frame, planes per frame (all, and those of
// at least 0.5 m²), and agreement with a full-resolution RANSAC reference
// (the share of the reference's planes of at least 0.5 m² that the method
// finds within 5° and 5 cm). Prints the ratios and the goals.
// Run: build/bin/segment_bench [--quick] (one core: it pins itself to CPU 0)
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sched.h>

#include <map>
#include <random>

#include <pcl/features/integral_image_normal.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include "support/real_frames.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace {

using namespace wpca;

bool quick = false;

// ../shared/data beside the source tree, or $WPCA_SHARED_DATA (scripts/test.sh sets it for clones).
std::string data_root() {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  return env && *env ? env : WPCA_SHARED_DATA;
}

struct Set {
  std::string name;
  std::vector<perception::Cloud> clouds;
  std::vector<std::vector<wp::Plane>> reference;  // full-resolution RANSAC
};

std::vector<Set> load_sets() {
  std::vector<Set> sets;
  auto add = [&](const std::string& set, perception::Cloud cloud) {
    auto it = std::find_if(sets.begin(), sets.end(), [&](const Set& s) { return s.name == set; });
    if (it == sets.end()) {
      sets.push_back({set, {}, {}});
      it = sets.end() - 1;
    }
    it->clouds.push_back(std::move(cloud));
  };
  for (auto& f : real::all_real_frames(data_root(), quick ? 37 : 4)) add(f.set, std::move(f.cloud));
  const int sim_frames = quick ? 4 : 100;
  for (const char* name : {"lab", "atrium"}) {
    auto world = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/" + name + ".wp");
    if (!world) throw std::runtime_error(world.error().message);
    const robot::sim::KinectSimulator kinect(*world);
    std::mt19937_64 rng(20161213);
    Eigen::AlignedBox2d box;
    for (const auto& p : world->outline()) box.extend(p);
    std::uniform_real_distribution<double> ux(box.min().x(), box.max().x()), uy(box.min().y(), box.max().y()), yaw(-M_PI, M_PI);
    for (int i = 0; i < sim_frames / 2;) {
      const robot::sim::Pose2 pose{ux(rng), uy(rng), yaw(rng)};
      if (world->collides({pose.x_m, pose.y_m}, 0.4)) continue;
      add("simulated", perception::back_project(kinect.render(pose.isometry(), 500 + static_cast<std::uint64_t>(i))));
      ++i;
    }
  }
  perception::RansacConfig full;
  full.subsample = 1;
  full.min_support = 800 * 9;
  for (auto& s : sets)
    for (const auto& c : s.clouds) s.reference.push_back(perception::ransac_planes(c, full));
  return sets;
}

const std::vector<Set>& sets() {
  static const std::vector<Set> s = load_sets();
  return s;
}

std::vector<wp::Plane> omps(const perception::Cloud& cloud) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcd(new pcl::PointCloud<pcl::PointXYZ>);
  pcd->width = static_cast<std::uint32_t>(cloud.width), pcd->height = static_cast<std::uint32_t>(cloud.height);
  pcd->is_dense = false;
  pcd->points.reserve(cloud.points.size());
  for (const auto& p : cloud.points) pcd->points.emplace_back(p.x(), p.y(), p.z());
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(0.03f);
  ne.setNormalSmoothingSize(20.0f);
  ne.setInputCloud(pcd);
  ne.compute(*normals);
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(800);
  mps.setAngularThreshold(3.0 * M_PI / 180.0);
  mps.setDistanceThreshold(0.02);
  mps.setInputNormals(normals);
  mps.setInputCloud(pcd);
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers;
  mps.segment(coefficients, inliers);
  std::vector<wp::Plane> planes;
  for (const auto& in : inliers) planes.push_back(perception::fit_plane(cloud, in.indices));
  return planes;
}

using Method = std::function<std::vector<wp::Plane>(const perception::Cloud&)>;

const std::vector<std::pair<std::string, Method>>& methods() {
  static const std::vector<std::pair<std::string, Method>> m{
      {"organized", [](const perception::Cloud& c) { return perception::organized_planes(c); }},
      {"ransac-1in9", [](const perception::Cloud& c) { return perception::ransac_planes(c); }},
      {"ransac-1in3", [](const perception::Cloud& c) { return perception::ransac_planes(c, perception::thesis_ransac()); }},
      {"pcl_omps", omps},
  };
  return m;
}

struct Row {
  double ms = 0, planes = 0, large = 0, reference_large = 0, agreement = 0;
};
std::map<std::pair<std::string, std::string>, Row> rows;  // (set, method)

bool same_plane(const wp::Plane& a, const wp::Plane& b) {
  const double c = a.normal.dot(b.normal);
  const double flip = c < 0 ? -1 : 1;
  return std::abs(c) > std::cos(5 * M_PI / 180) && std::abs(a.offset_m - flip * b.offset_m) < 0.05;
}

void run(benchmark::State& state, const Set& set, const std::string& name, const Method& method) {
  std::vector<std::vector<wp::Plane>> found(set.clouds.size());
  for (auto _ : state)
    for (std::size_t i = 0; i < set.clouds.size(); ++i) found[i] = method(set.clouds[i]);
  Row row;
  std::size_t matched = 0, reference = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    row.planes += static_cast<double>(found[i].size());
    for (const auto& p : found[i]) row.large += p.area_m2 >= 0.5 ? 1 : 0;
    for (const auto& r : set.reference[i]) {
      if (r.area_m2 < 0.5) continue;
      ++reference;
      matched += std::any_of(found[i].begin(), found[i].end(), [&](const wp::Plane& p) { return same_plane(p, r); }) ? 1 : 0;
    }
  }
  const auto n = static_cast<double>(found.size());
  row.planes /= n, row.large /= n, row.reference_large = static_cast<double>(reference) / n;
  row.agreement = reference ? static_cast<double>(matched) / static_cast<double>(reference) : 1.0;
  rows[{set.name, name}] = row;
  state.counters["planes_per_frame"] = row.planes;
  state.counters["agreement"] = row.agreement;
}

class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string full = r.benchmark_name();
      const auto slash = full.find('|');
      const std::string set = full.substr(0, slash), method = full.substr(slash + 1, full.find('/', slash) - slash - 1);
      const double seconds = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
      const auto it = std::find_if(sets().begin(), sets().end(), [&](const Set& s) { return s.name == set; });
      rows[{set, method}].ms = seconds * 1000.0 / static_cast<double>(it->clouds.size());
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--quick") quick = true;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i)
    if (std::string(argv[i]) != "--quick") args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(0, &one);
  if (sched_setaffinity(0, sizeof one, &one) != 0) fmt::print("note: could not pin to CPU 0\n");
  fmt::print("loading the real frames ({}) and rendering the simulated ones; full-resolution RANSAC references...\n", data_root());
  for (const auto& s : sets()) fmt::print("  {}: {} frames\n", s.name, s.clouds.size());
  for (const auto& s : sets())
    for (const auto& [name, method] : methods())
      benchmark::RegisterBenchmark((s.name + "|" + name).c_str(), [&s, name = name, method = method](benchmark::State& st) { run(st, s, name, method); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(quick ? 1 : (name == "organized" ? 20 : 2));
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  fmt::print("\n{:<12} {:<12} {:>9} {:>8} {:>8} {:>10} {:>10}\n", "set", "method", "ms/frame", "planes", ">=0.5m2", "ref>=0.5", "agreement");
  for (const auto& s : sets())
    for (const auto& [name, method] : methods()) {
      const Row& r = rows[{s.name, name}];
      fmt::print("{:<12} {:<12} {:>9.2f} {:>8.1f} {:>8.1f} {:>10.1f} {:>10.2f}\n", s.name, name, r.ms, r.planes, r.large, r.reference_large, r.agreement);
    }
  fmt::print("\nspeed-ups of organized (goals: <= 5 ms per real VGA frame, <= 3 ms per simulated frame, >= 5x subsampled RANSAC on real frames)\n");
  for (const auto& s : sets()) {
    const double ours = rows[{s.name, "organized"}].ms;
    fmt::print("{:<12} organized {:.2f} ms: ransac-1in9 / organized {:.1f}x, ransac-1in3 / organized {:.1f}x, pcl_omps / organized {:.1f}x\n", s.name, ours,
               rows[{s.name, "ransac-1in9"}].ms / ours, rows[{s.name, "ransac-1in3"}].ms / ours, rows[{s.name, "pcl_omps"}].ms / ours);
  }
  benchmark::Shutdown();
  return 0;
}
