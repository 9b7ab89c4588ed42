// The belief store: innate beliefs (Appendix A.1), revision (Algorithm 4),
// the world frame (§3.2.3), combination (§3.2.5), validation, persistence.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "scenes.hpp"
#include "wpca/robot/frame.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::beliefs {
namespace {

using namespace test;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Innate, SymmbotDeclaresTheTwelveBeliefsOfAppendixA) {
  const BeliefStore s = symmbot_store();
  ASSERT_EQ(s.size(), 12u);
  // Appendix A.1, in the thesis's order.
  const std::vector<std::pair<std::string, BeliefType>> expected{
      {"robot_pose", BeliefType::Pose},     {"gravity", BeliefType::Vector},       {"find_wp", BeliefType::Action},
      {"extend_wp", BeliefType::Action},    {"combine_wps", BeliefType::Action},   {"camera_pose", BeliefType::Pose},
      {"terminate", BeliefType::Action},    {"ever_localized", BeliefType::Fact},  {"floor", BeliefType::Fact},
      {"wps_combined", BeliefType::Fact},   {"world_frame_image", BeliefType::Image2}, {"plan_done", BeliefType::Fact}};
  const auto all = s.all();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(all[i].id, i + 1);
    EXPECT_EQ(all[i].name, expected[i].first);
    EXPECT_EQ(all[i].type, expected[i].second) << all[i].name;
    EXPECT_EQ(all[i].observations, 0u);
  }
  EXPECT_TRUE(pose(*s.find(1)).isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(s.find(1)->sigma<DeclaredSigma>().numbers, std::vector<double>{kInf});
  EXPECT_EQ(s.find(2)->as<VectorValue>().v, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(s.find(2)->sigma<DeclaredSigma>().numbers, (std::vector<double>{kInf, kInf, kInf}));
  EXPECT_EQ(s.find(3)->as<ActionValue>().state, 0.0);
  EXPECT_TRUE(pose(*s.find("camera_pose")).isApprox(robot::kinect_mount(), 1e-12));
  EXPECT_EQ(s.find(6)->sigma<DeclaredSigma>().numbers, std::vector<double>{0.0001});
  EXPECT_EQ(s.find(8)->as<FactValue>().value, 0.0);
  EXPECT_EQ(s.find(9)->as<FactValue>().value, 0.0);
  EXPECT_EQ(s.find(9)->sigma<DeclaredSigma>().numbers, std::vector<double>{kInf});
  EXPECT_EQ(s.find(11)->as<Image2Value>().width, 0.0);
  EXPECT_EQ(s.find(11)->as<Image2Value>().height, 0.0);
  EXPECT_FALSE(s.find(11)->as<Image2Value>().camera);
  EXPECT_TRUE(s.find(11)->image.empty());
  EXPECT_EQ(s.query_names(), (std::vector<std::string>{"opposite_walls", "walls"}));
  EXPECT_EQ(s.state().next_id, 13u);
}

TEST(Innate, UnknownTypeIsAnErrorAtItsPlace) {
  lang::DiagnosticSink sink;
  lang::SourceFile file{"t.wp", "belief a : FACT = true uncertainty 0;\nbelief odd : PLANET = 1 uncertainty 0;\n"};
  auto program = lang::parse_program(file, sink);
  ASSERT_TRUE(program && !sink.has_errors()) << sink.render(file.text);
  BeliefStore s("r1");
  auto r = s.load_innate(*program);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("unknown type 'PLANET'"), std::string::npos) << r.error().message;
  ASSERT_TRUE(r.error().where);
  EXPECT_EQ(r.error().where->line, 2);
  EXPECT_EQ(r.error().where->column, 14);
  EXPECT_EQ(s.size(), 0u);  // nothing loaded
}

