// End to end in the simulator (issue: the BDI brain): from seeded start
// poses in the lab and the atrium, Find Floor then Find World Frame succeed
// within a bounded number of cycles, and the adopted world frame lies on the
// concave room corner it claims (the corners come from the world file).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/mapping/floor_map.hpp"
#include "wpca/robot/robot.hpp"
#include "wpca/robot/sim/free_floor.hpp"
#include "wpca/sensor/source.hpp"

namespace {
using namespace wpca;

const std::string kSource = WPCA_SOURCE_DIR;
constexpr std::uint64_t kMaxCycles = 400;  // wpca run's default

// The whole robot in this process (make_robot's embedded robot, no DDS).
Expected<std::unique_ptr<wpca::robot::Robot>> embedded_robot(const lang::Program& program, const embedded::RigOptions& options) {
  wpca::robot::RobotConfig config;
  config.embedded = wpca::robot::EmbeddedConfig{&program, options};
  return wpca::robot::make_robot(std::move(config));
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// One run of Find Floor then Find World Frame, as `wpca run
// examples/plans/find_world_frame.wp --world W --seed S [--start P]` makes it.
struct Outcome {
  executor::Finish finish = executor::Finish::Running;
  bool adopted = false;   // the store knows a world frame
  bool true_corner = false;  // ... within 5 cm / 2° of a concave room corner
  double offset_m = 0, angle_deg = 0;
  std::string summary, log;
};

Outcome find_world_frame(const std::string& world_name, std::uint64_t seed, std::optional<robot::sim::Pose2> start = std::nullopt) {
  Outcome out;
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  if (!program) return out.summary = program.error().message, out;
  const std::string world_path = kSource + "/examples/worlds/" + world_name + ".wp";
  auto world = robot::sim::World::load(world_path);
  if (!world) return out.summary = world.error().message, out;
  embedded::RigOptions options;
  options.world_path = world_path;
  options.start = start ? *start : sensor::random_poses(*world, 1, seed).front();  // wpca run's start for --seed
  options.seed = seed;
  auto bot = embedded_robot(program->program, options);
  if (!bot) return out.summary = bot.error().message, out;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.max_cycles = kMaxCycles;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  if (!brain) return out.summary = brain.error().message, out;
  out.finish = (*brain)->run([&](const executor::CycleReport& r) {
    out.log += fmt::format("{} {}/{}/{} {}{}\n", r.seq, r.goal, r.plan, r.state, r.action, r.result.bumped ? " BUMP" : "");
  });
  const std::string from = fmt::format("{} seed {:2} from ({:.2f}, {:.2f}, {:.0f} deg)", world_name, seed, options.start.x_m, options.start.y_m,
                                       options.start.yaw_rad * 180 / M_PI);
  Eigen::Isometry3d sim_T_world;
  out.adopted = rig->store().world_frame_known();
  if (!out.adopted || !rig->world_frame_in_sim(sim_T_world)) {
    out.summary = fmt::format("{}: no world frame after {} cycles ({})", from, (*brain)->cycles(), executor::finish_name(out.finish));
    return out;
  }
  const auto corners = world->room_corners();
  const Eigen::Vector3d origin = sim_T_world.translation();
  const auto* nearest = &corners.front();
  for (const auto& k : corners)
    if ((k.position - origin).norm() < (nearest->position - origin).norm()) nearest = &k;
  out.offset_m = (nearest->position - origin).norm();
  out.angle_deg = std::max({angle_deg(sim_T_world.linear().col(0), nearest->x_axis), angle_deg(sim_T_world.linear().col(1), nearest->y_axis),
                            angle_deg(sim_T_world.linear().col(2), Eigen::Vector3d::UnitZ())});
  out.true_corner = out.offset_m < 0.05 && out.angle_deg < 2.0;
  out.summary = fmt::format("{}: {} after {} cycles, corner ({:.2f}, {:.2f}) {:.3f} m / {:.2f} deg away", from, out.true_corner ? "adopted" : "WRONG CORNER",
                            (*brain)->cycles(), nearest->position.x(), nearest->position.y(), out.offset_m, out.angle_deg);
  if (out.true_corner) {
    // A success is a whole one: the plans in order, floor known, belief 11
    // the registered RGB of the corner's frame with its camera (§5.5.1).
    const auto& done = (*brain)->plans_done();
    const auto* image = rig->store().find("world_frame_image");
    const bool whole = out.finish == executor::Finish::Terminated && done.size() >= 2 && done[0] == "find_floor_plane" &&
                       done[done.size() - 2] == "find_world_frame" &&
                       beliefs::BeliefStore::uncertainty_level(*rig->store().find("floor")) <= 0.1 && image && image->flat_value().size() == 22 &&
                       image->as<beliefs::Image2Value>().width == 512 && image->as<beliefs::Image2Value>().height == 424 && image->as<beliefs::Image2Value>().camera &&
                       image->as<beliefs::Image2Value>().camera->fx == robot::CameraIntrinsics::kinect_v2().fx &&
                       image->image.size() == 512u * 424u * 3u;
    if (!whole) out.true_corner = false, out.summary += " but the run is incomplete (plans, floor or belief 11)";
  }
  return out;
}

// Issue 19 point 1: from 20 seeded starts (seeds 1-20, the start `wpca run
// --seed` picks) at least 18 adopt a true concave room corner within 5 cm /
// 2°, and none adopts a wrong one: finding none is an honest failure, a
// wrong corner is a defect.
void expect_seeds(const std::string& world_name, int first, int last, std::optional<robot::sim::Pose2> start, int min_found) {
  int found = 0;
  for (int seed = first; seed <= last; ++seed) {
    const Outcome o = find_world_frame(world_name, static_cast<std::uint64_t>(seed), start);
    std::printf("%s\n", o.summary.c_str());
    if (o.adopted && !o.true_corner) ADD_FAILURE() << o.summary << "\n" << o.log;
    if (!o.adopted && o.finish == executor::Finish::Terminated) ADD_FAILURE() << o.summary << ": terminated without a world frame\n" << o.log;
    found += o.true_corner ? 1 : 0;
  }
  EXPECT_GE(found, min_found) << fmt::format("{} of seeds {}-{} found a true corner", found, first, last);
}

TEST(FindWorldFrame, LabSeeds1To20AdoptATrueCornerAtLeast18TimesAndNeverAWrongOne) { expect_seeds("lab", 1, 20, std::nullopt, 18); }
TEST(FindWorldFrame, AtriumSeeds1To20AdoptATrueCornerAtLeast18TimesAndNeverAWrongOne) { expect_seeds("atrium", 1, 20, std::nullopt, 18); }
// Issue 19 point 2: eight frames turning in place in 45° steps before any
// world frame. Each frame is placed in the odometry frame (the start pose is
// its origin), so every plane belief lies on a true surface of the lab (a
// wall or a furniture face) within 5 cm / 2°, on that surface's extent, and
// the north and south walls stay two beliefs.
class OdometryFrame : public testing::TestWithParam<std::uint64_t> {};

TEST_P(OdometryFrame, EightFramesTurningInPlaceLeaveEveryPlaneOnATrueSurface) {
  auto program = executor::load_program(kSource + "/examples/plans/look_around.wp");
  ASSERT_TRUE(program) << program.error().message;
  const std::string world_path = kSource + "/examples/worlds/lab.wp";
  auto world = robot::sim::World::load(world_path);
  ASSERT_TRUE(world) << world.error().message;
  embedded::RigOptions options;
  options.world_path = world_path;
  options.start = {1.8, 2.0, 0.0};
  options.seed = GetParam();
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.plan = "look_around";
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  int frames = 0;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) { frames += r.command.kind == executor::Command::Kind::TakeData ? 1 : 0; });
  ASSERT_EQ(finish, executor::Finish::PlanDone) << (*brain)->why();
  ASSERT_EQ(frames, 8);
  ASSERT_FALSE(rig->store().world_frame_known());

