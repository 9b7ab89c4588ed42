// Landmark localization (thesis §5.4, Algorithms 9-12): the pose belief as an
// EKF once the world frame is known. The scenes are the 5 x 4 m room of
// scenes.hpp; odometry and truth differ as the Create's do (§3.6.8.1).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "scenes.hpp"

namespace wpca::beliefs {
namespace {

using namespace test;

std::vector<WorldPlane> room() { return {floor_plane(), west_wall(), south_wall(), east_wall(), north_wall()}; }

// A frame seen from `truth` whose odometry says `odometry`.
Observation seen_from(std::uint64_t seq, const std::vector<WorldPlane>& planes, const Eigen::Isometry3d& truth, const Eigen::Isometry3d& odometry) {
  Observation o = frame(seq, planes, truth, false, true);
  o.odom_T_robot = odometry;
  return o;
}

Eigen::Matrix3d pose_covariance(const BeliefStore& s) { return s.find("robot_pose")->sigma<PoseCovariance>().covariance; }
Eigen::Isometry3d pose_of(const BeliefStore& s) { return pose(*s.find("robot_pose")); }
double yaw_of(const Eigen::Isometry3d& t) { return std::atan2(t.linear()(1, 0), t.linear()(0, 0)); }

// The odometry frame is the start pose; the world frame is the room's (0, 0)
// corner, adopted at the start (truth = world_T_robot there).
struct Drive {
  BeliefStore store;
  Eigen::Isometry3d start = robot_at(1.0, 1.0, 0.3);
  std::uint64_t seq = 1;
  explicit Drive(const RevisionConfig& config = {}, const std::vector<WorldPlane>& extra = {}) : store(made(config)) {
    std::vector<WorldPlane> first{floor_plane(), west_wall(), south_wall()};
    first.insert(first.end(), extra.begin(), extra.end());
    Observation o = frame(seq++, first, start, true, true);
    o.odom_T_robot = Eigen::Isometry3d::Identity();
    auto r = store.revise(o);
    if (!r || !store.world_frame_known()) throw std::runtime_error("the world frame was not adopted");
  }
  static BeliefStore made(const RevisionConfig& config) {
    auto s = BeliefStore::from_program("r1", symmbot(), config);
    if (!s) throw std::runtime_error(s.error().message);
    return std::move(*s);
  }
  // Odometry believes `odom_step` (robot frame) with covariance `cov`; the robot really did `true_step`.
  Eigen::Isometry3d odometry = Eigen::Isometry3d::Identity(), truth = start;
  void move(const Eigen::Isometry3d& odom_step, const Eigen::Isometry3d& true_step, const Eigen::Matrix3d& cov) {
    odometry = odometry * odom_step;
    truth = truth * true_step;
    auto r = store.motion_update(seq++, odometry, cov);
    if (!r) throw std::runtime_error(r.error().message);
  }
  Expected<FrameReport> look(const std::vector<WorldPlane>& planes) { return store.revise(seen_from(seq++, planes, truth, odometry)); }
};

Eigen::Isometry3d step(double forward_m, double turn_rad = 0.0, double sideways_m = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(sideways_m, forward_m, 0);  // +Y forward (§3.4)
  t.linear() = Eigen::AngleAxisd(turn_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

TEST(Localize, AdoptingTheWorldFrameStartsThePoseAsCertainAsTheCorner) {
  Drive run;
  const Eigen::Matrix3d c = pose_covariance(run.store);
  EXPECT_LE(std::sqrt(c(0, 0)), 0.011);
  EXPECT_LE(std::sqrt(c(2, 2)), 0.01);
  EXPECT_TRUE(pose_of(run.store).isApprox(run.start, 1e-9));
}

TEST(Localize, MotionGrowsTheCovarianceAndReSeenWallsShrinkIt) {
  Drive run;
  const Eigen::Matrix3d adopted = pose_covariance(run.store);
  // Odometry: 1 m forward, growing 5 cm (1 sigma) along and across and 2° in yaw.
  Eigen::Matrix3d cov = Eigen::Vector3d(0.0025, 0.0025, std::pow(2.0 * M_PI / 180, 2)).asDiagonal();
  // The robot fell 3 cm short, drifted 2 cm right and turned 1.5°.
  run.move(step(1.0), step(0.97, 1.5 * M_PI / 180, 0.02), cov);
  const Eigen::Matrix3d predicted = pose_covariance(run.store);
  EXPECT_GT(predicted.trace(), adopted.trace() + 0.004) << "Algorithm 9 adds the motion's noise";
  const Eigen::Isometry3d before = pose_of(run.store);
  const double error_before = (before.translation() - run.truth.translation()).head<2>().norm();
  EXPECT_GT(error_before, 0.03);

  auto r = run.look(room());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->landmarks_matched, 2u) << "the west and south walls are the map's; east and north are new";
  EXPECT_FALSE(r->lost);
  const Eigen::Matrix3d corrected = pose_covariance(run.store);
  EXPECT_LT(corrected(0, 0), predicted(0, 0) / 4);
  EXPECT_LT(corrected(1, 1), predicted(1, 1) / 4);
  EXPECT_LT(corrected(2, 2), predicted(2, 2) / 4);
  const Eigen::Isometry3d after = pose_of(run.store);
  EXPECT_LT((after.translation() - run.truth.translation()).head<2>().norm(), 0.01) << "exact walls put the robot where it is";
  EXPECT_LT(std::abs(yaw_of(after) - yaw_of(run.truth)), 0.3 * M_PI / 180);
}

TEST(Localize, OneWallConstrainsOnlyAlongItsNormal) {
  Drive run;
  Eigen::Matrix3d cov = Eigen::Vector3d(0.0025, 0.0025, 1e-5).asDiagonal();
  run.move(step(1.0), step(0.96), cov);
  const Eigen::Matrix3d predicted = pose_covariance(run.store);
  // Only the west wall (normal +x) and the floor in view.
  auto r = run.look({floor_plane(), west_wall()});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->landmarks_matched, 1u);
  const Eigen::Matrix3d corrected = pose_covariance(run.store);
  EXPECT_LT(corrected(0, 0), predicted(0, 0) / 4) << "across the wall: known";
  EXPECT_GT(corrected(1, 1), predicted(1, 1) * 0.9) << "along the wall: as unknown as before";
  const Eigen::Isometry3d after = pose_of(run.store);
  EXPECT_NEAR(after.translation().x(), run.truth.translation().x(), 0.005);
}

// The map holds the west wall twice, the second `apart_m` in front of the
// first (as frames from a pose that had slipped map it); the robot, its pose
// `sigma_m` uncertain, then sees the west wall (and the floor).
struct WestWallTwice {
  Drive run;
  FrameReport report;
  std::size_t west_beliefs = 0;
  WestWallTwice(double apart_m, double sigma_m) : run({}, {{{1, 0, 0}, apart_m, {apart_m, 2.0, 1.25}, 10.0}}) {
    for (BeliefId id : run.store.ids_of(BeliefType::Plane)) {
      const Belief* b = run.store.find(id);
      west_beliefs += b->frame == Frame::World && b->as<PlaneValue>().normal.x() > 0.99 ? 1 : 0;
    }
    run.move(step(0.5), step(0.5, 0.0, 0.03), Eigen::Vector3d(sigma_m * sigma_m, sigma_m * sigma_m, 1e-6).asDiagonal());
    auto r = run.look({floor_plane(), west_wall()});
    if (!r) throw std::runtime_error(r.error().message);
    report = *r;
  }
};

TEST(Localize, AWallMappedTwiceAHandsWidthApartIsStillTheMapsWall) {
  // 0.15 m apart and a pose uncertain by 0.15 m: both lie inside the gate,
  // about as near as each other.
  WestWallTwice scene(0.15, 0.15);
  ASSERT_EQ(scene.west_beliefs, 2u) << "the scene needs the wall as two beliefs";
  EXPECT_EQ(scene.report.landmarks_matched, 1u) << "the nearer of the two is the wall in view";
  EXPECT_FALSE(scene.report.lost);
  const Eigen::Isometry3d after = pose_of(scene.run.store);
  EXPECT_NEAR(after.translation().x(), scene.run.truth.translation().x(), 0.01) << "corrected to the true wall, 3 cm off before";
}

TEST(Localize, TwoParallelWallsHalfAMetreApartAreNotOneWall) {
  // The control: 0.5 m apart (two surfaces, a board before a wall) and a
  // pose uncertain enough that both explain the wall in view: which is
  // unknown, so neither corrects the pose.
  WestWallTwice scene(0.5, 0.3);
  ASSERT_EQ(scene.west_beliefs, 2u);
  EXPECT_EQ(scene.report.landmarks_matched, 0u) << "ambiguous: no correspondence";
}

// A 0.3 m pillar at (1.6, 3.0) seen as a plane: a tall facet 0.35 m wide
// facing the viewer, so from elsewhere it is another plane (normal turned
// with the bearing, still tangent to the pillar).
WorldPlane pillar_facet(const Eigen::Vector2d& viewer) {
  const Eigen::Vector2d axis(1.6, 3.0);
  const Eigen::Vector2d n = (viewer - axis).normalized();
  const Eigen::Vector2d on = axis + 0.3 * n;
  return {{n.x(), n.y(), 0}, n.dot(on), {on.x(), on.y(), 1.25}, 0.35 * 2.5, 0.01, 0.35};
}

TEST(Localize, APillarsNarrowFacetIsNoWallLandmark) {
  for (const double min_width_m : {0.5, 0.0}) {
    RevisionConfig config;
    config.localize_min_wall_width_m = min_width_m;
    Drive run(config, {pillar_facet({1.0, 1.0})});
    Eigen::Matrix3d cov = Eigen::Vector3d(0.0025, 0.0025, std::pow(2.0 * M_PI / 180, 2)).asDiagonal();
    // 0.15 m sideways: the facet seen now faces the new place, 4° turned
    // from the mapped one: within the gate.
    run.move(step(0.0, 0.0, 0.15), step(0.0, 0.0, 0.15), cov);
    const Eigen::Vector2d at = run.truth.translation().head<2>();
    auto r = run.look({floor_plane(), west_wall(), south_wall(), pillar_facet(at)});
    ASSERT_TRUE(r) << r.error().message;
    const double yaw_error_deg = std::abs(std::remainder(yaw_of(pose_of(run.store)) - yaw_of(run.truth), 2 * M_PI)) * 180 / M_PI;
    if (min_width_m > 0) {
      EXPECT_EQ(r->landmarks_matched, 2u) << "the west and south walls; not the facet";
      EXPECT_LT(yaw_error_deg, 0.05) << "odometry was exact and so are the walls";
    } else {
      // The check above can fail: without the width gate the facet is a wall
      // and turns the pose towards the bearing it was mapped from.
      EXPECT_EQ(r->landmarks_matched, 3u);
      EXPECT_GT(yaw_error_deg, 0.3);
    }
  }
}

TEST(Localize, AFrameWithoutLandmarksChangesNothing) {
  Drive run;
  Eigen::Matrix3d cov = Eigen::Vector3d(0.0025, 0.0025, 1e-4).asDiagonal();
  run.move(step(1.0), step(0.97), cov);
  const Eigen::Matrix3d predicted = pose_covariance(run.store);
  const Eigen::Isometry3d before = pose_of(run.store);
  auto r = run.look({floor_plane()});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->landmarks_matched, 0u);
  EXPECT_EQ(pose_covariance(run.store), predicted);
  EXPECT_TRUE(pose_of(run.store).isApprox(before, 1e-12));
}

TEST(Localize, AKidnappedRobotIsDetectedAsLostAndMapsNothing) {
  Drive run;
  // Carried 1.5 m and turned 40° without a word from odometry.
  run.truth = robot_at(3.0, 2.2, 0.3 + 40 * M_PI / 180);
  const std::size_t beliefs_before = run.store.size();
  bool lost = false;
  int frames = 0;
  for (; frames < 6 && !lost; ++frames) {
    auto r = run.look(room());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->landmarks_matched, 0u) << "no wall is where the map has one";
    lost = r->lost;
    EXPECT_EQ(r->note, lost ? "LOST after 3 frames that disagree with the map: most walls in view are not the map's (rediscovery, §3.7)" : "");
  }
  ASSERT_TRUE(lost) << "still sure of itself after " << frames << " frames";
  EXPECT_EQ(frames, 3) << "RevisionConfig::lost_after_frames";
  const Eigen::Matrix3d c = pose_covariance(run.store);
  EXPECT_GT(std::sqrt(c(0, 0)), 5.0) << "lost: the covariance says it";
  // What the frames before the verdict mapped at the wrong pose went with
  // it; a frame after it maps nothing.
  EXPECT_EQ(run.store.size(), beliefs_before);
  auto r = run.look(room());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->added + r->merged, 0u);
  EXPECT_EQ(run.store.size(), beliefs_before);
}