TEST(Revision, DuplicatePlanesMergeAndDistinctOnesStayDistinct) {
  BeliefStore s("r1");
  const auto T = robot_at(1, 1, 0.3);
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall()}, T, false, false)));
  // The west wall again, 2° and 3 cm off; a plane parallel to it 0.5 m in front is another plane.
  WorldPlane again = west_wall();
  again.normal = Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitZ()) * again.normal;
  again.offset_m += 0.03;
  WorldPlane panel = west_wall();
  panel.offset_m = 0.5;
  panel.centroid.x() = 0.5;
  auto r = s.revise(frame(2, {again, panel}, T, false, false));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->merged, 1u);
  EXPECT_EQ(r->added, 1u);
  EXPECT_EQ(count(s, BeliefType::Plane), 3u);
  std::vector<std::uint32_t> obs;
  for (BeliefId id : s.ids_of(BeliefType::Plane)) obs.push_back(s.find(id)->observations);
  EXPECT_EQ(obs, (std::vector<std::uint32_t>{1, 2, 1}));
}

TEST(Revision, UncertaintyShrinksWithEveryObservation) {
  BeliefStore s("r1");
  double last_offset = kInf, last_normal = kInf;
  for (std::uint64_t seq = 1; seq <= 6; ++seq) {
    ASSERT_TRUE(s.revise(frame(seq, {west_wall()}, robot_at(1, 1, 0), false, false)));
    ASSERT_EQ(count(s, BeliefType::Plane), 1u);
    const Belief& b = *s.find(s.ids_of(BeliefType::Plane).front());
    EXPECT_LT(b.sigma<PlaneSigma>().offset_m, last_offset);
    EXPECT_LT(b.sigma<PlaneSigma>().normal_rad, last_normal);
    EXPECT_EQ(b.observations, seq);
    last_offset = b.sigma<PlaneSigma>().offset_m;
    last_normal = b.sigma<PlaneSigma>().normal_rad;
  }
  // Six equal observations: sigma / sqrt(6).
  EXPECT_NEAR(last_offset, 0.01 / std::sqrt(6.0), 1e-9);
}

// Thesis §3.2.3 when frames carry no odometry: earlier robot-frame data
// (each frame in that moment's robot frame) is deleted at adoption.
TEST(WorldFrame, AdoptionWithoutOdometryRemovesEarlierRobotFrameDataAndLocalizes) {
  BeliefStore s = symmbot_store();
  auto r1 = s.revise(frame(1, {floor_plane(), east_wall()}, robot_at(2, 2, 1.0), false, false));
  ASSERT_TRUE(r1);
  std::vector<BeliefId> robot_frame_ids = s.ids_of(BeliefType::Plane);
  ASSERT_EQ(robot_frame_ids.size(), 2u);
  for (BeliefId id : robot_frame_ids) EXPECT_EQ(s.find(id)->frame, Frame::Robot);
  EXPECT_EQ(s.find("floor")->as<FactValue>().value, robot_frame_ids[0]);  // belief 9 points at the floor before the world frame too
  EXPECT_FALSE(r1->world_frame_known);

  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  auto r2 = s.revise(frame(2, {floor_plane(), west_wall(), south_wall()}, T, true, false));
  ASSERT_TRUE(r2) << r2.error().message;
  EXPECT_TRUE(r2->world_frame_known);
  EXPECT_TRUE(s.world_frame_known());
  for (BeliefId id : robot_frame_ids) {
    EXPECT_EQ(s.find(id), nullptr);
    EXPECT_NE(std::find(r2->changes.begin(), r2->changes.end(), Change{id, Change::Kind::Removed}), r2->changes.end());
  }
  EXPECT_GE(r2->removed, 2u);
  for (BeliefId id : s.ids_of(BeliefType::Plane)) EXPECT_EQ(s.find(id)->frame, Frame::World);
  EXPECT_EQ(count(s, BeliefType::Plane), 3u);
  ASSERT_EQ(count(s, BeliefType::WorldFrame), 1u);
  const Belief& wf = *s.find(s.ids_of(BeliefType::WorldFrame).front());
  EXPECT_EQ(wf.children.size(), 3u);
  EXPECT_TRUE(pose(wf).isApprox(T.inverse(), 1e-9));
  // The world frame is the corner: planes come out in world coordinates.
  const BeliefId floor_id = static_cast<BeliefId>(s.find("floor")->as<FactValue>().value);
  const Belief& floor = *s.find(floor_id);
  EXPECT_EQ(floor.type, BeliefType::Plane);
  EXPECT_NEAR(floor.as<PlaneValue>().normal.z(), 1.0, 1e-9);
  EXPECT_NEAR(floor.as<PlaneValue>().offset_m, 0.0, 1e-9);
  EXPECT_EQ(s.find("ever_localized")->as<FactValue>().value, 1.0);
  EXPECT_TRUE(pose(*s.find("robot_pose")).isApprox(T, 1e-9));
}