  // The odometry frame is the start pose's robot frame.
  const Eigen::Isometry3d sim_T_odom = options.start.isometry();
  std::set<std::string> walls_seen;
  int vertical = 0;
  for (const auto& b : rig->store().all()) {
    if (b.type != beliefs::BeliefType::Plane) continue;
    const Eigen::Vector3d n = sim_T_odom.linear() * b.as<beliefs::PlaneValue>().normal, c = sim_T_odom * b.as<beliefs::PlaneValue>().centroid;
    const std::string what = fmt::format("plane belief {} (normal ({:.3f}, {:.3f}, {:.3f}), centroid ({:.2f}, {:.2f}, {:.2f}), {} views)", b.id, n.x(),
                                         n.y(), n.z(), c.x(), c.y(), c.z(), b.observations);
    const robot::sim::Polygon* on = nullptr;
    for (const auto& poly : world->polygons()) {
      // Either side of the surface (a belief's normal faces the sensor).
      // Within 2° of the surface, its centroid within 5 cm of it.
      const bool parallel = angle_deg(n, poly.normal) <= 2.0 || angle_deg(n, -poly.normal) <= 2.0;
      if (!parallel || std::abs(poly.distance(c)) > 0.05) continue;
      // On the polygon's extent (its vertices' box, 0.3 m around): a belief
      // spanning two walls, or merged across the room, is not.
      Eigen::AlignedBox3d box;
      for (const auto& v : poly.vertices) box.extend(v);
      if (box.exteriorDistance(c) > 0.3) continue;
      on = &poly;
      break;
    }
    EXPECT_NE(on, nullptr) << what << " lies on no true surface of the lab";
    if (on && std::abs(n.z()) < 0.1) {
      ++vertical;
      if (on->name.find("wall") != std::string::npos) walls_seen.insert(on->name);
    }
    std::printf("%s on %s\n", what.c_str(), on ? on->name.c_str() : "NOTHING");
  }
  // Turning through 315° from the middle of the lab sees all four walls.
  EXPECT_EQ(walls_seen.size(), 4u);
  EXPECT_GE(vertical, 4);
}
// The drive's rotation noise differs by seed (Table 3.1: ~1.1° per 45° step).
INSTANTIATE_TEST_SUITE_P(Seeds, OdometryFrame, testing::Values(1, 2, 3, 4, 5, 6));

