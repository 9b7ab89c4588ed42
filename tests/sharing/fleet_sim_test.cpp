// Fleet sharing, scenario 1 (thesis §5.5.1), in the simulator: robot A finds
// its world frame in a textured room (examples/fleet/worlds/fleet_room.wp)
// and keeps its image (belief 11); robot B, from other seeded poses, scores
// the corners it finds against A's image with Eq. 5.6. The true corner must
// score highest and be the one accepted; in the room whose two corners look
// alike the decision is ambiguous, never a wrong corner. End to end, B runs
// Find World Frame with A's reference and adopts A's corner.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <set>

#include <fmt/format.h>

#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/frame.hpp"
#include "wpca/robot/robot.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/sensor/source.hpp"
#include "wpca/sharing/matching.hpp"

namespace {
using namespace wpca;

const std::string kSource = WPCA_SOURCE_DIR;
const std::string kFleetWorlds = kSource + "/examples/fleet/worlds/fleet_room.wp";

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// The whole robot in this process (make_robot's embedded robot, no DDS).
Expected<std::unique_ptr<wpca::robot::Robot>> embedded_robot(const lang::Program& program, const embedded::RigOptions& options) {
  wpca::robot::RobotConfig config;
  config.embedded = wpca::robot::EmbeddedConfig{&program, options};
  return wpca::robot::make_robot(std::move(config));
}

// Which room corner (index into World::room_corners()) a frame's origin is on; -1: none within 15 cm.
int corner_at(const robot::sim::World& world, const Eigen::Vector3d& origin) {
  const auto corners = world.room_corners();
  for (std::size_t i = 0; i < corners.size(); ++i)
    if ((corners[i].position - origin).norm() < 0.15) return static_cast<int>(i);
  return -1;
}

// Robot A: Find World Frame from a seeded start; its belief 11 and where its world frame lies.
struct RobotA {
  sharing::CornerImage reference;
  Eigen::Isometry3d sim_T_world = Eigen::Isometry3d::Identity();
  int corner = -1;
};

void run_robot_a(const std::string& world_name, std::size_t start_index, RobotA& a) {
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  ASSERT_TRUE(program) << program.error().message;
  auto world = robot::sim::World::load(kFleetWorlds, world_name);
  ASSERT_TRUE(world) << world.error().message;
  const auto starts = sensor::random_poses(*world, 10, 2026);
  ASSERT_GT(starts.size(), start_index);
  embedded::RigOptions options;
  options.world_path = kFleetWorlds;
  options.world_name = world_name;
  options.start = starts[start_index];
  options.seed = 100 + start_index;
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.max_cycles = 300;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  ASSERT_EQ((*brain)->run(), executor::Finish::Terminated) << (*brain)->why();
  ASSERT_TRUE(rig->world_frame_in_sim(a.sim_T_world));
  a.corner = corner_at(*world, a.sim_T_world.translation());
  ASSERT_GE(a.corner, 0) << "A's world frame is on no room corner";

  // Belief 11 holds the 22-value layout: camera_T_world = robot_T_camera⁻¹ · robot_T_world at adoption.
  const auto* image = rig->store().find("world_frame_image");
  ASSERT_NE(image, nullptr);
  ASSERT_EQ(image->flat_value().size(), sharing::kCornerImageValues);
  const auto frames = rig->store().ids_of(beliefs::BeliefType::WorldFrame);
  ASSERT_EQ(frames.size(), 1u);
  const Eigen::Isometry3d robot_T_world = beliefs::pose(*rig->store().find(frames[0]));
  const Eigen::Isometry3d mount = beliefs::pose(*rig->store().find("camera_pose"));
  auto reference = sharing::corner_image_from_belief(*image);
  ASSERT_TRUE(reference) << reference.error().message;
  EXPECT_TRUE(reference->camera_T_world.matrix().isApprox((mount.inverse() * robot_T_world).matrix(), 1e-9));
  EXPECT_EQ(reference->fx, robot::CameraIntrinsics::kinect_v2().fx);
  a.reference = std::move(*reference);
}

// Robot B looks at each room corner from a seeded pose (1.6-2.6 m away, up to
// 25° off the corner's bisector, heading off by up to 8°) until perception
// finds the corner there as a world frame candidate; what it found.
struct Candidate {
  int corner = -1;
  sharing::CornerImage image;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // where B's frame puts the corner (simulator frame as odometry)
};

std::vector<Candidate> look_at_corners(const robot::sim::World& world, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> distance(1.6, 2.6), off(-25.0, 25.0), heading(-8.0, 8.0);
  robot::sim::KinectNoise noise;
  const robot::sim::KinectSimulator kinect(world, robot::CameraIntrinsics::kinect_v2(), robot::kinect_mount(), noise);
  std::vector<Candidate> found;
  const auto corners = world.room_corners();
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const auto& c = corners[k];
    const Eigen::Vector3d bisector = (c.x_axis + c.y_axis).normalized();
    for (int attempt = 0; attempt < 8; ++attempt) {
      const double a = off(rng) * M_PI / 180.0;
      const Eigen::Vector3d dir = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * bisector;
      const Eigen::Vector3d at = c.position + distance(rng) * dir;
      const Eigen::Vector3d look = Eigen::AngleAxisd(heading(rng) * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * (-dir);
      robot::sim::Pose2 pose{at.x(), at.y(), std::atan2(-look.x(), look.y())};  // forward = (-sin yaw, cos yaw)
      if (world.collides({pose.x_m, pose.y_m}, 0.2)) continue;
      const Eigen::Isometry3d truth = pose.isometry();
      const robot::DepthFrame frame = kinect.render(truth, seed * 1000003 + k * 16 + static_cast<std::uint64_t>(attempt), 0.0);
      const wp::WpSet wps = perception::perceive(frame);
      if (!wps.world_frame) continue;
      const Eigen::Vector3d origin = truth * wps.world_frame->robot_T_world.translation();
      if (corner_at(world, origin) != static_cast<int>(k)) continue;
      Candidate cand;
      cand.corner = static_cast<int>(k);
      cand.position_m = origin;
      cand.image.width = frame.camera.width;
      cand.image.height = frame.camera.height;
      cand.image.rgb = frame.rgb;
      cand.image.fx = frame.camera.fx;
      cand.image.fy = frame.camera.fy;
      cand.image.cx = frame.camera.cx;
      cand.image.cy = frame.camera.cy;
      cand.image.camera_T_world = frame.robot_T_camera.inverse() * wps.world_frame->robot_T_world;
      found.push_back(std::move(cand));
      break;
    }
  }
  return found;
}

struct Scores {
  double true_score = NAN, best_wrong = NAN;
  sharing::CornerMatcher::Decision decision;
  int accepted_room_corner = -1;  // the room corner of the accepted matcher corner
  int best_room_corner = -1, second_room_corner = -1;  // the room corners of the decision's best and second (-1: none)
  std::string line;
};

Scores score_candidates(const sharing::CornerImage& reference, int true_corner, const std::vector<Candidate>& candidates) {
  Scores s;
  auto patch = sharing::corner_patch(reference);
  if (!patch) {
    s.line = patch.error().message;
    return s;
  }
  auto matcher = sharing::CornerMatcher::create(*patch);
  if (!matcher) {
    s.line = matcher.error().message;
    return s;
  }
  std::vector<int> room_corner_of;  // matcher corner -> room corner
  for (const auto& c : candidates) {
    auto p = sharing::corner_patch(c.image);
    if (!p) continue;
    const auto scored = matcher->add(*p, c.position_m);
    if (static_cast<std::size_t>(scored.corner) >= room_corner_of.size()) room_corner_of.push_back(c.corner);
    s.line += fmt::format(" corner({:.0f},{:.0f})={:.3f}", c.position_m.x(), c.position_m.y(), scored.score);
    if (c.corner == true_corner)
      s.true_score = scored.score;
    else if (std::isfinite(scored.score) && !(s.best_wrong >= scored.score))
      s.best_wrong = scored.score;
  }
  s.decision = matcher->decision();
  const auto room_corner = [&](int matcher_corner) {
    return matcher_corner >= 0 && static_cast<std::size_t>(matcher_corner) < room_corner_of.size() ? room_corner_of[static_cast<std::size_t>(matcher_corner)]
                                                                                                 : -1;
  };
  s.best_room_corner = room_corner(s.decision.best);
  s.second_room_corner = room_corner(s.decision.second);
  if (s.decision.kind == sharing::CornerMatcher::Decision::Kind::Accepted) s.accepted_room_corner = room_corner_of.at(static_cast<std::size_t>(s.decision.best));
  return s;
}

TEST(FleetMatching, TheTrueCornerScoresHighestAndIsAcceptedInNineOfTenSeeds) {
  auto world = robot::sim::World::load(kFleetWorlds, "fleet_room");
  ASSERT_TRUE(world);
  int correct = 0, wrong_accepted = 0;
  double min_true = 1.0, max_wrong = -1.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    // Seed k: A starts from the k-th seeded pose (so A's corner varies), B looks around with seed k.
    RobotA a;
    ASSERT_NO_FATAL_FAILURE(run_robot_a("fleet_room", static_cast<std::size_t>(seed - 1), a));
    const auto candidates = look_at_corners(*world, seed);
    const Scores s = score_candidates(a.reference, a.corner, candidates);
    const std::string line = fmt::format("seed {}: A's corner {}; true {:.3f}, best wrong {:.3f}; {}; candidates:{}", seed, a.corner, s.true_score,
                                         s.best_wrong, s.decision.describe(), s.line);
    std::cout << line << "\n";
    RecordProperty(fmt::format("seed_{}", seed), line);
    EXPECT_GE(candidates.size(), 3u) << line;
    if (s.accepted_room_corner == a.corner) ++correct;
    if (s.accepted_room_corner >= 0 && s.accepted_room_corner != a.corner) ++wrong_accepted;
    if (std::isfinite(s.true_score)) min_true = std::min(min_true, s.true_score);
    if (std::isfinite(s.best_wrong)) max_wrong = std::max(max_wrong, s.best_wrong);
  }
  std::cout << fmt::format("fleet_room: accepted A's corner in {} of 10 seeds; true corner >= {:.3f}, wrong corners <= {:.3f}\n", correct, min_true,
                           max_wrong);
  RecordProperty("correct_of_10", correct);
  EXPECT_GE(correct, 9);
  EXPECT_EQ(wrong_accepted, 0);
  // Thesis §5.5.1: 0.85 / 0.90 for the true corner, 0.36-0.46 for wrong ones.
  EXPECT_GE(min_true, 0.75);
  EXPECT_LE(max_wrong, 0.5);
}

