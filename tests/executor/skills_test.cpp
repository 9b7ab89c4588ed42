// The standard skills over a SkillContext (services/executor/src/skills.cpp),
// without an executor: a hand-made BeliefView (the store's frame, with a
// robot pose) and percept, each skill invoked through the registry as the
// executor invokes it. Issue 21 §2: targets (planes, cylinders, points,
// corners), queries over the beliefs, depth-only obstacle_ahead and bumped.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "context.hpp"  // services/executor/src: SkillContext, bind_standard_skills
#include "wpca/beliefs/belief_values.hpp"
#include "wpca/wplang/skill_registry.hpp"

namespace {
using namespace wpca;
using beliefs::Belief;
using beliefs::BeliefId;
using executor::Command;
using Kind = executor::Command::Kind;
using lang::skill::BeliefRef;
using lang::skill::Length;
using lang::skill::QueryRef;
using lang::skill::TargetRef;
using lang::skill::Value;

constexpr double kTol = 1e-6;
constexpr double kPi = 3.14159265358979323846;

// The robot at (1, 2) in the store's frame, turned 90° counter-clockwise:
// its +Y (forward) is the store's -X, its +X (right) the store's +Y. A
// point at robot (x, y) is at store (1 - y, 2 + x).
const Eigen::Isometry3d kStoreTRobot = [] {
  Eigen::Isometry3d T(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  T.translation() = Eigen::Vector3d(1, 2, 0);
  return T;
}();
Eigen::Vector3d in_store(double x, double y, double z) { return kStoreTRobot * Eigen::Vector3d(x, y, z); }

Belief pose_belief(const Eigen::Isometry3d& store_T_robot) {
  Belief b;
  b.id = 1;
  b.name = "robot_pose";
  b.set(beliefs::PoseValue{store_T_robot});
  return b;
}
Belief cylinder(BeliefId id, std::string name, const Eigen::Vector3d& axis_point, double radius) {
  Belief b;
  b.id = id;
  b.name = std::move(name);
  b.set(beliefs::CylinderValue{axis_point, Eigen::Vector3d::UnitZ(), radius, 2.0, 500.0});
  b.set_sigma(beliefs::CylinderSigma{0.01, 0.01});
  b.observations = 3;
  return b;
}
Belief point(BeliefId id, std::string name, const Eigen::Vector3d& at) {
  Belief b;
  b.id = id;
  b.name = std::move(name);
  b.set(beliefs::PointValue{at, 0.0});
  b.set_sigma(beliefs::PositionSigma{0.5});
  return b;
}
Belief corner(BeliefId id, const Eigen::Vector3d& at) {
  Belief b;
  b.id = id;
  b.set(beliefs::CornerValue{at, 1.0});
  return b;
}
Belief plane(BeliefId id, std::string name, const Eigen::Vector3d& normal, double offset, const Eigen::Vector3d& centroid) {
  Belief b;
  b.id = id;
  b.name = std::move(name);
  b.set(beliefs::PlaneValue{normal, offset, centroid, 4.0});
  return b;
}
Belief fact(BeliefId id, std::string name, double value) {
  Belief b;
  b.id = id;
  b.name = std::move(name);
  b.set(beliefs::FactValue{value});
  return b;
}

class Skills : public ::testing::Test {
 protected:
  void SetUp() override {
    view.upsert(pose_belief(kStoreTRobot));
    view.upsert(fact(9, "floor", 0.0));
    // Thin pillar straight ahead, 3 m to its axis; thick pillar to the right, 3.2 m.
    view.upsert(cylinder(20, "pillar_a", in_store(0, 3, 1), 0.25));
    view.upsert(cylinder(21, "pillar_b", in_store(3.2, 0, 0.5), 0.4));
    // A point ahead-left, 45° to the right; one nearly ahead; a corner far ahead.
    view.upsert(point(30, "mark", in_store(2, 2, 0.3)));
    view.upsert(point(31, "ahead", in_store(0.2, 3, 0.7)));
    view.upsert(corner(40, in_store(0.5, 5, 0)));
    // A wall 3.5 m ahead (store x = -2.5, its normal stored away from the
    // robot) and one 2 m to the right (store y = 4, normal towards it).
    view.upsert(plane(50, "front_wall", {-1, 0, 0}, 2.5, {-2.5, 2, 1}));
    view.upsert(plane(51, "side_wall", {0, -1, 0}, -4.0, {1, 4, 1}));
    context.beliefs = &view;
    ASSERT_TRUE(executor::bind_standard_skills(registry, context));
  }

  Expected<Value> call(const std::string& skill, std::vector<Value> args = {}) {
    context.out.clear();
    return registry.invoke(skill, std::span<const Value>(args.data(), args.size()));
  }
  // The cycles an action skill on `target` asks for.
  std::vector<Command> act(const std::string& skill, const std::string& target) {
    auto r = call(skill, {TargetRef{target}});
    EXPECT_TRUE(r) << skill << "(" << target << "): " << (r ? "" : r.error().message);
    return context.out;
  }
  double distance(const std::string& target) {
    auto r = call("distance_to", {TargetRef{target}});
    EXPECT_TRUE(r) << target << ": " << (r ? "" : r.error().message);
    return r ? std::get<Length>(*r).metres : std::nan("");
  }
  Error failure(const std::string& skill, Value arg) {
    auto r = call(skill, {std::move(arg)});
    EXPECT_FALSE(r) << skill;
    return r ? Error{} : r.error();
  }
  std::string nearest(const std::string& query) {
    auto r = call("nearest", {QueryRef{query}});
    EXPECT_TRUE(r) << query << ": " << (r ? "" : r.error().message);
    return r ? std::get<BeliefRef>(*r).name : std::string();
  }

  executor::BeliefView view;
  executor::SkillContext context;
  lang::SkillRegistry registry;
};

void expect_rotate(const std::vector<Command>& out, double radians) {
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::Rotate);
  EXPECT_NEAR(out[0].value, radians, kTol);
}
void expect_translate(const std::vector<Command>& out, double metres) {
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::Translate);
  EXPECT_NEAR(out[0].value, metres, kTol);
}
void expect_go(const std::vector<Command>& out, double radians, double metres) {
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].kind, Kind::Rotate);
  EXPECT_NEAR(out[0].value, radians, kTol);
  EXPECT_EQ(out[1].kind, Kind::Translate);
  EXPECT_NEAR(out[1].value, metres, kTol);
}