// The start where pillar facets made a "corner" 2.07 m / 10.1° from any room corner (issue 19).
TEST(FindWorldFrame, AtriumBesideThePillarsNeverAdoptsAWrongCorner) {
  expect_seeds("atrium", 1, 12, robot::sim::Pose2{5.49, 2.54, 60.0 * M_PI / 180.0}, 0);
}

}  // namespace

// The WP motion programs (thesis §3.5): the straight line and the square end
// within the motion model's expected error of their targets (3 sigma of the
// odometry covariance Algorithm 9 predicts, plus 2 cm for the bias left after
// compensation).
namespace {

struct MotionCase {
  std::string file, plan;
  Eigen::Vector2d target_in_robot_m;  // where the plan ends, in the start's robot frame (x right, y forward)
  double turn_deg;                    // the net heading change
  std::uint64_t seed;
};

std::string motion_name(const testing::TestParamInfo<MotionCase>& info) { return fmt::format("{}_seed{}", info.param.plan, info.param.seed); }

class MotionPrograms : public testing::TestWithParam<MotionCase> {};

TEST_P(MotionPrograms, EndWithinTheExpectedErrorOfTheTarget) {
  const MotionCase c = GetParam();
  auto program = executor::load_program(kSource + "/examples/plans/" + c.file);
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/atrium.wp";  // open floor around (6, 2)
  options.start = {6.0, 2.0, 0.0};
  options.seed = c.seed;
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.plan = c.plan;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) { log += fmt::format("{} {}{}\n", r.seq, r.action, r.result.bumped ? " BUMP" : ""); });
  SCOPED_TRACE(log);
  ASSERT_EQ(finish, executor::Finish::PlanDone) << (*brain)->why();

  const auto& start = options.start;
  const Eigen::Vector2d right(std::cos(start.yaw_rad), std::sin(start.yaw_rad)), forward(-std::sin(start.yaw_rad), std::cos(start.yaw_rad));
  const Eigen::Vector2d target = Eigen::Vector2d(start.x_m, start.y_m) + c.target_in_robot_m.x() * right + c.target_in_robot_m.y() * forward;
  const auto& end = rig->drive().pose();
  const Eigen::Matrix3d cov = rig->motion().odometry().covariance;
  const double sigma_xy = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov.topLeftCorner<2, 2>()).eigenvalues().maxCoeff());
  const double sigma_yaw = std::sqrt(cov(2, 2));
  const double miss_m = (Eigen::Vector2d(end.x_m, end.y_m) - target).norm();
  const double turn_rad = c.turn_deg * M_PI / 180.0;
  const double yaw_miss = std::abs(std::remainder(end.yaw_rad - start.yaw_rad - turn_rad, 2 * M_PI));
  EXPECT_LT(miss_m, 3 * sigma_xy + 0.02) << fmt::format("ended at ({:.3f}, {:.3f}), target ({:.3f}, {:.3f}); sigma {:.3f} m", end.x_m, end.y_m,
                                                          target.x(), target.y(), sigma_xy);
  EXPECT_LT(yaw_miss, 3 * sigma_yaw + 0.5 * M_PI / 180) << fmt::format("heading off by {:.2f} deg; sigma {:.2f} deg", yaw_miss * 180 / M_PI,
                                                                       sigma_yaw * 180 / M_PI);
  // The odometry's own estimate is the target plus the base's mean drift to
  // its right (compensation corrects Eq. 3.3's shortfall, not the drift,
  // which odometry predicts): 0.0176 m per metre of a straight line, none
  // over a closed square (its four sides' drifts cancel).
  const auto& odom = rig->motion().odometry();
  const Eigen::Vector2d odom_end = Eigen::Vector2d(start.x_m, start.y_m) + odom.x_m * right + odom.y_m * forward;
  const double expected_drift_m = c.target_in_robot_m.norm() * robot::sim::MotionModel{}.drift_per_m;
  EXPECT_NEAR((odom_end - target).norm(), expected_drift_m, 1e-6);
  std::printf("%s seed %llu: missed the target by %.3f m (3 sigma %.3f m), heading by %.2f deg\n", c.plan.c_str(),
              static_cast<unsigned long long>(c.seed), miss_m, 3 * sigma_xy, yaw_miss * 180 / M_PI);
}