// The odometry frame (DESIGN.md §3, "Frames"; issue 19): frames with
// odometry are placed by it before the world frame, so a wall seen from two
// poses is one belief; adoption re-expresses every odometry-frame belief
// with the corner's transform (ids kept, nothing removed).
TEST(WorldFrame, AdoptionWithOdometryReExpressesEarlierBeliefsInTheWorldFrame) {
  BeliefStore s = symmbot_store();
  // The odometry frame's origin is the start pose (1, 0.5, 20°) in the room.
  const Eigen::Isometry3d world_T_odom = robot_at(1.0, 0.5, 20.0 * M_PI / 180);
  auto at = [&](std::uint64_t seq, const std::vector<WorldPlane>& planes, const Eigen::Isometry3d& world_T_robot, bool corner) {
    Observation o = frame(seq, planes, world_T_robot, corner);
    o.odom_T_robot = world_T_odom.inverse() * world_T_robot;
    return o;
  };
  // The east wall from two poses 1.5 m and 70° apart: one belief, in the odometry frame.
  ASSERT_TRUE(s.revise(at(1, {floor_plane(), east_wall()}, robot_at(2, 2, 1.0), false)));
  ASSERT_TRUE(s.revise(at(2, {floor_plane(), east_wall(), north_wall()}, robot_at(3, 1.2, -0.2), false)));
  ASSERT_EQ(count(s, BeliefType::Plane), 3u);
  BeliefId east = 0, north = 0;
  for (BeliefId id : s.ids_of(BeliefType::Plane)) {
    const Belief& b = *s.find(id);
    EXPECT_EQ(b.frame, Frame::Robot);
    const Eigen::Vector3d n_world = world_T_odom.linear() * b.as<PlaneValue>().normal;
    if (n_world.x() < -0.99) east = id;
    if (n_world.y() < -0.99) north = id;
  }
  ASSERT_NE(east, 0u);
  ASSERT_NE(north, 0u);
  EXPECT_EQ(s.find(east)->observations, 2u);
  EXPECT_EQ(s.find(north)->observations, 1u);

  const std::vector<BeliefId> observed = s.ids_of(BeliefType::Plane);
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  auto r = s.revise(at(3, {floor_plane(), west_wall(), south_wall()}, T, true));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(s.world_frame_known());
  // Nothing observed is lost: only combined WPs are removed (and re-derived in the world frame).
  for (BeliefId id : observed) EXPECT_NE(s.find(id), nullptr) << "plane belief " << id;
  for (const Change& c : r->changes) {
    if (c.kind != Change::Kind::Removed) continue;
    EXPECT_EQ(std::count(observed.begin(), observed.end(), c.id), 0) << c.id;
  }
  EXPECT_TRUE(s.state().world_T_odom.isApprox(world_T_odom, 1e-9));
  // Floor (merged), east, north (carried), west and south (new): five walls and floor beliefs, all in the world frame.
  EXPECT_EQ(count(s, BeliefType::Plane), 5u);
  for (BeliefId id : s.ids_of(BeliefType::Plane)) EXPECT_EQ(s.find(id)->frame, Frame::World);
  const Belief& e = *s.find(east);
  EXPECT_TRUE(e.as<PlaneValue>().normal.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-9)) << e.as<PlaneValue>().normal.transpose();
  EXPECT_NEAR(e.as<PlaneValue>().offset_m, -5.0, 1e-9);
  EXPECT_NEAR(e.as<PlaneValue>().centroid.x(), 5.0, 1e-9);  // its centroid is on the east wall
  const Belief& n = *s.find(north);
  EXPECT_TRUE(n.as<PlaneValue>().normal.isApprox(Eigen::Vector3d(0, -1, 0), 1e-9));
  EXPECT_NEAR(n.as<PlaneValue>().offset_m, -4.0, 1e-9);
  EXPECT_EQ(n.wp.find("frame:robot"), std::string::npos) << n.wp;
  const BeliefId floor_id = static_cast<BeliefId>(s.find("floor")->as<FactValue>().value);
  EXPECT_EQ(s.find(floor_id)->observations, 3u);
  // The opposite walls are a pair now (combination in the world frame, §3.2.5).
  EXPECT_GE(count(s, BeliefType::PlanePair), 1u);

  // The next frame is placed by odometry.
  const auto T4 = robot_at(1.2, 1.2, 90.0 * M_PI / 180);
  auto r4 = s.revise(at(4, {floor_plane(), west_wall()}, T4, false));
  ASSERT_TRUE(r4);
  EXPECT_EQ(r4->merged, 2u);
  EXPECT_EQ(r4->added, 0u);
  EXPECT_TRUE(pose(*s.find("robot_pose")).isApprox(T4, 1e-9));
}

