// map_bench: localization at the stops of the floor-mapping run, Sprunk's
// protocol as the thesis used it (§5.1-5.2, Tables 5.1-5.4; issue 23 §3).
//
// Runs `wpca run examples/plans/map_floor.wp` (found beside this program)
// over worlds x segmenters x seeds, reads each run's localization.json (the
// pose belief and its covariance per cycle beside the truth in the true
// world frame, the stops marked: apps/wpca/commands/run.cpp is_stop()) and
// prints per world and segmenter the location and angular errors at the
// stops in the form of Tables 5.1-5.4 beside the thesis's WPCA columns and
// its peers, the ATE (no alignment) and the RPE over 1 m of travel as
// evo_ape / evo_rpe print them, a line per run (coverage, loop closed,
// cycles), and the goal: mean location error <= 0.03 m and mean
// angular error <= 0.5 deg. Per run it leaves the TUM trajectories in the
// world frame and PNG plots in --out. See bench/README.md.
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "map_metrics.hpp"

namespace fs = std::filesystem;
using wpca::bench::Stats;
using wpca::bench::Trajectory;

namespace {

// --- the thesis's figures (real robot and the peers), Tables 5.1-5.4 -------------

// Rows: mean, median, min, max; NaN where the thesis prints "-" (not reported).
constexpr double kNa = std::numeric_limits<double>::quiet_NaN();
struct ThesisTable {
  const char* table;
  const char* caption;
  double wpca_lab[4], wpca_atrium[4];
  double peers[4][4];  // Pioneer, MSR, FSPF, Endres'12
};
constexpr const char* kPeers[4] = {"Pioneer", "MSR", "FSPF", "Endres'12"};
// Location (m): the peers' columns are the same in Tables 5.1 and 5.3.
constexpr double kPeerLocation[4][4] = {{0.22, kNa, 0.12, 0.32}, {0.23, kNa, 0.03, 0.43}, {0.7, 1.08, 0.17, 3.47}, {0.097, kNa, 0.034, 0.16}};
// Angle (deg): the same in Tables 5.2 and 5.4.
constexpr double kPeerAngle[4][4] = {{kNa, kNa, kNa, kNa}, {0.5, kNa, kNa, 2.5}, {kNa, kNa, kNa, kNa}, {3.39, kNa, 1.84, 4.94}};

ThesisTable table(const char* id, const char* caption, std::initializer_list<double> lab, std::initializer_list<double> atrium, const double (&peers)[4][4]) {
  ThesisTable t{id, caption, {}, {}, {}};
  std::copy(lab.begin(), lab.end(), t.wpca_lab);
  std::copy(atrium.begin(), atrium.end(), t.wpca_atrium);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t.peers[i][j] = peers[i][j];
  return t;
}
// RANSAC: Tables 5.1 (location) and 5.2 (angle); the pixel-based (organized) segmentation: 5.3 and 5.4.
ThesisTable location_table(const std::string& segmenter) {
  if (segmenter == "ransac")
    return table("Table 5.1", "Location error (m), RANSAC", {0.0989, 0.0948, 0.0511, 0.2574}, {0.2065, 0.1939, 0.0454, 0.4180}, kPeerLocation);
  return table("Table 5.3", "Location error (m), pixel-based planar segmentation", {0.0733, 0.1029, 0.0363, 0.1029}, {0.3624, 0.2832, 0.0593, 0.6984},
               kPeerLocation);
}
ThesisTable angle_table(const std::string& segmenter) {
  if (segmenter == "ransac")
    return table("Table 5.2", "Angular error (deg), RANSAC", {10.4221, 8.9267, 2.3491, 29.1521}, {5.9360, 5.2658, 0.2658, 13.7671}, kPeerAngle);
  return table("Table 5.4", "Angular error (deg), pixel-based planar segmentation", {3.8647, 3.5648, 0.4344, 12.4380}, {3.6306, 3.6279, 0.3719, 7.6306},
               kPeerAngle);
}

// The goal (issue 23 §3), in both worlds with either segmenter.
constexpr double kGoalLocationM = 0.03, kGoalAngleDeg = 0.5;
constexpr double kRpeDeltaM = 1.0;

// --- options ----------------------------------------------------------------------

struct Options {
  int seeds = 10;
  std::vector<std::string> worlds{"lab", "atrium"};
  std::vector<std::string> segmenters{"organized", "ransac"};
  int jobs = 2;
  std::string out = "map-bench";
  std::uint64_t max_cycles = 1500;
  int domain = 224;  // the first run's; job k uses domain + k
  std::string wpca;  // default: beside this program
  std::string plan;  // default: the source tree's examples/plans/map_floor.wp
  bool smoke = false;
  bool report_only = false;  // read the runs already in --out, run nothing
};

fs::path self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

// The examples: the source tree's (the plan may be newer than the copy beside the binaries), else the copy.
fs::path example(const std::string& relative) {
#ifdef WPCA_SOURCE_DIR
  if (const fs::path p = fs::path(WPCA_SOURCE_DIR) / "examples" / relative; fs::exists(p)) return p;
#endif
  return self_dir().parent_path() / "share/wpca/examples" / relative;
}

bool write_file(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  return static_cast<bool>(f);
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// --- one run ------------------------------------------------------------------------

struct RunSpec {
  std::string world, segmenter;
  std::uint64_t seed = 1;
  fs::path dir;  // this run's folder in --out
};

struct RunResult {
  RunSpec spec;
  int exit_status = -1;
  double seconds = 0;
  std::string error;  // why there is no record (empty: read)
  // localization.json
  std::string finish, true_frame;
  std::uint64_t cycles = 0;
  bool loop_closed = false;
  std::optional<double> coverage_pct;
  std::vector<std::uint64_t> cycle;
  std::vector<bool> stop;
  std::vector<double> sigma_m;  // sqrt of the larger xy variance
  Trajectory est, ref;          // every recorded cycle, world frame
  // Derived.
  std::vector<double> stop_location_m, stop_angle_deg, all_location_m, all_angle_deg, ape_m;
  std::size_t stops_within_2sigma = 0;  // location error <= 2 sqrt(max(var x, var y)) of the pose belief
  wpca::bench::RelativeErrors rpe;
  [[nodiscard]] bool ok() const { return error.empty(); }
};

Eigen::Isometry3d pose_of(const nlohmann::json& a) {
  if (!a.is_array() || a.size() != 7) throw std::invalid_argument("a pose must be [x, y, z, qx, qy, qz, qw]");
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::Quaterniond(a[6].get<double>(), a[3].get<double>(), a[4].get<double>(), a[5].get<double>()).normalized().toRotationMatrix();
  p.translation() = Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  return p;
}

void read_record(const fs::path& path, RunResult& r) {
  std::ifstream in(path);
  if (!in) {
    r.error = fmt::format("no {} (no world frame found? see wpca.log)", path.filename().string());
    return;
  }
  try {
    const auto j = nlohmann::json::parse(in);
    if (j.value("format", "") != "wpca-localization") throw std::invalid_argument("not a wpca-localization file");
    r.finish = j.value("finish", "");
    r.cycles = j.value("cycles", std::uint64_t{0});
    r.loop_closed = j.value("loop_closed", false);
    if (j.contains("coverage_pct") && j["coverage_pct"].is_number()) r.coverage_pct = j["coverage_pct"].get<double>();
    r.true_frame = j.value("true_world_frame", "");
    for (const auto& row : j.at("rows")) {
      r.cycle.push_back(row.at("cycle").get<std::uint64_t>());
      r.stop.push_back(row.at("stop").get<bool>());
      r.est.push_back(pose_of(row.at("estimated")));
      r.ref.push_back(pose_of(row.at("true")));
      const auto& c = row.at("covariance");
      r.sigma_m.push_back(c.is_array() && c.size() == 9 ? std::sqrt(std::max(c[0].get<double>(), c[4].get<double>())) : kNa);
    }
  } catch (const std::exception& e) {
    r.error = fmt::format("{}: {}", path.string(), e.what());
    return;
  }
  r.all_location_m = wpca::bench::location_errors(r.est, r.ref);
  r.all_angle_deg = wpca::bench::angular_errors_deg(r.est, r.ref);
  r.ape_m = wpca::bench::ape_translation(r.est, r.ref);
  r.rpe = wpca::bench::rpe(r.est, r.ref, kRpeDeltaM);
  for (std::size_t i = 0; i < r.stop.size(); ++i)
    if (r.stop[i]) {
      r.stop_location_m.push_back(r.all_location_m[i]);
      r.stop_angle_deg.push_back(r.all_angle_deg[i]);
      if (std::isfinite(r.sigma_m[i]) && r.all_location_m[i] <= 2 * r.sigma_m[i]) ++r.stops_within_2sigma;
    }
}

std::string tum(const std::vector<std::uint64_t>& t, const Trajectory& poses, const std::string& comment) {
  std::string out = "# " + comment + "\n";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    Eigen::Quaterniond q(poses[i].linear());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d p = poses[i].translation();
    out += fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", static_cast<double>(t[i]), p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
  }
  return out;
}

// Error over time: location error (m) with the pose belief's 2-sigma, angular
// error (deg); the stops as dots.
void plot_errors(const RunResult& r, const fs::path& png) {
  constexpr int kW = 1000, kPanelH = 260, kLeft = 70, kRight = 20, kTop = 30, kGap = 50;
  cv::Mat img(kTop + 2 * kPanelH + kGap + 40, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  if (r.cycle.empty()) return;
  const double c0 = static_cast<double>(r.cycle.front()), c1 = std::max(c0 + 1, static_cast<double>(r.cycle.back()));
  const auto panel = [&](int top, const std::vector<double>& y, const std::vector<double>* bound, const std::string& label) {
    double ymax = 1e-9;
    for (double v : y) ymax = std::max(ymax, v);
    if (bound)
      for (double v : *bound)
        if (std::isfinite(v)) ymax = std::max(ymax, 2 * v);
    ymax *= 1.1;
    const auto px = [&](double c, double v) {
      return cv::Point(kLeft + static_cast<int>((c - c0) / (c1 - c0) * (kW - kLeft - kRight)), top + kPanelH - static_cast<int>(v / ymax * kPanelH));
    };
    cv::rectangle(img, {kLeft, top}, {kW - kRight, top + kPanelH}, cv::Scalar(180, 180, 180));
    for (int k = 0; k <= 4; ++k) {
      const double v = ymax * k / 4;
      cv::putText(img, fmt::format("{:.3g}", v), {4, px(c0, v).y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
      cv::line(img, px(c0, v), px(c1, v), cv::Scalar(235, 235, 235));
    }
    cv::putText(img, label, {kLeft, top - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
    for (std::size_t i = 1; i < y.size(); ++i)
      cv::line(img, px(static_cast<double>(r.cycle[i - 1]), y[i - 1]), px(static_cast<double>(r.cycle[i]), y[i]), cv::Scalar(210, 90, 20), 1, cv::LINE_AA);
    if (bound)
      for (std::size_t i = 1; i < bound->size(); ++i)
        if (std::isfinite((*bound)[i - 1]) && std::isfinite((*bound)[i]))
          cv::line(img, px(static_cast<double>(r.cycle[i - 1]), 2 * (*bound)[i - 1]), px(static_cast<double>(r.cycle[i]), 2 * (*bound)[i]),
                   cv::Scalar(160, 40, 120), 1, cv::LINE_AA);
    for (std::size_t i = 0; i < y.size(); ++i)
      if (r.stop[i]) cv::circle(img, px(static_cast<double>(r.cycle[i]), y[i]), 3, cv::Scalar(0, 0, 220), cv::FILLED, cv::LINE_AA);
  };
  panel(kTop, r.all_location_m, &r.sigma_m, "location error (m), blue; 2-sigma of the pose belief, purple; stops, red dots");
  panel(kTop + kPanelH + kGap, r.all_angle_deg, nullptr, "angular error (deg); stops, red dots");
  cv::putText(img, fmt::format("{} {} seed {}: cycle {} .. {}", r.spec.world, r.spec.segmenter, r.spec.seed, r.cycle.front(), r.cycle.back()),
              {kLeft, img.rows - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  cv::imwrite(png.string(), img);
}

RunResult run_one(const RunSpec& spec, const Options& o, int domain) {
  RunResult r;
  r.spec = spec;
  std::error_code ec;
  const fs::path run_dir = spec.dir / "run", log = spec.dir / "wpca.log";
  if (o.report_only) {
    r.exit_status = -1;  // not recorded: printed as "?"
    read_record(run_dir / "localization.json", r);
    return r;
  }
  fs::remove_all(spec.dir, ec);
  fs::create_directories(spec.dir, ec);
  const std::string command =
      fmt::format("{} run {} --world {} --out {} --seed {} --max-cycles {} --domain {} --segmenter {} > {} 2>&1", quoted(o.wpca),
                  quoted(o.plan), quoted(example("worlds/" + spec.world + ".wp").string()), quoted(run_dir.string()),
                  spec.seed, o.max_cycles, domain, spec.segmenter, quoted(log.string()));
  const auto t0 = std::chrono::steady_clock::now();
  const int raw = std::system(command.c_str());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_status = raw == -1 ? -1 : WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  read_record(run_dir / "localization.json", r);
  if (!r.ok()) return r;
  const std::string frame = "world frame (" + r.true_frame + "); time = cycle";
  if (!write_file(spec.dir / "estimated_world.tum", tum(r.cycle, r.est, "estimated world_T_robot (the pose belief) in the adopted " + frame)))
    r.error = "cannot write estimated_world.tum";
  if (!write_file(spec.dir / "true_world.tum", tum(r.cycle, r.ref, "true world_T_robot in the " + frame))) r.error = "cannot write true_world.tum";
  plot_errors(r, spec.dir / "errors.png");
  fs::copy_file(run_dir / "birdseye.png", spec.dir / "birdseye.png", fs::copy_options::overwrite_existing, ec);
  return r;
}

// --- the report -----------------------------------------------------------------------

std::string cell(double v, int precision) { return std::isnan(v) ? "-" : fmt::format("{:.{}f}", v, precision); }

std::string thesis_table(const ThesisTable& t, const std::string& world, const Stats& ours, int precision) {
  const std::string ours_head = fmt::format("WPCA ({}) simulated", world);
  std::string out = fmt::format("{} — cf. thesis {} (real robot; peers from the same table)\n", t.caption, t.table);
  out += fmt::format("{:<10}{:>25}{:>20}{:>23}", "System ->", ours_head, "WPCA (lab) thesis", "WPCA (Atrium) thesis");
  for (const char* p : kPeers) out += fmt::format("{:>11}", p);
  out += "\n";
  const char* rows[4] = {"Mean", "Median", "Min", "Max"};
  const double mine[4] = {ours.mean, ours.median, ours.min, ours.max};
  for (int i = 0; i < 4; ++i) {
    out += fmt::format("{:<10}{:>25}{:>20}{:>23}", rows[i], ours.count ? cell(mine[i], precision) : "no stops", cell(t.wpca_lab[i], 4), cell(t.wpca_atrium[i], 4));
    for (int p = 0; p < 4; ++p) out += fmt::format("{:>11}", cell(t.peers[p][i], 3));
    out += "\n";
  }
  return out;
}

std::vector<double> joined(const std::vector<const RunResult*>& runs, std::vector<double> RunResult::*field) {
  std::vector<double> all;
  for (const auto* r : runs) all.insert(all.end(), (r->*field).begin(), (r->*field).end());
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"map_bench: localization at the stops of the floor-mapping run (thesis §5.1-5.2, Tables 5.1-5.4; issue 23 §3)"};
  app.add_option("--seeds", o.seeds, "seeds 1..N per world and segmenter")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--worlds", o.worlds, "worlds of examples/worlds")->delimiter(',')->check(CLI::IsMember({"lab", "atrium"}))->capture_default_str();
  app.add_option("--segmenters", o.segmenters, "plane segmenters (wpca run --segmenter)")
      ->delimiter(',')
      ->check(CLI::IsMember({"organized", "ransac"}))
      ->capture_default_str();
  app.add_option("--jobs", o.jobs, "runs at once (each on its own DDS domain)")->check(CLI::Range(1, 8))->capture_default_str();
  app.add_option("--out", o.out, "folder for the runs, their TUM files and plots, report.txt and summary.json")->capture_default_str();
  app.add_option("--max-cycles", o.max_cycles, "wpca run --max-cycles")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--domain", o.domain, "the DDS domain of the first job (job k: domain + k)")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--plan", o.plan, "the floor-mapping program (default: examples/plans/map_floor.wp)")->check(CLI::ExistingFile);
  app.add_option("--wpca", o.wpca, "the wpca binary (default: beside map_bench)");
  app.add_flag("--report-only", o.report_only, "run nothing: print the report of the runs already in --out (the same worlds, segmenters, seeds)");
  app.add_flag("--smoke", o.smoke, "one seed, lab, organized, --max-cycles 80 (CI: the program runs and writes its tables)");
  CLI11_PARSE(app, argc, argv);
  if (o.smoke) {
    o.seeds = 1;
    o.worlds = {"lab"};
    o.segmenters = {"organized"};
    if (app.count("--max-cycles") == 0) o.max_cycles = 80;
  }
  if (o.plan.empty()) o.plan = example("plans/map_floor.wp").string();
  if (o.wpca.empty()) o.wpca = (self_dir() / "wpca").string();
  if (!fs::exists(o.wpca)) {
    std::cerr << fmt::format("map_bench: no wpca at {} (build it: ninja -C build wpca)\n", o.wpca);
    return 1;
  }
  if (o.domain + o.jobs - 1 > 232) {
    std::cerr << "map_bench: --domain + --jobs - 1 must be at most 232\n";
    return 2;
  }
  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << fmt::format("map_bench: cannot create {}: {}\n", out.string(), ec.message());
    return 1;
  }

  std::vector<RunSpec> specs;
  for (const auto& w : o.worlds)
    for (const auto& s : o.segmenters)
      for (int seed = 1; seed <= o.seeds; ++seed)
        specs.push_back({w, s, static_cast<std::uint64_t>(seed), out / fmt::format("{}-{}-seed{}", w, s, seed)});
  o.jobs = std::min<int>(o.jobs, static_cast<int>(specs.size()));
  std::cerr << fmt::format("map_bench: {} runs of {} ({} job(s), DDS domains {}..{}, --max-cycles {}) into {}\n", specs.size(),
                           o.plan, o.jobs, o.domain, o.domain + o.jobs - 1, o.max_cycles, out.string());

  std::vector<RunResult> results(specs.size());
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex print;
  const auto t0 = std::chrono::steady_clock::now();
  const auto worker = [&](int slot) {
    for (std::size_t i = next++; i < specs.size(); i = next++) {
      results[i] = run_one(specs[i], o, o.domain + slot);
      const RunResult& r = results[i];
      std::lock_guard lock(print);
      ++done;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::string what;
      if (!r.ok()) what = fmt::format("exit {}: {}", r.exit_status, r.error);
      else
        what = fmt::format("{}, {} cycles, {}, coverage {}, {} stops, mean {:.4f} m / {:.3f} deg", r.finish, r.cycles, r.loop_closed ? "loop closed" : "loop open",
                           r.coverage_pct ? fmt::format("{:.1f} %", *r.coverage_pct) : "?", r.stop_location_m.size(),
                           wpca::bench::statistics(r.stop_location_m).mean, wpca::bench::statistics(r.stop_angle_deg).mean);
      std::cerr << fmt::format("[{}/{}] {} {} seed {}: {} ({:.1f} s; {:.0f} s in all)\n", done, specs.size(), r.spec.world, r.spec.segmenter, r.spec.seed,
                               what, r.seconds, elapsed);
    }
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < o.jobs; ++k) threads.emplace_back(worker, k);
  for (auto& t : threads) t.join();

  // The report: printed and kept in report.txt; the figures in summary.json.
  std::string rep;
  nlohmann::json summary{{"max_cycles", o.max_cycles}, {"seeds", o.seeds}, {"rpe_delta_m", kRpeDeltaM}, {"groups", nlohmann::json::array()},
                         {"runs", nlohmann::json::array()}};
  rep += fmt::format("map_bench: {} seed(s) x worlds {} x segmenters {}, --max-cycles {} (simulated Kinect; the truth is the simulator's)\n", o.seeds,
                     fmt::join(o.worlds, ","), fmt::join(o.segmenters, ","), o.max_cycles);
  rep += "Stops: map_floor's take_data in State 8 (thesis Figure 5.3) and its twin g8 after the lap; errors in the true world frame (the true room corner\n"
         "at the adopted one). Ours are simulated; the thesis's WPCA columns are its real robot's.\n";
  struct Goal {
    std::string group;
    std::optional<double> location, angle;
  };
  std::vector<Goal> goals;
  for (const auto& w : o.worlds)
    for (const auto& s : o.segmenters) {
      std::vector<const RunResult*> runs;
      std::size_t failed = 0;
      for (const auto& r : results)
        if (r.spec.world == w && r.spec.segmenter == s) {
          if (r.ok()) runs.push_back(&r);
          else ++failed;
        }
      const Stats loc = wpca::bench::statistics(joined(runs, &RunResult::stop_location_m));
      const Stats ang = wpca::bench::statistics(joined(runs, &RunResult::stop_angle_deg));
      const Stats ape = wpca::bench::statistics(joined(runs, &RunResult::ape_m));
      std::vector<double> rpe_t, rpe_r;
      for (const auto* r : runs) {
        rpe_t.insert(rpe_t.end(), r->rpe.translation_m.begin(), r->rpe.translation_m.end());
        rpe_r.insert(rpe_r.end(), r->rpe.rotation_deg.begin(), r->rpe.rotation_deg.end());
      }
      const Stats rt = wpca::bench::statistics(rpe_t), rr = wpca::bench::statistics(rpe_r);
      std::size_t cycles = 0, within = 0;
      for (const auto* r : runs) {
        cycles += r->cycle.size();
        within += r->stops_within_2sigma;
      }
      rep += fmt::format("\n=== {}, {} segmentation: {} stops over {} run(s){} ===\n\n", w, s, loc.count, runs.size(),
                         failed ? fmt::format(" ({} more without a record: no world frame or a failed run)", failed) : "");
      rep += thesis_table(location_table(s), w, loc, 4) + "\n";
      rep += thesis_table(angle_table(s), w, ang, 3) + "\n";
      if (loc.count)
        rep += fmt::format("Consistency: {} of {} stops ({:.0f} %) have a location error within the pose belief's 2 sigma (sqrt of the larger xy variance).\n\n",
                           within, loc.count, 100.0 * static_cast<double>(within) / static_cast<double>(loc.count));
      const std::string where = fmt::format("(not aligned; world frame; {} cycles of {} run(s))", cycles, runs.size());
      rep += wpca::bench::evo_block("APE w.r.t. translation part (m)", where, ape) + "\n";
      rep += wpca::bench::evo_block("RPE w.r.t. translation part (m)", fmt::format("for delta = {:g} (m) using consecutive pairs\n{}", kRpeDeltaM, where), rt) +
             "\n";
      rep += wpca::bench::evo_block("RPE w.r.t. rotation angle in degrees (deg)",
                                    fmt::format("for delta = {:g} (m) using consecutive pairs\n{}", kRpeDeltaM, where), rr);
      Goal g{fmt::format("{}, {}", w, s), {}, {}};
      if (loc.count) {
        g.location = loc.mean;
        g.angle = ang.mean;
      }
      goals.push_back(g);
      const auto stats_json = [](const Stats& x) {
        return nlohmann::json{{"count", x.count}, {"max", x.max},   {"mean", x.mean}, {"median", x.median},
                              {"min", x.min},     {"rmse", x.rmse}, {"sse", x.sse},   {"std", x.std}};
      };
      summary["groups"].push_back({{"world", w},
                                   {"segmenter", s},
                                   {"runs", runs.size()},
                                   {"runs_without_record", failed},
                                   {"stops_within_2sigma", within},
                                   {"stop_location_m", stats_json(loc)},
                                   {"stop_angle_deg", stats_json(ang)},
                                   {"ate_m", stats_json(ape)},
                                   {"rpe_translation_m", stats_json(rt)},
                                   {"rpe_rotation_deg", stats_json(rr)}});
    }

  rep += "\n=== runs ===\n";
  rep += fmt::format("{:<8}{:<11}{:>5}{:>6}  {:<22}{:>7}{:>7}{:>10}{:>7}{:>12}{:>12}{:>10}{:>9}\n", "world", "segmenter", "seed", "exit", "finish", "cycles",
                     "loop", "coverage", "stops", "loc mean m", "ang mean °", "ATE m", "time s");
  for (const auto& r : results) {
    if (!r.ok()) {
      rep += fmt::format("{:<8}{:<11}{:>5}{:>6}  {}\n", r.spec.world, r.spec.segmenter, r.spec.seed, r.exit_status, r.error);
      summary["runs"].push_back({{"world", r.spec.world}, {"segmenter", r.spec.segmenter}, {"seed", r.spec.seed}, {"exit", r.exit_status}, {"error", r.error}});
      continue;
    }
    const Stats l = wpca::bench::statistics(r.stop_location_m), a = wpca::bench::statistics(r.stop_angle_deg), e = wpca::bench::statistics(r.ape_m);
    rep += fmt::format("{:<8}{:<11}{:>5}{:>6}  {:<22}{:>7}{:>7}{:>10}{:>7}{:>12.4f}{:>12.3f}{:>10.4f}{:>9}\n", r.spec.world, r.spec.segmenter, r.spec.seed,
                       r.exit_status < 0 ? std::string("?") : std::to_string(r.exit_status), r.finish, r.cycles, r.loop_closed ? "closed" : "open",
                       r.coverage_pct ? fmt::format("{:.1f} %", *r.coverage_pct) : "?", l.count, l.mean, a.mean, e.rmse,
                       o.report_only ? std::string("-") : fmt::format("{:.1f}", r.seconds));
    summary["runs"].push_back({{"world", r.spec.world},
                               {"segmenter", r.spec.segmenter},
                               {"seed", r.spec.seed},
                               {"exit", r.exit_status},
                               {"finish", r.finish},
                               {"cycles", r.cycles},
                               {"loop_closed", r.loop_closed},
                               {"coverage_pct", r.coverage_pct ? nlohmann::json(*r.coverage_pct) : nlohmann::json()},
                               {"stops", l.count},
                               {"stop_location_mean_m", l.mean},
                               {"stop_angle_mean_deg", a.mean},
                               {"ate_rmse_m", e.rmse},
                               {"seconds", r.seconds}});
  }

  rep += fmt::format("\n=== goal (issue 23 §3): mean location error <= {} m and mean angular error <= {} deg, every world with either segmenter ===\n",
                     kGoalLocationM, kGoalAngleDeg);
  bool all_met = !goals.empty();
  for (const auto& g : goals) {
    const bool met = g.location && *g.location <= kGoalLocationM && *g.angle <= kGoalAngleDeg;
    all_met = all_met && met;
    rep += g.location ? fmt::format("{:<20} {:.4f} m, {:.3f} deg: {}\n", g.group, *g.location, *g.angle, met ? "met" : "not met")
                      : fmt::format("{:<20} no stops: not met\n", g.group);
  }
  const bool complete = o.worlds.size() == 2 && o.segmenters.size() == 2;
  rep += fmt::format("goal: {}{}\n", all_met ? "met" : "not met", complete ? "" : " (for the worlds and segmenters run; the goal asks for both of each)");
  summary["goal_met"] = all_met;
  rep += fmt::format("\nper run in {}: run/ (wpca run --out: localization.json, birdseye.png with 2-sigma ellipses at the stops), estimated_world.tum, "
                     "true_world.tum, errors.png, wpca.log\n",
                     out.string());

  std::cout << rep << std::flush;
  const bool wrote = write_file(out / "report.txt", rep) && write_file(out / "summary.json", summary.dump(1) + "\n");
  if (!wrote) {
    std::cerr << fmt::format("map_bench: cannot write report.txt / summary.json in {}\n", out.string());
    return 1;
  }
  // Nonzero only when a run left no record (a crash, no world frame, output
  // missing): accuracy is reported, not asserted.
  std::size_t missing = 0;
  for (const auto& r : results) missing += r.ok() ? 0 : 1;
  if (missing) std::cerr << fmt::format("map_bench: {} of {} runs left no localization record\n", missing, results.size());
  return missing ? 1 : 0;
}