// A cabinet against the west wall: what tells the room's (0, 0) corner from
// its (5, 4) one, which look alike (the room is symmetric under a half turn).
WorldPlane cabinet() { return {{1, 0, 0}, 0.6, {0.6, 3.2, 0.5}, 0.8}; }

// §3.7: a lost robot looks for a corner again; the corner it finds is one
// of the map's, told apart from the others by what else is in view, or, when
// nothing tells them apart, it stays lost (a guess is no relocalization).
void lose_and_find(bool with_cabinet, bool& lost_before, Eigen::Isometry3d& found, Eigen::Isometry3d& truth, double& sigma_after,
                   std::string* adopt_note = nullptr) {
  RevisionConfig config;
  config.adopt_world_frame_on_sight = false;  // as the brain runs it: state 14 adopts
  auto made = BeliefStore::from_program("r1", symmbot(), config);
  if (!made) throw std::runtime_error(made.error().message);
  BeliefStore& s = *made;
  const Eigen::Isometry3d start = robot_at(1.0, 1.0, 0.3);
  std::uint64_t seq = 1;
  std::vector<WorldPlane> first_view{floor_plane(), west_wall(), south_wall(), east_wall()};
  if (with_cabinet) first_view.push_back(cabinet());
  Observation first = frame(seq++, first_view, start, true, true);
  first.odom_T_robot = Eigen::Isometry3d::Identity();
  if (!s.revise(first) || !s.apply(StoreCommand::AdoptWorldFrame, seq++) || !s.world_frame_known()) throw std::runtime_error("no world frame");
  Observation more = frame(seq++, {floor_plane(), north_wall(), east_wall()}, start, false, true);
  more.odom_T_robot = Eigen::Isometry3d::Identity();
  if (!s.revise(more)) throw std::runtime_error("revise");
  // Kidnapped: carried to (2.5, 2.5), turned 120°; odometry still says identity.
  truth = robot_at(2.5, 2.5, 0.3 + 120 * M_PI / 180);
  lost_before = false;
  for (int i = 0; i < 5 && !lost_before; ++i) {
    Observation o = frame(seq++, room(), truth, false, true);
    o.odom_T_robot = Eigen::Isometry3d::Identity();
    auto r = s.revise(o);
    if (!r) throw std::runtime_error(r.error().message);
    lost_before = r->lost;
  }
  // It sees the (0, 0) corner: the west, south and east walls (and the cabinet).
  Observation corner = frame(seq++, first_view, truth, true, true);
  corner.odom_T_robot = Eigen::Isometry3d::Identity();
  if (!s.revise(corner)) throw std::runtime_error("revise");
  auto adopted = s.apply(StoreCommand::AdoptWorldFrame, seq++);
  if (!adopted) throw std::runtime_error(adopted.error().message);
  if (adopt_note) *adopt_note = adopted->note;
  found = pose_of(s);
  sigma_after = std::sqrt(pose_covariance(s)(0, 0));
}