// State 14 (§3.6.7) adopts the frame revised a cycle before: with odometry
// its planes are carried over, not revised a second time.
TEST(WorldFrame, AdoptingThePendingFrameCountsItsPlanesOnce) {
  RevisionConfig config;
  config.adopt_world_frame_on_sight = false;
  auto made = BeliefStore::from_program("r1", symmbot(), config);
  ASSERT_TRUE(made);
  BeliefStore s = std::move(*made);
  const Eigen::Isometry3d world_T_odom = robot_at(2.0, 1.0, -0.4);
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  Observation o = frame(1, {floor_plane(), west_wall(), south_wall()}, T, true);
  o.odom_T_robot = world_T_odom.inverse() * T;
  ASSERT_TRUE(s.revise(o));
  ASSERT_TRUE(s.world_frame_pending());
  ASSERT_FALSE(s.world_frame_known());
  auto r = s.apply(StoreCommand::AdoptWorldFrame, 2);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(s.world_frame_known());
  EXPECT_EQ(count(s, BeliefType::Plane), 3u);
  for (BeliefId id : s.ids_of(BeliefType::Plane)) {
    EXPECT_EQ(s.find(id)->frame, Frame::World);
    EXPECT_EQ(s.find(id)->observations, 1u);
  }
  const Belief& wf = *s.find(s.ids_of(BeliefType::WorldFrame).front());
  EXPECT_EQ(wf.children, s.ids_of(BeliefType::Plane));
  EXPECT_TRUE(s.state().world_T_odom.isApprox(world_T_odom, 1e-9));
  const BeliefId floor_id = static_cast<BeliefId>(s.find("floor")->as<FactValue>().value);
  EXPECT_NEAR(s.find(floor_id)->as<PlaneValue>().normal.z(), 1.0, 1e-9);
  EXPECT_NEAR(s.find(floor_id)->as<PlaneValue>().offset_m, 0.0, 1e-9);
}

TEST(WorldFrame, TheFrameThatFixesItGivesTheWorldFrameImage) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  Observation o = frame(1, {floor_plane(), west_wall(), south_wall()}, T, true);
  o.rgb_width = 4;
  o.rgb_height = 2;
  o.rgb = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24};
  // A wrong size is refused and changes nothing.
  Observation bad = o;
  bad.rgb.pop_back();
  const auto before = s.all();
  auto refused = s.revise(bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("rgb"), std::string::npos) << refused.error().message;
  EXPECT_EQ(s.all(), before);

  auto r = s.revise(o);
  ASSERT_TRUE(r) << r.error().message;
  const Belief* image = s.find("world_frame_image");
  ASSERT_NE(image, nullptr);
  EXPECT_EQ(image->id, 11u);  // Appendix A.1
  EXPECT_EQ(image->type, BeliefType::Image2);
  EXPECT_EQ(image->as<Image2Value>().width, 4.0);
  EXPECT_EQ(image->as<Image2Value>().height, 2.0);
  EXPECT_FALSE(image->as<Image2Value>().camera);  // 2 numbers: no camera
  EXPECT_EQ(image->image, o.rgb);
  EXPECT_NE(std::find(r->changes.begin(), r->changes.end(), Change{11, Change::Kind::Updated}), r->changes.end());
}