TEST_F(Skills, CylinderTargetsInTheRobotFrame) {
  // Ahead: no turn, the surface 3 - 0.25 m away, stop 1.5 m short of it.
  expect_rotate(act("rotate_to", "pillar_a"), 0.0);
  EXPECT_NEAR(distance("pillar_a"), 2.75, kTol);
  expect_translate(act("translate_to", "pillar_a"), 1.25);
  expect_go(act("go_to", "pillar_a"), 0.0, 1.25);
  // To the right: a clockwise quarter turn; translate_to refuses to drive past it.
  expect_rotate(act("rotate_to", "pillar_b"), -kPi / 2);
  EXPECT_NEAR(distance("pillar_b"), 2.8, kTol);
  const Error side = failure("translate_to", TargetRef{"pillar_b"});
  EXPECT_NE(side.message.find("not ahead: rotate_to first"), std::string::npos) << side.message;
  expect_go(act("go_to", "pillar_b"), -kPi / 2, 1.3);
  // By id, as nearest() names it.
  expect_go(act("go_to", "#21"), -kPi / 2, 1.3);
}

TEST_F(Skills, PointAndCornerTargets) {
  // 45° to the right, 2√2 m away (horizontally: the point is 0.3 m up).
  expect_rotate(act("rotate_to", "mark"), -kPi / 4);
  EXPECT_NEAR(distance("mark"), 2 * std::sqrt(2.0), kTol);
  EXPECT_NE(failure("translate_to", TargetRef{"mark"}).message.find("not ahead"), std::string::npos);
  expect_go(act("go_to", "mark"), -kPi / 4, 2 * std::sqrt(2.0) - 1.5);
  // Nearly ahead (3.8°, within the 10° tolerance): straight at it.
  const double ahead = std::hypot(0.2, 3.0);
  expect_rotate(act("rotate_to", "ahead"), std::atan2(-0.2, 3.0));
  expect_translate(act("translate_to", "ahead"), ahead - 1.5);
  // A corner beyond the sensor's range (5.02 m): one wall step, as for planes.
  expect_rotate(act("rotate_to", "#40"), std::atan2(-0.5, 5.0));
  EXPECT_NEAR(distance("#40"), std::hypot(0.5, 5.0), kTol);
  expect_translate(act("translate_to", "#40"), executor::SkillConfig{}.wall_step_m);
  expect_go(act("go_to", "#40"), std::atan2(-0.5, 5.0), executor::SkillConfig{}.wall_step_m);
}