TEST(Localize, ALostRobotRelocalizesFromACornerOfTheMap) {
  bool lost = false;
  Eigen::Isometry3d found, truth;
  double sigma = 0;
  std::string note;
  lose_and_find(true, lost, found, truth, sigma, &note);
  ASSERT_TRUE(lost);
  EXPECT_TRUE(note.starts_with("relocalized at (2.50, 2.50) m")) << note;
  EXPECT_LT((found.translation() - truth.translation()).head<2>().norm(), 0.01);
  EXPECT_LT(std::abs(std::remainder(yaw_of(found) - yaw_of(truth), 2 * M_PI)), 0.01);
  EXPECT_LT(sigma, 0.05) << "found again";
}

TEST(Localize, ACornerThatAnotherCornerOfTheMapCouldBeLeavesItLost) {
  // Without the cabinet the (0, 0) and (5, 4) corners explain the view alike.
  bool lost = false;
  Eigen::Isometry3d found, truth;
  double sigma = 0;
  std::string note;
  lose_and_find(false, lost, found, truth, sigma, &note);
  ASSERT_TRUE(lost);
  EXPECT_GT(sigma, 5.0) << "a guess among look-alike corners is no relocalization";
  EXPECT_NE(note.find("still lost: relocalize: ambiguous: 2 corners of the map"), std::string::npos) << "the report says why: " << note;
}