TEST(FleetMatching, CornersThatLookAlikeAreAmbiguousNeverAWrongCorner) {
  auto world = robot::sim::World::load(kFleetWorlds, "fleet_twins");
  ASSERT_TRUE(world) << world.error().message;
  const auto corners = world->room_corners();
  // A's world frame: the twin corner at (0,0), seen as A would adopt it.
  int twin = -1, other_twin = -1;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    if (corners[i].position.head<2>().norm() < 1e-6) twin = static_cast<int>(i);
    if ((corners[i].position.head<2>() - Eigen::Vector2d(6, 5)).norm() < 1e-6) other_twin = static_cast<int>(i);
  }
  ASSERT_GE(twin, 0);
  ASSERT_GE(other_twin, 0);
  int ambiguous = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const auto a_views = look_at_corners(*world, 500 + seed);
    const Candidate* a_view = nullptr;
    for (const auto& c : a_views)
      if (c.corner == twin) a_view = &c;
    ASSERT_NE(a_view, nullptr) << "A found no world frame at (0,0)";
    const Scores s = score_candidates(a_view->image, twin, look_at_corners(*world, seed));
    const std::string line = fmt::format("seed {}: twin {:.3f}, best other {:.3f}; {}; candidates:{}", seed, s.true_score, s.best_wrong,
                                         s.decision.describe(), s.line);
    std::cout << line << "\n";
    RecordProperty(fmt::format("seed_{}", seed), line);
    EXPECT_NE(s.decision.kind, sharing::CornerMatcher::Decision::Kind::Accepted) << line;
    if (s.decision.kind == sharing::CornerMatcher::Decision::Kind::Ambiguous) {
      ++ambiguous;
      // The two alike are the two twins: the best and the second are the
      // room corners at (0,0) and (6,5), in either order.
      EXPECT_NE(s.decision.describe().find("ambiguous"), std::string::npos);
      const std::set<int> alike{s.best_room_corner, s.second_room_corner};
      EXPECT_EQ(alike, (std::set<int>{twin, other_twin})) << "best is room corner " << s.best_room_corner << ", second " << s.second_room_corner
                                                          << "; the twins are " << twin << " and " << other_twin << "; " << line;
    }
  }
  EXPECT_GE(ambiguous, 4);
}