TEST_F(Skills, PlaneBeliefsAreFacedAsPlanesInView) {
  // Ahead, whichever way its normal was stored.
  expect_rotate(act("rotate_to", "front_wall"), 0.0);
  EXPECT_NEAR(distance("front_wall"), 3.5, kTol);
  expect_translate(act("translate_to", "front_wall"), 2.0);
  expect_go(act("go_to", "front_wall"), 0.0, 2.0);
  // To the right: face it, then 2 - 1.5 m.
  expect_rotate(act("rotate_to", "side_wall"), -kPi / 2);
  EXPECT_NEAR(distance("side_wall"), 2.0, kTol);
  expect_translate(act("translate_to", "side_wall"), 0.0);  // parallel to the heading: +Y never meets it
  expect_go(act("go_to", "#51"), -kPi / 2, 0.5);
}

TEST_F(Skills, APlaneInViewBehavesAsBefore) {
  // Percept planes are in the robot frame: the robot pose does not move them.
  wp::WpSet wps;
  wp::Plane floor;
  floor.normal = {0, 0, 1};
  floor.area_m2 = 20;
  wp::Plane wall;
  wall.normal = {0.6, -0.8, 0};
  wall.offset_m = -2.0;
  wall.area_m2 = 3;
  wps.planes = {floor, wall};
  wps.floor = 0;
  context.percept = wps;
  auto largest = call("largest_plane");
  ASSERT_TRUE(largest) << largest.error().message;
  EXPECT_EQ(std::get<lang::skill::PlaneRef>(*largest).name, "percept:1");
  expect_rotate(act("rotate_to", "percept:1"), std::atan2(0.6, 0.8));
  expect_translate(act("translate_to", "percept:1"), 2.0 / 0.8 - 1.5);
  EXPECT_NEAR(distance("percept:1"), 2.0, kTol);
  expect_go(act("go_to", "percept:1"), std::atan2(0.6, 0.8), 0.5);  // faced, it is 2 m ahead
  // Nothing in view: the search turn; no move; no distance.
  expect_rotate(act("rotate_to", ""), executor::SkillConfig{}.search_turn_rad);
  expect_translate(act("translate_to", ""), 0.0);
  EXPECT_NEAR(distance(""), 0.0, kTol);
  expect_rotate(act("go_to", ""), executor::SkillConfig{}.search_turn_rad);
  EXPECT_EQ(failure("rotate_to", TargetRef{"percept:7"}).code, ErrorCode::NotFound);
  EXPECT_EQ(failure("rotate_to", TargetRef{"percept:x"}).code, ErrorCode::NotFound);
}

TEST_F(Skills, WithoutARobotPoseTheStoresFrameIsTheRobots) {
  view.erase(1);
  expect_rotate(act("rotate_to", "pillar_a"), std::atan2(-in_store(0, 3, 1).x(), in_store(0, 3, 1).y()));
  EXPECT_NEAR(distance("pillar_a"), std::hypot(in_store(0, 3, 1).x(), in_store(0, 3, 1).y()) - 0.25, kTol);
}

TEST_F(Skills, UnknownAndUnsupportedTargetsAreErrors) {
  const Error unknown = failure("rotate_to", TargetRef{"nowhere"});
  EXPECT_EQ(unknown.code, ErrorCode::NotFound);
  EXPECT_NE(unknown.message.find("'nowhere'"), std::string::npos) << unknown.message;
  EXPECT_EQ(failure("go_to", TargetRef{"#999"}).code, ErrorCode::NotFound);
  const Error fact = failure("distance_to", TargetRef{"floor"});
  EXPECT_EQ(fact.code, ErrorCode::Unsupported);
  EXPECT_NE(fact.message.find("'floor'"), std::string::npos) << fact.message;
  EXPECT_NE(fact.message.find("plane, cylinder, point or corner"), std::string::npos) << fact.message;
  EXPECT_EQ(failure("translate_to", TargetRef{"robot_pose"}).code, ErrorCode::Unsupported);
  EXPECT_TRUE(context.out.empty());  // a failed action asks for no cycle
}