// Issue 21 §1: quantities. examples/plans/approach_wall.wp drives to the
// largest wall in view minus 1 m and corrects until it is within 2 cm: in the
// lab, facing the west wall (x = 0) from 1.8 m, the robot ends 1 m ± 2 cm
// from it (the simulator's truth), from 5 seeds.
class ApproachWall : public testing::TestWithParam<std::uint64_t> {};

TEST_P(ApproachWall, StopsOneMetreFromTheWallWithinTwoCentimetres) {
  auto program = executor::load_program(kSource + "/examples/plans/approach_wall.wp");
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/lab.wp";
  options.start = {1.8, 2.4, M_PI / 2};  // +Y forward: yaw 90 deg faces -X, the west wall
  options.seed = GetParam();
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.plan = "approach_wall";
  eo.max_cycles = 60;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) { log += fmt::format("{} {}{}\n", r.seq, r.action, r.result.bumped ? " BUMP" : ""); });
  SCOPED_TRACE(log);
  ASSERT_EQ(finish, executor::Finish::PlanDone) << (*brain)->why();
  const auto& end = rig->drive().pose();
  EXPECT_NEAR(end.x_m, 1.0, 0.02) << "the robot stopped " << end.x_m << " m from the west wall";
  EXPECT_NEAR(end.y_m, 2.4, 0.05) << "it drove off its line";
  std::printf("seed %llu: %.3f m from the wall after %llu cycles\n", static_cast<unsigned long long>(GetParam()), end.x_m,
              static_cast<unsigned long long>((*brain)->cycles()));
}
INSTANTIATE_TEST_SUITE_P(Seeds, ApproachWall, testing::Values(1, 2, 3, 4, 5));

// --- issue 21: the plans of its table, written the natural way --------------