TEST(WorldFrame, TheWorldFrameImageKeepsItsCameraForMatching) {
  // Thesis §5.5.1: another robot finds the corner in belief 11 by the camera
  // that took it: [w, h, fx, fy, cx, cy, camera_T_world (16, row-major)].
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  Observation o = frame(1, {floor_plane(), west_wall(), south_wall()}, T, true);
  o.rgb_width = 4;
  o.rgb_height = 2;
  o.rgb.assign(24, 7);
  o.rgb_fx = 362.3;
  o.rgb_fy = -362.5;  // no sign assumed
  o.rgb_cx = 2.0;
  o.rgb_cy = 1.0;
  o.robot_T_camera = robot::kinect_mount();
  Observation broken = o;
  broken.rgb_fy = 0.0;  // one focal length zero: not a camera
  auto refused = s.revise(broken);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("focal"), std::string::npos) << refused.error().message;
  ASSERT_TRUE(s.revise(o));
  const Belief* image = s.find("world_frame_image");
  ASSERT_NE(image, nullptr);
  const Image2Value im = image->as<Image2Value>();
  ASSERT_TRUE(im.camera);  // 22 numbers
  EXPECT_EQ((std::vector<double>{im.width, im.height, im.camera->fx, im.camera->fy, im.camera->cx, im.camera->cy}),
            (std::vector<double>{4, 2, 362.3, -362.5, 2.0, 1.0}));
  const auto frames = s.ids_of(BeliefType::WorldFrame);
  ASSERT_EQ(frames.size(), 1u);
  const Eigen::Isometry3d camera_T_world = o.robot_T_camera.inverse() * pose(*s.find(frames[0]));
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(im.camera->camera_T_world.matrix()(r, c), camera_T_world.matrix()(r, c), 1e-12);
  // The belief, proposed to another store as it is (fleet sharing), is a valid IMAGE2.
  BeliefStore other = symmbot_store();
  Belief proposal = *image;
  auto asserted = other.assert_belief(proposal, other.robot_id());
  ASSERT_TRUE(asserted) << asserted.error().message;
  EXPECT_EQ(BeliefStore::uncertainty_level(*image), BeliefStore::uncertainty_level(*symmbot_store().find("world_frame_image")));
  EXPECT_EQ(to_json(*image)["image_bytes"], 24);
}

TEST(WorldFrame, WithoutOdometryAFrameWithoutItsOwnWorldFrameCannotBePlaced) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 2.0);
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall(), south_wall()}, T, true, false)));
  const auto before = s.all();
  auto r = s.revise(frame(2, {floor_plane()}, T, false, false));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no odometry"), std::string::npos) << r.error().message;
  EXPECT_EQ(s.all(), before);
  auto r3 = s.revise(frame(3, {floor_plane(), west_wall(), south_wall()}, robot_at(1.0, 1.5, 2.2), true, false));
  ASSERT_TRUE(r3) << r3.error().message;
  EXPECT_EQ(r3->merged, 3u);
}

