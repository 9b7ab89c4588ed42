// Fleet sharing, scenario 1 (thesis §5.5.1), in the simulator: robot A finds
// its world frame in a textured room (examples/fleet/worlds/fleet_room.wp)
// and keeps its image (belief 11); robot B, from other seeded poses, scores
// the corners it finds against A's image with Eq. 5.6. The true corner must
// score highest and be the one accepted; in the room whose two corners look
// alike the decision is ambiguous, never a wrong corner. End to end, B runs
// Find World Frame with A's reference and adopts A's corner.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <iostream>
#include <random>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "wpca/beliefs/store.hpp"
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

// Issue 22 §2, on the stores of two real runs: robots alpha and bravo run
// Find World Frame in the lab from the same start with different seeds (so
// the same corner, their own noise), then sync every way for 1,000 rounds
// with the identity transform, as `--share` does. The first exchange merges
// what each saw (independent evidence); after it, evidence that comes back
// is its own: no count and no uncertainty changes again, nothing is revised
// (so nothing is fetched back), and no belief ends surer than the surer of
// the two stores, nor counts more frames than both stores together saw.
struct RealStore {
  std::unique_ptr<beliefs::BeliefStore> store;
  Eigen::Isometry3d sim_T_world = Eigen::Isometry3d::Identity();
};

void run_find_world_frame(const std::string& robot_id, std::uint64_t seed, RealStore& out) {
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/lab.wp";
  options.robot_id = robot_id;
  options.start = {1.8, 2.0, 0.0};
  options.seed = seed;
  auto bot = embedded_robot(program->program, options);
  ASSERT_TRUE(bot) << bot.error().message;
  embedded::SimRig* rig = (*bot)->embedded();
  executor::ExecutorOptions eo;
  eo.max_cycles = 300;
  auto brain = executor::Executor::create(program->plans, *(*bot)->ports(), eo);
  ASSERT_TRUE(brain) << brain.error().message;
  ASSERT_EQ((*brain)->run(), executor::Finish::Terminated) << (*brain)->why();
  ASSERT_TRUE(rig->world_frame_in_sim(out.sim_T_world));
  out.store = std::make_unique<beliefs::BeliefStore>(robot_id);
  auto restored = out.store->restore(rig->store().all(), rig->store().state(), rig->store().adopted());
  ASSERT_TRUE(restored) << restored.error().message;
}

struct EvidenceTotals {
  std::uint64_t observations = 0;  // over the world-frame planes, lines, points and cylinders
  double min_plane_sigma_m = std::numeric_limits<double>::infinity();
};
EvidenceTotals totals(const beliefs::BeliefStore& s) {
  EvidenceTotals t;
  for (const auto& b : s.all()) {
    using T = beliefs::BeliefType;
    if (b.frame != beliefs::Frame::World || !(b.type == T::Plane || b.type == T::Line || b.type == T::Point || b.type == T::Cylinder)) continue;
    t.observations += b.observations;
    if (b.type == T::Plane) t.min_plane_sigma_m = std::min(t.min_plane_sigma_m, b.sigma<beliefs::PlaneSigma>().offset_m);
  }
  return t;
}