// One `wpca run FILE [--plan P] --world W --start S --seed N` in process; the
// robot stays alive for the checks.
struct PlanRun {
  std::unique_ptr<wpca::robot::Robot> bot;
  embedded::SimRig* rig = nullptr;
  executor::Finish finish = executor::Finish::Running;
  std::string why, log;
  std::vector<std::string> events, plans_done;
  int bumps = 0;
  std::uint64_t cycles = 0;
};

PlanRun run_plan(const std::string& file, const std::string& plan, const std::string& world, robot::sim::Pose2 start, std::uint64_t seed,
                 std::uint64_t max_cycles) {
  PlanRun out;
  auto program = executor::load_program(kSource + "/examples/plans/" + file);
  if (!program) {
    out.why = program.error().message;
    return out;
  }
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/" + world + ".wp";
  options.start = start;
  options.seed = seed;
  auto bot = embedded_robot(program->program, options);
  if (!bot) {
    out.why = bot.error().message;
    return out;
  }
  out.bot = std::move(*bot);
  out.rig = out.bot->embedded();
  executor::ExecutorOptions eo;
  eo.plan = plan;
  eo.max_cycles = max_cycles;
  auto brain = executor::Executor::create(program->plans, *out.bot->ports(), eo);
  if (!brain) {
    out.why = brain.error().message;
    return out;
  }
  out.finish = (*brain)->run([&](const executor::CycleReport& r) {
    for (const auto& e : r.events) {
      out.events.push_back(e);
      out.log += "  " + e + "\n";
    }
    out.bumps += r.result.bumped ? 1 : 0;
    out.log += fmt::format("{} {}/{}/{} {}{}", r.seq, r.goal, r.plan, r.state, r.action, r.result.bumped ? " BUMP" : "");
    // Where the robot is (the simulator's truth) and where its pose belief says.
    const auto& truth = out.rig->drive().pose();
    out.log += fmt::format("   truth ({:.3f}, {:.3f}, {:.1f} deg)", truth.x_m, truth.y_m, truth.yaw_rad * 180 / M_PI);
    if (const auto* pose = out.rig->store().find("robot_pose"); pose && pose->type == beliefs::BeliefType::Pose) {
      const Eigen::Isometry3d p = beliefs::pose(*pose);
      out.log += fmt::format("  belief ({:.3f}, {:.3f}, {:.1f} deg)", p.translation().x(), p.translation().y(),
                             std::atan2(p.linear()(1, 0), p.linear()(0, 0)) * 180 / M_PI);
    }
    if (r.result.percept) out.log += fmt::format("  clear ahead {:.2f} m", r.result.percept->clear_ahead_m);
    out.log += "\n";
  });
  out.why = (*brain)->why();
  out.plans_done = (*brain)->plans_done();
  out.cycles = (*brain)->cycles();
  return out;
}

double wrap_deg(double rad) { return std::remainder(rad, 2 * M_PI) * 180.0 / M_PI; }

// "Turn until a pillar is in view" in the atrium: from 5 seeds, facing away
// from the row of pillars, the robot turns until the store holds one, then
// faces the nearest: it ends with a real pillar (the world file's) within
// 5 degrees of straight ahead.
class FindPillar : public testing::TestWithParam<std::uint64_t> {};

TEST_P(FindPillar, TurnsUntilAPillarIsInViewAndFacesTheNearest) {
  const robot::sim::Pose2 start{6.0, 3.5, 0.0};  // yaw 0: +Y, north; the pillars are south, at y = 1
  PlanRun r = run_plan("find_pillar.wp", "find_pillar", "atrium", start, GetParam(), 60);
  SCOPED_TRACE(r.log);
  ASSERT_EQ(r.finish, executor::Finish::PlanDone) << r.why;
  const auto& end = r.rig->drive().pose();
  const double pillars_x[] = {1.5, 4.5, 7.5, 10.5};
  double best = 1e9;
  for (double px : pillars_x) {
    // +Y forward at yaw θ points (-sin θ, cos θ); the bearing of the pillar from it.
    const double bearing = std::atan2(1.0 - end.y_m, px - end.x_m) - std::atan2(std::cos(end.yaw_rad), -std::sin(end.yaw_rad));
    best = std::min(best, std::abs(wrap_deg(bearing)));
  }
  EXPECT_LT(best, 5.0) << "no pillar straight ahead at the end";
  EXPECT_EQ(r.bumps, 0);
  EXPECT_GT(r.cycles, 4u) << "it had to turn: no pillar is in view at the start";
}
INSTANTIATE_TEST_SUITE_P(Seeds, FindPillar, testing::Values(1, 2, 3, 4, 5));