TEST(Localize, ARoomEnteredForTheFirstTimeIsNotLost) {
  // Odometry takes the robot 10 m east into another room: all its walls are
  // new, and no wall of the map is in view there.
  Drive run;
  Eigen::Matrix3d cov = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  run.move(step(0.0, -0.3 - M_PI / 2), step(0.0, -0.3 - M_PI / 2), cov);  // face east (+X)
  run.move(step(10.0), step(10.0), cov);
  auto shifted = [](WorldPlane w) {
    w.offset_m += 10.0 * w.normal.x();
    w.centroid.x() += 10.0;
    return w;
  };
  for (int i = 0; i < 5; ++i) {
    auto r = run.look({floor_plane(), shifted(west_wall()), shifted(north_wall()), shifted(south_wall()), shifted(east_wall())});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_FALSE(r->lost) << "frame " << i;
  }
  EXPECT_LT(std::sqrt(pose_covariance(run.store)(0, 0)), 1.0);
}

TEST(Localize, NewWallsAloneAreNotLost) {
  // Exploring: walls never seen before, but some of the map's too.
  Drive run;
  Eigen::Matrix3d cov = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  for (int i = 0; i < 5; ++i) {
    run.move(step(0.2), step(0.2), cov);
    WorldPlane panel = west_wall();
    panel.normal = Eigen::Vector3d(std::cos(0.6), std::sin(0.6), 0);
    panel.offset_m = 1.0 + 0.3 * i;
    panel.centroid = panel.normal * panel.offset_m + Eigen::Vector3d(0, 0, 1);
    auto r = run.look({floor_plane(), panel, south_wall()});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_FALSE(r->lost);
  }
  EXPECT_LT(std::sqrt(pose_covariance(run.store)(1, 1)), 0.05);
}


// --- The floor map in relocalization (§3.7; §5.3: the floor map is the map
// too). The scene is lose_and_find's with the cabinet, whose (0, 0) corner
// the walls alone pick out; what changes is the floor: the map's, laid in
// as the world frame is adopted, and the one the corner's frame sees.

bool in_room(const Eigen::Vector2d& xy) { return xy.x() > 0 && xy.x() < 5 && xy.y() > 0 && xy.y() < 4; }

// Where lose_and_find's robot is carried and sees the (0, 0) corner from.
Eigen::Isometry3d kidnapped() { return robot_at(2.5, 2.5, 0.3 + 120 * M_PI / 180); }