TEST(Combination, RoomCornerIsConcaveAndOppositeWallsArePairs) {
  BeliefStore s("r1");
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall(), south_wall(), east_wall()}, robot_at(2, 2, 0))));
  // Corners: floor+west+south at (0,0,0) and floor+south+east at (5,0,0).
  ASSERT_EQ(count(s, BeliefType::Corner), 2u);
  for (BeliefId id : s.ids_of(BeliefType::Corner)) {
    const Belief& c = *s.find(id);
    EXPECT_EQ(c.as<CornerValue>().corner_kind(), CornerKind::Concave);
    EXPECT_EQ(c.children.size(), 3u);
    EXPECT_TRUE(std::is_sorted(c.children.begin(), c.children.end()));
    EXPECT_TRUE(wp_signature(c.wp)) << c.wp;
  }
  // Placed in the odometry frame (the scenes' odometry is the room's frame).
  std::vector<Eigen::Vector3d> at;
  for (BeliefId id : s.ids_of(BeliefType::Corner)) at.push_back(s.find(id)->as<CornerValue>().position);
  EXPECT_LT(at[0].norm(), 1e-9);
  EXPECT_LT((at[1] - Eigen::Vector3d(5, 0, 0)).norm(), 1e-9);
  // West and east walls face each other 5 m apart; the floor pairs with nothing.
  ASSERT_EQ(count(s, BeliefType::PlanePair), 1u);
  const Belief& pair = *s.find(s.ids_of(BeliefType::PlanePair).front());
  EXPECT_NEAR(pair.as<PlanePairValue>().separation_m, 5.0, 1e-9);
  EXPECT_EQ(pair.children.size(), 2u);
}

TEST(Combination, FloorAndTableTopAreNoPair) {
  BeliefStore s("r1");
  const WorldPlane table{{0, 0, 1}, 0.75, {3, 1, 0.75}, 1.2};
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), table}, robot_at(2, 2, 0))));
  EXPECT_EQ(count(s, BeliefType::PlanePair), 0u);
}

TEST(Combination, BoxTopAndTwoSidesMakeAConvexCorner) {
  BeliefStore s("r1");
  // A 0.5 x 0.4 x 0.3 box at (3..3.5, 1..1.4): outward normals.
  const WorldPlane top{{0, 0, 1}, 0.3, {3.25, 1.2, 0.3}, 0.2};
  const WorldPlane west{{-1, 0, 0}, -3.0, {3.0, 1.2, 0.15}, 0.12};
  const WorldPlane south{{0, -1, 0}, -1.0, {3.25, 1.0, 0.15}, 0.15};
  ASSERT_TRUE(s.revise(frame(1, {top, west, south}, robot_at(2, 0, -0.5))));
  ASSERT_EQ(count(s, BeliefType::Corner), 1u);
  const Belief& c = *s.find(s.ids_of(BeliefType::Corner).front());
  EXPECT_EQ(c.as<CornerValue>().corner_kind(), CornerKind::Convex);
}

TEST(Combination, SixFacesOfABoxMakeACube) {
  BeliefStore s("r1");
  const std::vector<WorldPlane> faces{
      {{1, 0, 0}, 1.5, {1.5, 0, 0}, 2}, {{-1, 0, 0}, 0.5, {-0.5, 0, 0}, 2},  // x in [-0.5, 1.5]
      {{0, 1, 0}, 0.5, {0.5, 0.5, 0}, 2}, {{0, -1, 0}, 0.5, {0.5, -0.5, 0}, 2},
      {{0, 0, 1}, 0.5, {0.5, 0, 0.5}, 2}, {{0, 0, -1}, 0.5, {0.5, 0, -0.5}, 2}};
  ASSERT_TRUE(s.revise(frame(1, faces, Eigen::Isometry3d::Identity())));
  EXPECT_EQ(count(s, BeliefType::PlanePair), 3u);
  ASSERT_EQ(count(s, BeliefType::Cube), 1u);
  const Belief& cube = *s.find(s.ids_of(BeliefType::Cube).front());
  EXPECT_EQ(cube.children.size(), 6u);
  EXPECT_LT((cube.as<CubeValue>().centre - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-9);
  EXPECT_NEAR(cube.as<CubeValue>().size.sum(), 4.0, 1e-9);
  EXPECT_EQ(count(s, BeliefType::Corner), 8u);  // and the box's eight convex corners
}

TEST(Validation, RejectionsNameTheFieldAndLeaveTheStoreUntouched) {
  BeliefStore s = symmbot_store();
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall()}, robot_at(1, 1, 0))));
  const auto before = s.all();
  const auto state = s.state();
  auto expect_rejected = [&](Observation o, const std::string& message) {
    auto r = s.revise(o);
    ASSERT_FALSE(r) << message;
    EXPECT_NE(r.error().message.find(message), std::string::npos) << r.error().message;
    EXPECT_EQ(s.all(), before);
    EXPECT_EQ(s.state(), state);
  };
  auto good = [&] { return frame(2, {floor_plane(), west_wall(), south_wall()}, robot_at(1, 1, 0)); };
  Observation o = good();
  o.wps.planes[1].normal *= 0.5;
  expect_rejected(o, "planes[1].normal is not unit length (|n| = 0.5)");
  o = good();
  o.wps.planes[2].offset_m = std::nan("");
  expect_rejected(o, "planes[2].offset_m is not finite");
  o = good();
  o.wps.planes[0].centroid.y() = std::numeric_limits<double>::infinity();
  expect_rejected(o, "planes[0].centroid is not finite");
  o = good();
  o.robot_id = "r2";
  expect_rejected(o, "robot_id 'r2'");
  o = good();
  o.wps.planes.resize(300, o.wps.planes[0]);
  expect_rejected(o, "more than max_planes (256)");
  o = good();
  o.wps.floor = 7;
  expect_rejected(o, "floor = 7 is not a plane index");
  o = good();
  o.wps.lines.push_back({});
  o.wps.lines.back().plane_a = 0;
  o.wps.lines.back().plane_b = 3;
  expect_rejected(o, "lines[0].plane_b = 3");
  o = good();
  o.wps.points.push_back({Eigen::Vector3d(0, 0, std::nan("")), 0, 1, 2, 0.0});
  expect_rejected(o, "points[0].position is not finite");
  o = frame(2, {floor_plane(), west_wall(), south_wall()}, robot_at(1, 1, 0), true);
  o.wps.world_frame->planes[2] = 5;
  expect_rejected(o, "world_frame.planes[2] = 5");
}