// The world-frame landmarks of a store: what robots share.
std::vector<const beliefs::Belief*> landmarks(const beliefs::BeliefStore& s) {
  std::vector<const beliefs::Belief*> out;
  using T = beliefs::BeliefType;
  for (const auto id : s.ids_of(T::Plane)) out.push_back(s.find(id));
  for (const auto id : s.ids_of(T::Line)) out.push_back(s.find(id));
  for (const auto id : s.ids_of(T::Point)) out.push_back(s.find(id));
  for (const auto id : s.ids_of(T::Cylinder)) out.push_back(s.find(id));
  std::erase_if(out, [](const beliefs::Belief* b) { return b->frame != beliefs::Frame::World; });
  return out;
}
std::size_t count_of(const std::vector<const beliefs::Belief*>& set, beliefs::BeliefType type) {
  return static_cast<std::size_t>(std::count_if(set.begin(), set.end(), [&](const beliefs::Belief* b) { return b->type == type; }));
}
// The landmark of `set` of b's type nearest to b within Ψ's thresholds
// (10°, 0.10 m: RevisionConfig's defaults), or none.
const beliefs::Belief* closest_within_psi(const beliefs::Belief& b, const std::vector<const beliefs::Belief*>& set) {
  constexpr double kMaxDeg = 10.0, kMaxM = 0.10;
  auto deg = [](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {  // between two directions, either sign
    return std::acos(std::clamp(std::abs(u.normalized().dot(v.normalized())), 0.0, 1.0)) * 180.0 / M_PI;
  };
  const beliefs::Belief* best = nullptr;
  double best_m = kMaxM;
  for (const beliefs::Belief* r : set) {
    if (r->type != b.type) continue;
    double m = std::numeric_limits<double>::infinity(), angle = 0.0;
    switch (b.type) {
      case beliefs::BeliefType::Plane: {
        const auto p = b.as<beliefs::PlaneValue>(), q = r->as<beliefs::PlaneValue>();
        if (p.normal.dot(q.normal) <= 0) continue;  // facing the other way: the other side of a wall
        angle = deg(p.normal, q.normal);
        m = std::abs(p.offset_m - q.offset_m);
        break;
      }
      case beliefs::BeliefType::Line: {
        const auto p = b.as<beliefs::LineValue>(), q = r->as<beliefs::LineValue>();
        angle = deg(p.direction, q.direction);
        const Eigen::Vector3d d = p.point - q.point;
        m = (d - d.dot(q.direction.normalized()) * q.direction.normalized()).norm();
        break;
      }
      case beliefs::BeliefType::Point: m = (b.as<beliefs::PointValue>().position - r->as<beliefs::PointValue>().position).norm(); break;
      case beliefs::BeliefType::Cylinder: {
        const auto p = b.as<beliefs::CylinderValue>(), q = r->as<beliefs::CylinderValue>();
        angle = deg(p.axis, q.axis);
        const Eigen::Vector3d d = p.axis_point - q.axis_point;
        m = (d - d.dot(q.axis.normalized()) * q.axis.normalized()).norm();
        break;
      }
      default: continue;
    }
    if (angle < kMaxDeg && m < best_m) best = r, best_m = m;
  }
  return best;
}

TEST(FleetEvidence, AThousandResyncsOfTwoRealStoresCountEveryFrameOnce) {
  RealStore alpha, bravo;
  ASSERT_NO_FATAL_FAILURE(run_find_world_frame("alpha", 1, alpha));
  ASSERT_NO_FATAL_FAILURE(run_find_world_frame("bravo", 2, bravo));
  ASSERT_LT((alpha.sim_T_world.translation() - bravo.sim_T_world.translation()).norm(), 0.05) << "the two runs chose different corners";
  const EvidenceTotals a0 = totals(*alpha.store), b0 = totals(*bravo.store);
  // What each store is with the other's evidence taken once, as independent
  // frames (the most certain an honest merge can be): the bound below.
  auto once = [](const beliefs::BeliefStore& own, const beliefs::BeliefStore& other, const beliefs::Adoption& how) {
    auto copy = std::make_unique<beliefs::BeliefStore>(own.robot_id());
    if (auto ok = copy->restore(own.all(), own.state(), own.adopted()); !ok) throw std::runtime_error(ok.error().message);
    if (auto r = copy->adopt(other.snapshot(), how); !r) throw std::runtime_error(r.error().message);
    return copy;
  };
  ASSERT_GT(a0.observations, 0u);
  ASSERT_GT(b0.observations, 0u);
  beliefs::Adoption from_alpha, from_bravo;
  from_alpha.source_robot = "alpha";
  from_bravo.source_robot = "bravo";
  from_alpha.transform_sigma_m = from_bravo.transform_sigma_m = 0.02;  // SyncOptions' defaults: one world frame
  from_alpha.transform_sigma_rad = from_bravo.transform_sigma_rad = 0.035;
  const auto once_alpha = once(*alpha.store, *bravo.store, from_bravo), once_bravo = once(*bravo.store, *alpha.store, from_alpha);

  auto sync = [&](int round, std::size_t& changed) {
    auto into_alpha = alpha.store->adopt(bravo.store->snapshot(), from_bravo);
    ASSERT_TRUE(into_alpha) << "round " << round << ": " << into_alpha.error().message;
    auto into_bravo = bravo.store->adopt(alpha.store->snapshot(), from_alpha);
    ASSERT_TRUE(into_bravo) << "round " << round << ": " << into_bravo.error().message;
    changed = into_alpha->changes.changes.size() + into_bravo->changes.changes.size();
  };
  // The first exchanges: each takes the other's frames, then the echoes settle.
  int settled_after = -1;
  for (int round = 1; round <= 5 && settled_after < 0; ++round) {
    std::size_t changed = 0;
    ASSERT_NO_FATAL_FAILURE(sync(round, changed));
    if (round > 1 && changed == 0) settled_after = round;
  }
  ASSERT_GT(settled_after, 0) << "the stores still change each other after 5 syncs";
  const auto alpha_settled = alpha.store->snapshot(), bravo_settled = bravo.store->snapshot();
  const EvidenceTotals a1 = totals(*alpha.store), b1 = totals(*bravo.store);
  // Every frame counted at most once; no belief surer than with the other's
  // evidence taken once (the echoes added no certainty).
  EXPECT_LE(a1.observations, a0.observations + b0.observations);
  EXPECT_LE(b1.observations, a0.observations + b0.observations);
  EXPECT_GT(a1.observations, a0.observations) << "alpha took nothing of bravo's";
  EXPECT_GT(b1.observations, b0.observations) << "bravo took nothing of alpha's";
  for (const auto& [settled, bound] : {std::pair{alpha.store.get(), once_alpha.get()}, std::pair{bravo.store.get(), once_bravo.get()}}) {
    std::size_t compared = 0;
    for (const auto& b : settled->all()) {
      const beliefs::Belief* ref = bound->find(b.id);
      if (!ref || ref->type != b.type || b.type != beliefs::BeliefType::Plane) continue;
      ++compared;
      EXPECT_GE(b.sigma<beliefs::PlaneSigma>().offset_m, ref->sigma<beliefs::PlaneSigma>().offset_m - 1e-12) << settled->robot_id() << " plane " << b.id;
      EXPECT_LE(b.observations, ref->observations) << settled->robot_id() << " plane " << b.id;
    }
    EXPECT_GT(compared, 0u);
  }

  for (int round = 0; round < 1000; ++round) {
    std::size_t changed = 0;
    ASSERT_NO_FATAL_FAILURE(sync(round, changed));
    ASSERT_EQ(changed, 0u) << "resync " << round << " after settling changed beliefs";
  }
  EXPECT_TRUE(alpha.store->snapshot() == alpha_settled) << "1,000 resyncs changed alpha's store";
  EXPECT_TRUE(bravo.store->snapshot() == bravo_settled) << "1,000 resyncs changed bravo's store";
  std::cout << fmt::format("settled after {} syncs; observations alpha {} -> {}, bravo {} -> {}\n", settled_after, a0.observations,
                           a1.observations, b0.observations, b1.observations);
}

// The same with three robots in a ring (alpha -> bravo -> charlie ->
// alpha): bravo's beliefs reach alpha through charlie, who keeps their
// origins (contributors), so alpha recognises its own and bravo's evidence
// there. The ring settles, 100 rounds after that change nothing, and each
// store ends as one robot that saw all three runs' data would be.
TEST(FleetEvidence, ARingOfThreeRealStoresSettlesAndCountsEveryFrameOnce) {
  RealStore stores[3];
  const char* names[3] = {"alpha", "bravo", "charlie"};
  for (int i = 0; i < 3; ++i) ASSERT_NO_FATAL_FAILURE(run_find_world_frame(names[i], static_cast<std::uint64_t>(i + 1), stores[i]));
  std::uint64_t all = 0;
  for (const auto& s : stores) {
    ASSERT_LT((s.sim_T_world.translation() - stores[0].sim_T_world.translation()).norm(), 0.05) << "the runs chose different corners";
    all += totals(*s.store).observations;
  }
  auto from = [&](int i) {
    beliefs::Adoption how;
    how.source_robot = names[i];
    how.transform_sigma_m = 0.02;
    how.transform_sigma_rad = 0.035;
    return how;
  };
  std::vector<beliefs::BeliefStore> ring_start;  // each robot's own store, before any exchange
  for (const auto& s : stores) ring_start.push_back(*s.store);
  auto round_trip = [&]() {  // one round: bravo <- alpha, charlie <- bravo, alpha <- charlie
    std::size_t changed = 0;
    for (int i = 0; i < 3; ++i) {
      const int to = (i + 1) % 3;
      auto r = stores[to].store->adopt(stores[i].store->snapshot(), from(i));
      if (!r) throw std::runtime_error(r.error().message);
      changed += r->changes.changes.size();
    }
    return changed;
  };
  int settled_after = -1;
  for (int round = 1; round <= 10 && settled_after < 0; ++round)
    if (round_trip() == 0) settled_after = round;
  ASSERT_GT(settled_after, 0) << "the ring still changes after 10 rounds";
  std::vector<std::vector<beliefs::Belief>> settled;
  for (const auto& s : stores) {
    settled.push_back(s.store->snapshot());
    EXPECT_LE(totals(*s.store).observations, all) << s.store->robot_id() << " counts some frame twice";
  }
  for (int round = 0; round < 100; ++round) ASSERT_EQ(round_trip(), 0u) << "round " << round << " after settling changed beliefs";
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(stores[i].store->snapshot() == settled[static_cast<std::size_t>(i)]) << names[i];
  std::cout << fmt::format("the ring settled after {} rounds\n", settled_after);

  // Against one robot that saw all the data: each robot's own store with
  // the other two's evidence taken once, straight from them (independent
  // frames: the most certain an honest merge can be; each robot's own frames
  // are the surest to it, the others' carry the transform's sigma). Every
  // ring store ends with as many landmarks as its reference, each within
  // Ψ's thresholds of the reference's, and none surer than it.
  for (int i = 0; i < 3; ++i) {
    const auto& s = stores[i];
    SCOPED_TRACE(s.store->robot_id());
    beliefs::BeliefStore all_seen = ring_start[static_cast<std::size_t>(i)];
    for (int k = 1; k < 3; ++k) {
      const int other = (i + k) % 3;
      ASSERT_TRUE(all_seen.adopt(ring_start[static_cast<std::size_t>(other)].snapshot(), from(other)));
    }
    const auto reference = landmarks(all_seen);
    const auto ring = landmarks(*s.store);
    for (const auto type : {beliefs::BeliefType::Plane, beliefs::BeliefType::Line, beliefs::BeliefType::Point, beliefs::BeliefType::Cylinder})
      EXPECT_EQ(count_of(ring, type), count_of(reference, type)) << beliefs::type_name(type) << "s";
    for (const auto* b : ring) {
      const beliefs::Belief* match = closest_within_psi(*b, reference);
      ASSERT_NE(match, nullptr) << s.store->robot_id() << "'s " << beliefs::type_name(b->type) << " " << b->id
                                << " is not within 10 deg and 0.10 m of any landmark of the robot that saw everything";
      const auto& sigma = b->flat_sigma();
      const auto& bound = match->flat_sigma();
      ASSERT_EQ(sigma.size(), bound.size());
      for (std::size_t k = 0; k < sigma.size(); ++k)
        EXPECT_GE(sigma[k], bound[k] - 1e-12) << s.store->robot_id() << "'s " << beliefs::type_name(b->type) << " " << b->id
                                              << " is surer than the robot that saw everything (sigma " << k << ")";
      EXPECT_LE(b->observations, match->observations) << beliefs::type_name(b->type) << " " << b->id;
    }
  }
}

}  // namespace