// The floor seen from `world_T_robot` as perception reports it (§5.3.2): the
// robot frame's 5 cm cells whose centres are on floor (`on_floor`, world xy)
// within the camera's wedge (+Y forward), and per column band the farthest
// point of the floor run out from the robot: an obstacle edge where the
// floor ends within range.
template <class OnFloor>
wp::FloorScan floor_seen(const Eigen::Isometry3d& world_T_robot, OnFloor on_floor, double min_m = 0.4, double max_m = 4.0,
                         double half_fov_rad = 29 * M_PI / 180, int bands = 40) {
  wp::FloorScan scan;
  auto world = [&](const Eigen::Vector2d& r) { return Eigen::Vector2d((world_T_robot * Eigen::Vector3d(r.x(), r.y(), 0)).head<2>()); };
  const int n = static_cast<int>(std::ceil(max_m / scan.cell_m));
  for (int i = -n; i < n; ++i)
    for (int j = -n; j < n; ++j) {
      const Eigen::Vector2d c((i + 0.5) * scan.cell_m, (j + 0.5) * scan.cell_m);
      if (c.norm() < min_m || c.norm() > max_m || std::abs(std::atan2(c.x(), c.y())) > half_fov_rad || !on_floor(world(c))) continue;
      scan.floor_xy.push_back(c.cast<float>());
    }
  const double step_m = 0.01;
  for (int b = 0; b < bands; ++b) {
    const double bearing = -half_fov_rad + (b + 0.5) * 2 * half_fov_rad / bands;
    const Eigen::Vector2d dir(std::sin(bearing), std::cos(bearing));
    if (!on_floor(world(min_m * dir))) continue;
    double r = min_m;
    while (r + step_m <= max_m && on_floor(world((r + step_m) * dir))) r += step_m;
    wp::FloorScan::Edge e;
    e.xy = (r * dir).cast<float>();
    e.range_m = static_cast<float>(r);
    e.obstacle = r + step_m <= max_m;
    scan.boundary.push_back(e);
  }
  return scan;
}

// The share of a scan's floor cells, placed at `world_T_robot`, on the map's free floor.
double share_on_free(const mapping::FloorMap& map, const Eigen::Isometry3d& world_T_robot, const wp::FloorScan& scan) {
  std::size_t on = 0;
  for (const auto& f : scan.floor_xy) on += map.at((world_T_robot * Eigen::Vector3d(f.x(), f.y(), 0)).head<2>()) == mapping::Occupancy::Free ? 1 : 0;
  return scan.floor_xy.empty() ? 0.0 : static_cast<double>(on) / static_cast<double>(scan.floor_xy.size());
}

struct Refound {
  bool lost_before = false;
  Eigen::Isometry3d found = Eigen::Isometry3d::Identity();
  double sigma_after = 0;
  mapping::FloorMap floor_map;
};

// lose_and_find with the cabinet, the map's floor where `mapped_floor` says
// (one all-round scan of it from the start pose) and the corner seen with
// the floor `corner_view`.
template <class MappedFloor>
Refound lose_and_find_over_floor(MappedFloor mapped_floor, const wp::FloorScan& corner_view) {
  RevisionConfig config;
  config.adopt_world_frame_on_sight = false;
  auto made = BeliefStore::from_program("r1", symmbot(), config);
  if (!made) throw std::runtime_error(made.error().message);
  BeliefStore& s = *made;
  const Eigen::Isometry3d start = robot_at(1.0, 1.0, 0.3);
  std::uint64_t seq = 1;
  const std::vector<WorldPlane> first_view{floor_plane(), west_wall(), south_wall(), east_wall(), cabinet()};
  Observation first = frame(seq++, first_view, start, true, true);
  first.odom_T_robot = Eigen::Isometry3d::Identity();
  first.wps.floor_scan = floor_seen(start, mapped_floor, 0.0, 8.0, M_PI, 0);
  if (!s.revise(first) || !s.apply(StoreCommand::AdoptWorldFrame, seq++) || !s.world_frame_known()) throw std::runtime_error("no world frame");
  Observation more = frame(seq++, {floor_plane(), north_wall(), east_wall()}, start, false, true);
  more.odom_T_robot = Eigen::Isometry3d::Identity();
  if (!s.revise(more)) throw std::runtime_error("revise");
  Refound out;
  const Eigen::Isometry3d truth = kidnapped();
  for (int i = 0; i < 5 && !out.lost_before; ++i) {
    Observation o = frame(seq++, room(), truth, false, true);
    o.odom_T_robot = Eigen::Isometry3d::Identity();
    auto r = s.revise(o);
    if (!r) throw std::runtime_error(r.error().message);
    out.lost_before = r->lost;
  }
  Observation corner = frame(seq++, first_view, truth, true, true);
  corner.odom_T_robot = Eigen::Isometry3d::Identity();
  corner.wps.floor_scan = corner_view;
  if (!s.revise(corner) || !s.apply(StoreCommand::AdoptWorldFrame, seq++)) throw std::runtime_error("revise");
  out.found = pose_of(s);
  out.sigma_after = std::sqrt(pose_covariance(s)(0, 0));
  out.floor_map = s.floor_map();
  return out;
}

// The view of the (0, 0) corner from kidnapped(): the room's floor up to the walls.
wp::FloorScan corner_floor() { return floor_seen(kidnapped(), in_room); }

