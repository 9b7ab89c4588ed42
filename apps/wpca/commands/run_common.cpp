#include "run_common.hpp"

#include <cmath>
#include <fstream>
#include <iostream>

#include <fmt/format.h>

#include "options.hpp"
#include "signals.hpp"
#include "wpca/core/paths.hpp"
#include "wpca/motion/motion.hpp"
#include "wpca/sensor/source.hpp"
#include "wpca/wplang/compiler.hpp"

namespace wpca::app {

namespace {

std::string counts(const executor::BeliefView& view) {
  return fmt::format("{} beliefs ({} planes, {} corners)", view.size(), view.count(beliefs::BeliefType::Plane),
                     view.count(beliefs::BeliefType::Corner));
}

}  // namespace

int exit_status(executor::Finish finish, bool service_gone) {
  switch (finish) {
    case executor::Finish::Terminated:
    case executor::Finish::PlanDone: return kExitFinished;
    case executor::Finish::Stopped: return interrupted_status();
    case executor::Finish::MaxCycles: return kExitCycleLimit;
    case executor::Finish::Ambiguous: return kExitAmbiguous;
    case executor::Finish::Failed: return service_gone ? kExitServiceGone : kExitError;
    case executor::Finish::NoGoal:
    case executor::Finish::Running: return kExitError;
  }
  return kExitError;
}

std::string SimOptions::default_world_file() { return find_beside_binaries("share/wpca/examples/worlds/lab.wp"); }

void add_sim(CLI::App& cmd, SimOptions& o) {
  cmd.add_option("--world", o.world, "the simulated world (.wp)")->check(CLI::ExistingFile)->capture_default_str();
  cmd.add_option("--world-name", o.world_name, "which world of the file (default: the first)");
  cmd.add_option("--start", o.start,
                 "start pose x,y,yaw_deg in the world: finite, inside the room and free of walls and obstacles, yaw -360..360 (default: a random "
                 "pose chosen by --seed)");
  cmd.add_option("--seed", o.seed, "seed of the simulator (start pose, motion and depth noise): 0..2^64-1")->check(seed_validator())->capture_default_str();
  cmd.add_flag("--no-noise", o.no_noise, "ideal depth frames");
}

std::string robot_name(const lang::Program& program) {
  for (const auto& d : program.decls)
    if (std::holds_alternative<lang::RobotDecl>(d.body)) return d.name;
  return {};
}

bool write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out);
}

Expected<robot::sim::Pose2> parse_start(const std::string& text) {
  auto p = sensor::parse_pose(text);
  if (!p) return Error{ErrorCode::Invalid, fmt::format("--start '{}' must be x,y,yaw_deg: three finite numbers (metres, metres, degrees)", text)};
  if (!(std::abs(p->yaw_rad) <= 2 * M_PI + 1e-12))
    return Error{ErrorCode::Invalid, fmt::format("--start '{}': the yaw (the third number) is out of range: give -360..360 degrees", text)};
  return *p;
}

double robot_radius_m() { return motion::MotionConfig{}.model.robot_radius_m; }

Expected<std::monostate> check_domain(int domain) {
  if (domain < 0 || domain > 232)
    return Error{ErrorCode::Invalid, fmt::format("the DDS domain must be 0..232, got {} (from --domain or $WPCA_DOMAIN)", domain)};
  return std::monostate{};
}

void print_cycle(const executor::CycleReport& r, const executor::BeliefView& view) {
  // What the plan layer did first (issue 21: preemption, handlers, timeouts).
  for (const auto& e : r.events) std::cout << fmt::format("           {}\n", e);
  const std::string where = r.reactive ? "reactive: bumped, backing off" : fmt::format("{} / {} / {}", r.goal.empty() ? "-" : r.goal, r.plan, r.state);
  std::string what = r.action;
  if (r.result.bumped) what += " (bumped)";
  if (r.result.percept) {
    const auto& p = *r.result.percept;
    what += fmt::format(": {} planes{}", p.planes.size(), p.world_frame ? ", corner in view" : "");
  }
  std::cout << fmt::format("cycle {:>3}  {:<44} {:<34} {}{}\n", r.seq, where, what, counts(view), r.result.world_frame_known ? ", world frame known" : "");
  // Localization and the floor map (thesis §5.3-5.4), once there is a map.
  if (r.result.percept && r.result.world_frame_known) {
    std::string sigma = "?";
    if (const auto* pose = view.find("robot_pose"); pose && pose->type == beliefs::BeliefType::Pose && pose->flat_sigma().size() == 9) {
      const Eigen::Matrix3d c = pose->sigma<beliefs::PoseCovariance>().covariance;
      sigma = fmt::format("{:.1f} cm / {:.1f} deg", 100 * std::sqrt(std::max(c(0, 0), c(1, 1))), std::sqrt(c(2, 2)) * 180 / M_PI);
    }
    std::cout << fmt::format("           localized by {} landmark(s), pose sigma {}; floor map {:.1f} m2 free, boundary {:.1f} m\n",
                             r.result.landmarks_matched, sigma, r.result.floor_free_m2, r.result.floor_boundary_m);
  }
  if (!r.result.store_note.empty()) std::cout << fmt::format("           {}\n", r.result.store_note);
  if (!r.match.empty()) std::cout << fmt::format("           world-frame match: {}\n", r.match);
  std::cout << std::flush;
}

}  // namespace wpca::app