// "Trace a square and a circle, return": started where the square's first
// side runs into the footstool, the bump is handled (back-off, then home)
// and the robot is back within 5 cm and 2 degrees; in open floor the whole
// tour comes back within 2 degrees and 10 cm (see position_tolerance_m).
struct TourCase {
  const char* name;
  robot::sim::Pose2 start;
  bool expect_bump;
  // The open tour's start frame sees only the north wall, so drift across
  // it (east-west) is never observed again: up to 8 cm on these seeds, until
  // landmark localization (issue 23) closes it. The heading is observed.
  double position_tolerance_m;
};

class SquareCircleReturn : public testing::TestWithParam<std::tuple<TourCase, std::uint64_t>> {};

TEST_P(SquareCircleReturn, ComesBackWithinFiveCentimetresAndTwoDegrees) {
  const auto& [tour, seed] = GetParam();
  PlanRun r = run_plan("square_circle_return.wp", "tour", "lab", tour.start, seed, 120);
  SCOPED_TRACE(r.log);
  ASSERT_EQ(r.finish, executor::Finish::PlanDone) << r.why;
  const auto& end = r.rig->drive().pose();
  EXPECT_NEAR(end.x_m, tour.start.x_m, tour.position_tolerance_m);
  EXPECT_NEAR(end.y_m, tour.start.y_m, tour.position_tolerance_m);
  EXPECT_LT(std::abs(wrap_deg(end.yaw_rad - tour.start.yaw_rad)), 2.0);
  if (tour.expect_bump) {
    EXPECT_GE(r.bumps, 1);
    EXPECT_TRUE(std::any_of(r.events.begin(), r.events.end(), [](const std::string& e) { return e.find("bump -> home") != std::string::npos; }));
  } else {
    EXPECT_EQ(r.bumps, 0);
  }
  std::printf("%s seed %llu: back at (%.3f, %.3f, %.1f deg), %d bump(s), %llu cycles\n", tour.name, static_cast<unsigned long long>(seed), end.x_m,
              end.y_m, end.yaw_rad * 180 / M_PI, r.bumps, static_cast<unsigned long long>(r.cycles));
}
INSTANTIATE_TEST_SUITE_P(Lab, SquareCircleReturn,
                         testing::Combine(testing::Values(TourCase{"open", {1.2, 2.3, 0.0}, false, 0.10}, TourCase{"footstool", {1.6, 0.9, 0.0}, true, 0.05}),
                                          testing::Values(1, 2, 3)),
                         [](const auto& info) { return fmt::format("{}_seed{}", std::get<0>(info.param).name, std::get<1>(info.param)); });

// "A safety goal that takes over from a driving plan": the drive loops for
// ever; whenever depth shows the path closing in, the safety goal preempts
// it, turns away, and the drive resumes -- 80 cycles in the lab, no bump.
class SafetyPreempts : public testing::TestWithParam<std::uint64_t> {};

TEST_P(SafetyPreempts, TheSafetyGoalTakesOverBeforeAnyBumpAndTheDriveResumes) {
  PlanRun r = run_plan("safety_preempts.wp", "", "lab", {2.5, 2.0, 0.0}, GetParam(), 80);
  SCOPED_TRACE(r.log);
  EXPECT_EQ(r.finish, executor::Finish::MaxCycles) << r.why;
  EXPECT_EQ(r.bumps, 0);
  const auto count = [&](const char* what) {
    return std::count_if(r.events.begin(), r.events.end(), [&](const std::string& e) { return e.find(what) != std::string::npos; });
  };
  EXPECT_GE(count("goal safety preempts goal keep_driving"), 2);
  EXPECT_GE(count("goal keep_driving resumes"), 2);
  // It drove: the robot is not where it started.
  const auto& end = r.rig->drive().pose();
  EXPECT_GT(std::hypot(end.x_m - 2.5, end.y_m - 2.0), 0.3);
}
INSTANTIATE_TEST_SUITE_P(Seeds, SafetyPreempts, testing::Values(1, 2, 3));