TEST(Localize, ACornerWhoseFloorAgreesWithTheFloorMapRelocalizes) {
  // The control of the three below: the map's floor is the room's, and the
  // view's floor lies on it with its edges at the walls.
  const wp::FloorScan view = corner_floor();
  ASSERT_GE(view.floor_xy.size(), 50u);
  ASSERT_GE(view.boundary.size(), 10u);
  const Refound r = lose_and_find_over_floor(in_room, view);
  ASSERT_TRUE(r.lost_before);
  EXPECT_GT(share_on_free(r.floor_map, kidnapped(), view), 0.95) << "the scene: the view's floor on the map's";
  EXPECT_LT((r.found.translation() - kidnapped().translation()).head<2>().norm(), 0.01);
  EXPECT_LT(std::abs(std::remainder(yaw_of(r.found) - yaw_of(kidnapped()), 2 * M_PI)), 0.01);
  EXPECT_LT(r.sigma_after, 0.05) << "found again: the floor map agrees with the corner";
}

TEST(Localize, ACornerThatPutsTheRobotOffTheMapsFreeFloorLeavesItLost) {
  // The map has no floor within 0.5 m of where the corner puts the robot (a
  // crate stood there when it was mapped): it cannot stand there. The floor
  // underfoot is not in view; free floor within 0.3 m would have done.
  const Eigen::Vector2d at = kidnapped().translation().head<2>();
  auto mapped = [&](const Eigen::Vector2d& xy) { return in_room(xy) && (xy - at).norm() > 0.5; };
  const wp::FloorScan view = corner_floor();
  const Refound r = lose_and_find_over_floor(mapped, view);
  ASSERT_TRUE(r.lost_before);
  EXPECT_NE(r.floor_map.at(at), mapping::Occupancy::Free) << "the scene";
  EXPECT_GT(share_on_free(r.floor_map, kidnapped(), view), 0.9) << "the scene: only the robot's place contradicts";
  EXPECT_GT(r.sigma_after, 5.0) << "a corner that puts the robot off the floor map's free floor is refused: still lost";
}

TEST(Localize, ACornerThatPutsTheViewsFloorOffTheMapsFreeFloorLeavesItLost) {
  // The map has no floor in the quarter x < 2, y < 2 (never seen there):
  // most of the floor the corner's view sees lies there. Under 70 % of the
  // view's floor cells on the map's free floor refutes the corner.
  auto mapped = [](const Eigen::Vector2d& xy) { return in_room(xy) && !(xy.x() < 2 && xy.y() < 2); };
  const wp::FloorScan view = corner_floor();
  const Refound r = lose_and_find_over_floor(mapped, view);
  ASSERT_TRUE(r.lost_before);
  EXPECT_EQ(r.floor_map.at(kidnapped().translation().head<2>()), mapping::Occupancy::Free) << "the scene: the robot stands on free floor";
  EXPECT_LT(share_on_free(r.floor_map, kidnapped(), view), 0.6) << "the scene";
  EXPECT_GT(r.sigma_after, 5.0) << "a corner whose view's floor is not the map's is refused: still lost";
}

TEST(Localize, ACornerThatPutsTheViewsObstacleEdgesInsideTheMapsFreeFloorLeavesItLost) {
  // The view's floor ends 1.2 m ahead at something too low to be a wall
  // plane, across the whole view, where the map has open floor all around:
  // every obstacle edge deep (0.15 m) inside free floor refutes the corner.
  const Eigen::Isometry3d robot_T_world = kidnapped().inverse();
  auto seen_floor = [&](const Eigen::Vector2d& xy) { return in_room(xy) && (robot_T_world * Eigen::Vector3d(xy.x(), xy.y(), 0)).y() < 1.2; };
  const wp::FloorScan view = floor_seen(kidnapped(), seen_floor);
  ASSERT_GE(view.floor_xy.size(), 50u);
  ASSERT_GE(view.boundary.size(), 10u);
  const Refound r = lose_and_find_over_floor(in_room, view);
  ASSERT_TRUE(r.lost_before);
  EXPECT_GT(share_on_free(r.floor_map, kidnapped(), view), 0.95) << "the scene: only the edges contradict";
  for (const auto& e : view.boundary) {
    ASSERT_TRUE(e.obstacle);
    const Eigen::Vector2d xy = (kidnapped() * Eigen::Vector3d(e.xy.x(), e.xy.y(), 0)).head<2>();
    EXPECT_EQ(r.floor_map.at(xy + Eigen::Vector2d(0.15, 0.15)), mapping::Occupancy::Free) << "the scene: the edge inside free floor";
  }
  EXPECT_GT(r.sigma_after, 5.0) << "a corner whose view's obstacles stand on the map's open floor is refused: still lost";
}

// --- A landmark's sigma and the pose that placed it (§5.4): the part of a
// view's sigma the placing pose contributes is shared by every view from
// that pose, so it does not average out over views.

