// Landmark localization (thesis §5.4, Algorithms 9-12): the pose belief as an
// EKF once the world frame is known. The scenes are the 5 x 4 m room of
// scenes.hpp; odometry and truth differ as the Create's do (§3.6.8.1).
#include <gtest/gtest.h>

#include <cmath>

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
void lose_and_find(bool with_cabinet, bool& lost_before, Eigen::Isometry3d& found, Eigen::Isometry3d& truth, double& sigma_after) {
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
  if (!s.revise(corner) || !s.apply(StoreCommand::AdoptWorldFrame, seq++)) throw std::runtime_error("revise");
  found = pose_of(s);
  sigma_after = std::sqrt(pose_covariance(s)(0, 0));
}

TEST(Localize, ALostRobotRelocalizesFromACornerOfTheMap) {
  bool lost = false;
  Eigen::Isometry3d found, truth;
  double sigma = 0;
  lose_and_find(true, lost, found, truth, sigma);
  ASSERT_TRUE(lost);
  EXPECT_LT((found.translation() - truth.translation()).head<2>().norm(), 0.01);
  EXPECT_LT(std::abs(std::remainder(yaw_of(found) - yaw_of(truth), 2 * M_PI)), 0.01);
  EXPECT_LT(sigma, 0.05) << "found again";
}

TEST(Localize, ACornerThatAnotherCornerOfTheMapCouldBeLeavesItLost) {
  // Without the cabinet the (0, 0) and (5, 4) corners explain the view alike.
  bool lost = false;
  Eigen::Isometry3d found, truth;
  double sigma = 0;
  lose_and_find(false, lost, found, truth, sigma);
  ASSERT_TRUE(lost);
  EXPECT_GT(sigma, 5.0) << "a guess among look-alike corners is no relocalization";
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

}  // namespace
}  // namespace wpca::beliefs