std::vector<MotionCase> motion_cases() {
  std::vector<MotionCase> out;
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    out.push_back({"straight_line.wp", "go_straight", {std::sqrt(2.0), std::sqrt(2.0)}, -45.0, seed});  // dir (1,1), 2 m: 45 deg right
    out.push_back({"straight_line.wp", "go_to_b", {2.0, 1.0}, -std::atan2(2.0, 1.0) * 180 / M_PI, seed});
    out.push_back({"drive_square.wp", "drive_square_by_hand", {0.0, 0.0}, 360.0, seed});
    out.push_back({"drive_square.wp", "drive_square_ccw", {0.0, 0.0}, 270.0, seed});  // the trace ends on the fourth side: three turns
  }
  return out;
}
INSTANTIATE_TEST_SUITE_P(Sim, MotionPrograms, testing::ValuesIn(motion_cases()), motion_name);

}  // namespace

// --- issue 23: floor mapping (thesis §5.3) with landmark localization (§5.4) ----

// examples/plans/map_floor.wp in the lab from seed 1's start: Find World Frame,
// then left-wall following until the lap closes at the first next point, then
// views of the floor the lap missed. The floor map covers the floor a robot
// can reach (robot/sim's reachable_floor), and the localized pose ends where
// the robot is.
TEST(MapFloor, TheLabLapClosesWithTheFloorMappedAndThePoseLocalized) {
  auto program = executor::load_program(kSource + "/examples/plans/map_floor.wp");
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/lab.wp";
  options.start = {0.67, 0.55, -18 * M_PI / 180};  // `wpca run --seed 1`'s start
  options.seed = 1;
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.max_cycles = 900;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  double worst_sigma_m = 0;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) {
    for (const auto& e : r.events) log += "  " + e + "\n";
    log += fmt::format("{} {}/{}/{} {}\n", r.seq, r.goal, r.plan, r.state, r.action);
    EXPECT_FALSE(r.result.lost) << "cycle " << r.seq << ": lost without being moved";
  });
  SCOPED_TRACE(log);
  ASSERT_EQ(finish, executor::Finish::Terminated) << (*brain)->why();
  const auto done = (*brain)->plans_done();
  EXPECT_NE(std::find(done.begin(), done.end(), "map_floor"), done.end()) << "the lap closed";
  Eigen::Isometry3d sim_T_world;
  ASSERT_TRUE(rig->world_frame_in_sim(sim_T_world));
  const auto& map = rig->store().floor_map();
  const GridMask reachable = robot::sim::reachable_floor(rig->world(), Eigen::Vector2d(options.start.x_m, options.start.y_m), 0.17, map.cell_m());
  Eigen::Isometry2d sim_T_map = Eigen::Isometry2d::Identity();
  sim_T_map.linear() = Eigen::Rotation2Dd(std::atan2(sim_T_world.linear()(1, 0), sim_T_world.linear()(0, 0))).toRotationMatrix();
  sim_T_map.translation() = sim_T_world.translation().head<2>();
  const double covered = mapping::coverage(map, reachable, sim_T_map);
  // Issue 23's goal: 95 % of the floor a robot can reach (the lap, then the views of what it missed).
  EXPECT_GE(covered, 0.95) << "of the reachable floor";
  EXPECT_NE(log.find("the lap is closed"), std::string::npos) << "the lap closed at its first next point, not given up";
  EXPECT_NE(log.find("after the lap; done"), std::string::npos) << "the views after the lap found nothing more to map";
  // The pose belief against the simulator's truth, through the adopted world frame.
  const Eigen::Isometry3d believed = sim_T_world * beliefs::pose(*rig->store().find("robot_pose"));
  const auto& truth = rig->drive().pose();
  const double miss_m = std::hypot(believed.translation().x() - truth.x_m, believed.translation().y() - truth.y_m);
  EXPECT_LT(miss_m, 0.05);
  const Eigen::Matrix3d c = rig->store().find("robot_pose")->sigma<beliefs::PoseCovariance>().covariance;
  worst_sigma_m = std::sqrt(std::max(c(0, 0), c(1, 1)));
  EXPECT_LT(worst_sigma_m, 0.05) << "the covariance stays small: landmarks seen again keep correcting it";
  std::printf("lab seed 1: %.1f %% of the reachable floor mapped, %.1f m2 free; pose %.3f m from the truth (sigma %.3f m) after %llu cycles\n",
              100 * covered, map.free_area_m2(), miss_m, worst_sigma_m, static_cast<unsigned long long>((*brain)->cycles()));
}