// The one world-frame plane belief whose normal is within 5° of `normal`; null if none or several.
const Belief* plane_facing(const BeliefStore& s, const Eigen::Vector3d& normal) {
  const Belief* found = nullptr;
  for (BeliefId id : s.ids_of(BeliefType::Plane)) {
    const Belief* b = s.find(id);
    if (b->frame != Frame::World || b->as<PlaneValue>().normal.dot(normal) < std::cos(5 * M_PI / 180)) continue;
    if (found) return nullptr;
    found = b;
  }
  return found;
}

// A board on the north wall, 0.4 x 0.6 m: too small a plane to localize
// against (localize_min_area_m2), so seeing it again corrects no pose.
WorldPlane board() { return {{0, -1, 0}, -3.9, {0.7, 3.9, 0.8}, 0.24, 0.01, 0.4}; }

TEST(Localize, ANewPlaneSeenAgainFromOneUncertainPoseIsNoSurerThanThatPose) {
  Drive run;
  // 1 m forward, odometry 10 cm (1 sigma) along and across and 2° in yaw unsure.
  const Eigen::Matrix3d cov = Eigen::Vector3d(0.01, 0.01, std::pow(2.0 * M_PI / 180, 2)).asDiagonal();
  run.move(step(1.0), step(1.0), cov);
  ASSERT_EQ(plane_facing(run.store, board().normal), nullptr) << "the scene: the board is not in the map";
  const Eigen::Matrix3d predicted = pose_covariance(run.store);
  // Seen 10 times from the one pose (with the floor, which constrains no
  // pose either): every view is placed by that pose, off by the same.
  std::vector<double> sigma;
  for (int i = 0; i < 10; ++i) {
    auto r = run.look({floor_plane(), board()});
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->landmarks_matched, 0u);
    const Belief* b = plane_facing(run.store, board().normal);
    ASSERT_NE(b, nullptr) << "view " << i + 1 << ": one belief, merged into";
    sigma.push_back(b->sigma<PlaneSigma>().offset_m);
  }
  EXPECT_TRUE(pose_covariance(run.store).isApprox(predicted, 1e-12)) << "the scene: the pose stayed as uncertain";
  // After the first view: the fit's 1 cm and the pose's ~10 cm across the
  // board (y) and its yaw's 2° over the 0.7 m lever.
  const double pose_part = std::sqrt(predicted(1, 1) + 0.7 * 0.7 * predicted(2, 2));
  EXPECT_NEAR(sigma.front(), std::hypot(0.01, pose_part), 0.005) << "the scene: the pose, not the fit, makes the sigma";
  // Inverse-variance fusion of independent views would give sigma / sqrt(N)
  // (0.033 m after 10): the pose's part is in every view and stays.
  for (std::size_t i = 1; i < sigma.size(); ++i)
    EXPECT_GE(sigma[i], 0.95 * pose_part) << "view " << i + 1 << " (independent views would give " << sigma.front() / std::sqrt(i + 1.0) << ")";
}

// --- The floor map in staying localized (§3.7; §5.3: the floor map is the
// map too): a robot carried along a wall sees that wall where the map has
// it, so its walls match; the floor ahead of it ends too soon.

// How many of the scan's obstacle edges, placed at `world_T_robot`, lie
// 0.15 m deep inside the map's free floor (free all round), of how many.
std::pair<std::size_t, std::size_t> edges_deep_in_free_floor(const mapping::FloorMap& map, const Eigen::Isometry3d& world_T_robot,
                                                             const wp::FloorScan& scan) {
  std::size_t deep = 0, edges = 0;
  for (const auto& e : scan.boundary) {
    if (!e.obstacle) continue;
    ++edges;
    const Eigen::Vector2d xy = (world_T_robot * Eigen::Vector3d(e.xy.x(), e.xy.y(), 0)).head<2>();
    int free = 0;
    for (double dx : {-0.15, 0.0, 0.15})
      for (double dy : {-0.15, 0.0, 0.15}) free += map.at(xy + Eigen::Vector2d(dx, dy)) == mapping::Occupancy::Free ? 1 : 0;
    deep += free == 9 ? 1 : 0;
  }
  return {deep, edges};
}

struct AlongTheWall {
  std::vector<FrameReport> reports;  // one per frame after the start, up to the first lost one
  std::pair<std::size_t, std::size_t> deep_edges;  // of the first such frame, as the map had it
  bool map_unchanged = false;  // the floor map after the frames is the one before them
  double sigma_after = 0;      // the pose's x sigma after them
};