TEST(Revision, ARepeatedOrOlderSeqIsIgnored) {
  BeliefStore s("r1");
  ASSERT_TRUE(s.revise(frame(5, {floor_plane()}, robot_at(1, 1, 0))));
  const auto before = s.all();
  for (std::uint64_t seq : {5u, 3u}) {
    auto r = s.revise(frame(seq, {floor_plane(), west_wall()}, robot_at(1, 1, 0)));
    ASSERT_TRUE(r);
    EXPECT_TRUE(r->duplicate);
    EXPECT_TRUE(r->changes.empty());
    EXPECT_EQ(s.all(), before);
  }
  auto r = s.revise(frame(6, {floor_plane()}, robot_at(1, 1, 0)));
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->duplicate);
  EXPECT_EQ(r->merged, 1u);
}

std::vector<Observation> tour() {
  std::vector<Observation> frames;
  const std::vector<WorldPlane> room{floor_plane(), west_wall(), south_wall(), east_wall(), north_wall()};
  for (int i = 0; i < 8; ++i) {
    const auto T = robot_at(1.2 + 0.2 * i, 1.2, (135.0 + 45.0 * i) * M_PI / 180);
    std::vector<WorldPlane> seen_planes{floor_plane(), west_wall(), south_wall(), room[static_cast<std::size_t>(1 + (i + 2) % 4)]};
    for (auto& p : seen_planes) p.offset_m += 0.004 * ((i * 7) % 5 - 2);  // some noise
    seen_planes[0].offset_m = 0;
    frames.push_back(frame(static_cast<std::uint64_t>(i + 1), seen_planes, T, i == 1));
  }
  return frames;
}

TEST(Persistence, RestoreThenReviseEqualsReviseWithoutStopping) {
  const auto frames = tour();
  BeliefStore straight = symmbot_store();
  std::vector<FrameReport> want;
  for (const auto& f : frames) {
    auto r = straight.revise(f);
    ASSERT_TRUE(r) << r.error().message;
    want.push_back(*r);
  }
  BeliefStore first = symmbot_store();
  for (std::size_t i = 0; i < 4; ++i) ASSERT_TRUE(first.revise(frames[i]));
  BeliefStore resumed = symmbot_store();
  ASSERT_TRUE(resumed.restore(first.snapshot(), first.state()));
  EXPECT_EQ(resumed.all(), first.all());
  // The replayed frame 4 is a duplicate; 5.. continue as if never stopped.
  EXPECT_TRUE(resumed.revise(frames[3])->duplicate);
  for (std::size_t i = 4; i < frames.size(); ++i) {
    auto r = resumed.revise(frames[i]);
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, want[i]) << "frame " << i + 1;
  }
  EXPECT_EQ(resumed.all(), straight.all());
  EXPECT_EQ(resumed.state(), straight.state());
  EXPECT_GT(count(straight, BeliefType::Corner), 0u);
}