TEST(FleetMatching, RobotBRunsFindWorldFrameWithAsReferenceAndAdoptsAsCorner) {
  RobotA a;
  ASSERT_NO_FATAL_FAILURE(run_robot_a("fleet_room", 0, a));
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  ASSERT_TRUE(program) << program.error().message;
  auto world = robot::sim::World::load(kFleetWorlds, "fleet_room");
  ASSERT_TRUE(world);
  const auto starts = sensor::random_poses(*world, 10, 7);  // B's own start poses
  for (std::size_t b = 0; b < 3; ++b) {
    SCOPED_TRACE(fmt::format("robot B start {}", b));
    embedded::RigOptions options;
    options.world_path = kFleetWorlds;
    options.world_name = "fleet_room";
    options.robot_id = "robot_b";
    options.start = starts.at(b);
    options.seed = 700 + b;
    auto bot = embedded_robot(program->program, options);
    ASSERT_TRUE(bot) << bot.error().message;
    embedded::SimRig* rig = (*bot)->embedded();
    executor::ExecutorOptions eo;
    eo.max_cycles = 400;
    eo.fleet_reference = executor::ExecutorOptions::FleetReference{a.reference, {}, {}};
    auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
    ASSERT_TRUE(brain) << brain.error().message;
    std::string log;
    const auto finish = (*brain)->run([&](const executor::CycleReport& r) {
      log += fmt::format("{} {}/{} {}{}\n", r.seq, r.plan, r.state, r.action, r.match.empty() ? "" : " | " + r.match);
    });
    SCOPED_TRACE(log);
    std::cout << fmt::format("B start {}: {} after {} cycles; {}\n", b, executor::finish_name(finish), (*brain)->cycles(),
                             (*brain)->match_decision().describe());
    ASSERT_EQ(finish, executor::Finish::Terminated) << (*brain)->why();
    EXPECT_EQ((*brain)->match_decision().kind, sharing::CornerMatcher::Decision::Kind::Accepted);
    Eigen::Isometry3d sim_T_world;
    ASSERT_TRUE(rig->world_frame_in_sim(sim_T_world));
    // B's world frame is A's: the same corner, the same axes (through the simulator's truth).
    EXPECT_EQ(corner_at(*world, sim_T_world.translation()), a.corner);
    EXPECT_LT((sim_T_world.translation() - a.sim_T_world.translation()).norm(), 0.05);
    for (int axis = 0; axis < 3; ++axis) EXPECT_LT(angle_deg(sim_T_world.linear().col(axis), a.sim_T_world.linear().col(axis)), 2.0) << "axis " << axis;
  }
}

}  // namespace