// The robot maps the room's floor (one all-round scan) as it adopts the world
// frame at (0.8, 1.0) facing north along the west wall, then looks north up
// to 6 times: the floor, the west wall and the north wall, and the floor up
// to the walls. Carried `carried_m` north first, odometry unaware. With
// `uncertain_m`, odometry first grows the pose's sigma to it (no motion) and
// the frames show no north wall (nothing corrects the pose along the west
// wall): only their floor, ending at the north wall, says where it is.
AlongTheWall along_the_west_wall(double carried_m, double uncertain_m = 0.0) {
  BeliefStore s = Drive::made({});
  const Eigen::Isometry3d start = robot_at(0.8, 1.0, 0.0);  // +Y forward: facing north
  std::uint64_t seq = 1;
  Observation first = frame(seq++, {floor_plane(), west_wall(), south_wall(), north_wall()}, start, true, true);
  first.odom_T_robot = Eigen::Isometry3d::Identity();
  first.wps.floor_scan = floor_seen(start, in_room, 0.0, 8.0, M_PI, 0);
  if (!s.revise(first) || !s.world_frame_known()) throw std::runtime_error("no world frame");
  AlongTheWall out;
  const mapping::FloorMap mapped = s.floor_map();
  const Eigen::Isometry3d truth = robot_at(0.8, 1.0 + carried_m, 0.0);
  std::vector<WorldPlane> planes{floor_plane(), west_wall(), north_wall()};
  if (uncertain_m > 0) {
    const double v = uncertain_m * uncertain_m;
    if (!s.motion_update(seq++, Eigen::Isometry3d::Identity(), Eigen::Vector3d(v, v, 1e-6).asDiagonal())) throw std::runtime_error("motion");
    planes.pop_back();
  }
  for (int i = 0; i < 6; ++i) {
    Observation o = seen_from(seq++, planes, truth, Eigen::Isometry3d::Identity());
    o.wps.floor_scan = floor_seen(truth, in_room);
    if (i == 0) out.deep_edges = edges_deep_in_free_floor(mapped, start, o.wps.floor_scan);
    auto r = s.revise(o);
    if (!r) throw std::runtime_error(r.error().message);
    out.reports.push_back(*r);
    if (r->lost) break;
  }
  out.map_unchanged = s.floor_map() == mapped;
  out.sigma_after = std::sqrt(pose_covariance(s)(0, 0));
  return out;
}

TEST(Localize, ARobotCarriedAlongAWallIsLostByItsFloorEndingWhereTheMapHasOpenFloor) {
  // Carried 1.5 m north: the west wall is where the map has it, the north
  // wall 1.5 m ahead instead of 3 m, and the floor with it.
  const AlongTheWall r = along_the_west_wall(1.5);
  const auto [deep, edges] = r.deep_edges;
  ASSERT_GE(edges, 10u) << "the scene";
  EXPECT_GT(5 * deep, edges) << "the scene: over 20 % of the view's edges deep in the map's free floor";
  ASSERT_FALSE(r.reports.empty());
  for (const FrameReport& f : r.reports) EXPECT_GE(f.landmarks_matched, 1u) << "frame " << f.seq << ": the west wall still matches";
  EXPECT_TRUE(r.reports.back().lost) << "still sure of itself after " << r.reports.size() << " frames";
  EXPECT_EQ(r.reports.size(), 3u) << "RevisionConfig::lost_after_frames";
  EXPECT_GT(r.sigma_after, 5.0) << "lost: the covariance says it";
  // Nor did the frames before the verdict paint their floor over the map's
  // (beliefs they placed go when it is lost; painted floor would not).
  EXPECT_TRUE(r.map_unchanged);
}

TEST(Localize, ARobotNotCarriedSeesTheFloorTheMapHasAndStaysLocalized) {
  // The control of the one above: the same frames from where odometry says.
  const AlongTheWall r = along_the_west_wall(0.0);
  const auto [deep, edges] = r.deep_edges;
  ASSERT_GE(edges, 10u) << "the scene";
  EXPECT_EQ(deep, 0u) << "the scene: the floor ends at the walls";
  ASSERT_EQ(r.reports.size(), 6u);
  for (const FrameReport& f : r.reports) {
    EXPECT_GE(f.landmarks_matched, 2u) << "frame " << f.seq;
    EXPECT_FALSE(f.lost) << "frame " << f.seq;
  }
  EXPECT_LT(r.sigma_after, 0.05);
  EXPECT_FALSE(r.map_unchanged) << "frames that agree with the floor map paint their floor into it";
}

TEST(Localize, AnUncertainPoseWhoseFloorEndsWithinItsSigmaOfTheMapsIsNotLost) {
  // Carried 0.25 m north, its pose uncertain by 0.2 m: the floor ending
  // 0.25 m short of the map's north wall is within 2 sigma of it.
  const AlongTheWall r = along_the_west_wall(0.25, 0.2);
  const auto [deep, edges] = r.deep_edges;
  ASSERT_GE(edges, 10u) << "the scene";
  EXPECT_GT(5 * deep, edges) << "the scene: over 20 % of the view's edges 0.15 m deep in the map's free floor";
  ASSERT_EQ(r.reports.size(), 6u);
  for (const FrameReport& f : r.reports) EXPECT_FALSE(f.lost) << "frame " << f.seq;
}

TEST(Localize, ASurePoseWhoseFloorEndsBeyondItsSigmaOfTheMapsIsLost) {
  // The control: the same frames with the pose sure to 2 cm.
  const AlongTheWall r = along_the_west_wall(0.25, 0.02);
  ASSERT_FALSE(r.reports.empty());
  EXPECT_TRUE(r.reports.back().lost) << "still sure of itself after " << r.reports.size() << " frames";
  EXPECT_EQ(r.reports.size(), 3u);
}

}  // namespace
}  // namespace wpca::beliefs