TEST_F(Skills, QueriesOverTheView) {
  const std::string thin = "O wr R where radius < 0.3 m";
  auto exists = call("exists", {QueryRef{thin}});
  ASSERT_TRUE(exists) << exists.error().message;
  EXPECT_TRUE(std::get<bool>(*exists));
  auto none = call("exists", {QueryRef{"O wr R where radius > 1 m"}});
  ASSERT_TRUE(none);
  EXPECT_FALSE(std::get<bool>(*none));
  auto count = call("count", {QueryRef{thin}});
  ASSERT_TRUE(count);
  EXPECT_EQ(std::get<double>(*count), 1.0);
  auto all = call("count", {QueryRef{"O wr R"}});
  ASSERT_TRUE(all);
  EXPECT_EQ(std::get<double>(*all), 2.0);

  EXPECT_EQ(nearest(thin), "#20");
  EXPECT_EQ(nearest("O wr R where radius > 0.3 m"), "#21");
  EXPECT_EQ(nearest("O wr R"), "#20");  // 3 m to its axis, the other 3.2 m
  EXPECT_EQ(nearest("e"), "#30");       // points: 2.83 m and 3.01 m
  EXPECT_EQ(nearest("*"), "#51");       // the side wall, 2 m; facts and the pose are passed over
  // nearest() feeds the target skills.
  expect_go(act("go_to", nearest("O wr R where radius > 0.3 m")), -kPi / 2, 1.3);

  const Error no_match = failure("nearest", QueryRef{"O wr R where radius > 1 m"});
  EXPECT_EQ(no_match.code, ErrorCode::NotFound);
  EXPECT_EQ(no_match.message, "nearest(O wr R where radius > 1 m): no belief matches");
  EXPECT_EQ(failure("nearest", QueryRef{"e wr Z2 wr R wr Z4"}).code, ErrorCode::NotFound);
  for (const char* skill : {"exists", "count", "nearest"}) {
    const Error syntax = failure(skill, QueryRef{"e wr wr R2"});
    EXPECT_EQ(syntax.code, ErrorCode::Parse) << skill;
    EXPECT_NE(syntax.message.find("<query>:1:"), std::string::npos) << syntax.message;
  }
}

TEST_F(Skills, KnownAndUncertainTakeIds) {
  auto known = call("known", {BeliefRef{"#20"}});
  ASSERT_TRUE(known) << known.error().message;
  EXPECT_TRUE(std::get<bool>(*known));
  auto uncertain = call("uncertain", {BeliefRef{"#30"}});  // 0.5 m
  ASSERT_TRUE(uncertain) << uncertain.error().message;
  EXPECT_TRUE(std::get<bool>(*uncertain));
  auto by_name = call("known", {BeliefRef{"pillar_a"}});
  ASSERT_TRUE(by_name);
  EXPECT_TRUE(std::get<bool>(*by_name));
  EXPECT_EQ(failure("known", BeliefRef{"#999"}).code, ErrorCode::NotFound);
  EXPECT_EQ(failure("uncertain", BeliefRef{"#x"}).code, ErrorCode::NotFound);
}

TEST_F(Skills, ObstacleAheadIsDepthOnlyAndBumpedIsTheBumper) {
  wp::WpSet clear;
  clear.clear_ahead_m = 5.0;
  clear.floor_ahead_m = 4.0;  // the floor seen 4 m on: known clear that far
  context.percept = clear;
  context.last_bumped = true;
  context.bumped_since_move = true;
  auto obstacle = call("obstacle_ahead");
  ASSERT_TRUE(obstacle);
  EXPECT_FALSE(std::get<bool>(*obstacle));
  auto bumped = call("bumped");
  ASSERT_TRUE(bumped);
  EXPECT_TRUE(std::get<bool>(*bumped));

  wp::WpSet blocked;
  blocked.clear_ahead_m = 0.2;
  blocked.floor_ahead_m = 4.0;
  context.percept = blocked;
  context.last_bumped = false;
  context.bumped_since_move = false;
  obstacle = call("obstacle_ahead");
  ASSERT_TRUE(obstacle);
  EXPECT_TRUE(std::get<bool>(*obstacle));
  bumped = call("bumped");
  ASSERT_TRUE(bumped);
  EXPECT_FALSE(std::get<bool>(*bumped));

  // Nothing in the way, but the floor ends 0.3 m ahead (a wall nearer than
  // the Kinect's minimum range gives no depth): not known clear.
  wp::WpSet blind;
  blind.floor_ahead_m = 0.3;
  context.percept = blind;
  obstacle = call("obstacle_ahead");
  ASSERT_TRUE(obstacle);
  EXPECT_TRUE(std::get<bool>(*obstacle));
  auto clear_ahead = call("clear_ahead");
  ASSERT_TRUE(clear_ahead);
  EXPECT_DOUBLE_EQ(std::get<lang::skill::Length>(*clear_ahead).metres, 0.3);

  context.percept.reset();  // no frame yet: nothing seen
  context.last_bumped = true;
  obstacle = call("obstacle_ahead");
  ASSERT_TRUE(obstacle);
  EXPECT_FALSE(std::get<bool>(*obstacle));
}

}  // namespace