TEST(Persistence, RestoreRejectsInconsistentState) {
  BeliefStore s = symmbot_store();
  auto beliefs = s.snapshot();
  StoreState st = s.state();
  st.next_id = 5;
  EXPECT_FALSE(s.restore(beliefs, st));
  beliefs.push_back(beliefs.front());
  EXPECT_FALSE(s.restore(beliefs, s.state()));
  EXPECT_EQ(s.size(), 12u);
}

TEST(Assert, AProposedPlaneMergesAndBadProposalsAreRejected) {
  BeliefStore s = symmbot_store();
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall(), south_wall()}, robot_at(1.2, 1.2, 2.3), true)));
  Belief p;
  p.type = BeliefType::Plane;
  p.set(PlaneValue{{1, 0, 0}, 0.02, {0, 1.5, 1.0}, 4.0});
  p.set_sigma(PlaneSigma{0.01, 0.01});
  p.wp = "e{at:(0, 1.5, 1) m} wr R2{u:(0, 1, 0), v:(0, 0, 1)}";
  p.frame = Frame::World;
  auto r = s.assert_belief(p, "r1");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->merged, 1u);

  auto rejected = [&](Belief b, const std::string& robot, const std::string& message) {
    const auto before = s.all();
    auto e = s.assert_belief(b, robot);
    ASSERT_FALSE(e) << message;
    EXPECT_NE(e.error().message.find(message), std::string::npos) << e.error().message;
    EXPECT_EQ(s.all(), before);
  };
  rejected(p, "r9", "from_robot 'r9'");
  // p with its flat value changed: the malformed numbers a peer could send.
  const auto with_flat = [&p](auto change) {
    Belief spoilt = p;
    std::vector<double> v = p.flat_value();
    change(v);
    spoilt.set_flat_value(std::move(v));
    return spoilt;
  };
  Belief b = with_flat([](std::vector<double>& v) { v.pop_back(); });
  rejected(b, "r1", "value has 7 numbers; a PLANE has 8");
  b = with_flat([](std::vector<double>& v) { v[0] = 2; });
  rejected(b, "r1", "not unit length");
  b = with_flat([](std::vector<double>& v) { v[4] = std::nan(""); });
  rejected(b, "r1", "value[4] is not finite");
  b = p;
  b.wp = "e wr wr R2";
  rejected(b, "r1", "does not parse");
  b = p;
  b.wp = "e wr R";
  rejected(b, "r1", "has the structure 'R'; a PLANE is 'R2'");
  b = p;
  b.type = static_cast<BeliefType>(40);
  rejected(b, "r1", "not a belief type");
}

TEST(Export, JsonAndDescribeListEveryBelief) {
  BeliefStore s = symmbot_store();
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall(), south_wall()}, robot_at(1.2, 1.2, 2.3), true)));
  const auto j = s.to_json();
  EXPECT_EQ(j["beliefs"].size(), s.size());
  // An infinite sigma is written "inf": gravity's (2) before find_floor (the
  // pose's is the corner's once the world frame is adopted, issue 23).
  EXPECT_EQ(j["beliefs"][1]["uncertainty"][0], "inf");
  EXPECT_EQ(j["robot"], "r1");
  const std::string table = s.describe();
  EXPECT_EQ(static_cast<std::size_t>(std::count(table.begin(), table.end(), '\n')), s.size());
  EXPECT_NE(table.find("WORLD_FRAME"), std::string::npos);
}

}  // namespace
}  // namespace wpca::beliefs