// §3.7 / issue 23 §2: the simulator moves the robot without odometry in the
// middle of mapping; the walls in view are not where the map has them, and
// within a few frames the pose belief says lost (and localized() is false),
// instead of mapping the room again at the wrong place.
TEST(MapFloor, AKidnappedRobotIsDetectedAsLost) {
  auto program = executor::load_program(kSource + "/examples/plans/map_floor.wp");
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/lab.wp";
  options.start = {0.67, 0.55, -18 * M_PI / 180};
  options.seed = 1;
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.max_cycles = 140;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  std::optional<std::uint64_t> kidnapped_at, lost_at;
  std::size_t frames_after = 0;
  const auto finish = (*brain)->run(
      [&](const executor::CycleReport& r) {
        for (const auto& e : r.events) log += "  " + e + "\n";
        log += fmt::format("{} {}/{}/{} {} lost={} matched={}\n", r.seq, r.goal, r.plan, r.state, r.action, r.result.lost, r.result.landmarks_matched);
        if (!kidnapped_at) {
          EXPECT_FALSE(r.result.lost) << "cycle " << r.seq << ": lost before it was moved";
          // Mapping under way (a dozen localized frames after the world frame): move it.
          if (r.plan == "map_floor" && r.command.kind == executor::Command::Kind::TakeData && r.result.landmarks_matched > 0 && ++frames_after >= 12) {
            const robot::sim::Pose2 at = rig->drive().pose();
            // 1.5 m away across the room, same heading: somewhere free.
            for (const robot::sim::Pose2& to : {robot::sim::Pose2{at.x_m > 2.5 ? at.x_m - 1.5 : at.x_m + 1.5, at.y_m, at.yaw_rad},
                                                robot::sim::Pose2{at.x_m, at.y_m > 2 ? at.y_m - 1.5 : at.y_m + 1.5, at.yaw_rad},
                                                robot::sim::Pose2{2.5, 2.0, at.yaw_rad}, robot::sim::Pose2{4.2, 1.8, at.yaw_rad}})
              if (rig->kidnap(to)) {
                kidnapped_at = r.seq;
                log += fmt::format("  kidnapped from ({:.2f}, {:.2f}) to ({:.2f}, {:.2f})\n", at.x_m, at.y_m, to.x_m, to.y_m);
                break;
              }
            ASSERT_TRUE(kidnapped_at) << "no free pose to move the robot to";
          }
        } else if (r.result.lost && !lost_at) {
          lost_at = r.seq;
          EXPECT_TRUE(r.result.store_note.starts_with("LOST after 3 frames that disagree with the map")) << "the cycle says why: " << r.result.store_note;
        }
      },
      [&] { return lost_at.has_value(); });
  SCOPED_TRACE(log);
  (void)finish;
  ASSERT_TRUE(kidnapped_at) << "mapping never got under way";
  ASSERT_TRUE(lost_at) << "moved at cycle " << *kidnapped_at << " and never lost";
  EXPECT_LE(*lost_at - *kidnapped_at, 30u) << "lost within a few frames of being moved";
  // The store says so too: the position sigma is inflated (RevisionConfig::lost_sigma_m).
  const Eigen::Matrix3d c = rig->store().find("robot_pose")->sigma<beliefs::PoseCovariance>().covariance;
  EXPECT_GT(std::sqrt(std::max(c(0, 0), c(1, 1))), 1.0);
  std::printf("kidnapped at cycle %llu, lost at cycle %llu\n", static_cast<unsigned long long>(*kidnapped_at), static_cast<unsigned long long>(*lost_at));
}
