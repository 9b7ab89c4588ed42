// Motion (thesis §3.6.8.1, §5.4.1): bias compensation against Table 3.1 and
// Eq. 3.3, the Algorithm 9 motion update, MotionService on the simulated
// Create, and resuming the simulated drive.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "wpca/motion/motion.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::motion {
namespace {

using robot::sim::DifferentialDrive;
using robot::sim::DriveState;
using robot::sim::Pose2;
using robot::sim::World;

constexpr double kDeg = M_PI / 180.0;

const World& lab() {
  static const World world = [] {
    auto w = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
    if (!w) throw std::runtime_error(w.error().message);
    return *w;
  }();
  return world;
}

// A service on a simulated drive; nullptr world: nothing to bump into.
MotionService sim_service(std::uint64_t seed, bool compensate = true, const World* world = nullptr, Pose2 start = {}) {
  MotionConfig config;
  config.compensate = compensate;
  return MotionService(std::make_unique<SimBase>(std::make_unique<DifferentialDrive>(world, start, seed)), config);
}

const DifferentialDrive& drive_of(const MotionService& service) {
  return dynamic_cast<const SimBase&>(service.base()).drive();
}

// ---- Compensation (§3.6.8.1) ----

TEST(Compensation, RotationInvertsTable31) {
  const MotionModel model;
  for (double wanted : {10.0, 30.0, 45.0, 60.0, 90.0, 135.0, -10.0, -30.0, -45.0, -60.0, -90.0, -135.0}) {
    const double c = compensate_rotation_deg(wanted, model);
    EXPECT_NEAR(c + model.rotation_error(c).mean_deg, wanted, 1e-6) << wanted;
    // Every row of Table 3.1 falls short of the command (the error opposes the
    // motion), so the compensated command is larger in magnitude.
    EXPECT_GT(std::abs(c), std::abs(wanted)) << wanted;
    EXPECT_EQ(c > 0, wanted > 0) << wanted;
  }
  EXPECT_EQ(compensate_rotation_deg(0.0, model), 0.0);
}

TEST(Compensation, NinetyDegreesNeedsAboutNinetyOneAndAQuarter) {
  const MotionModel model;
  const double c = compensate_rotation_deg(90.0, model);
  EXPECT_NEAR(c, 91.25, 0.2);
  // Between the 90° and 180° rows the error is linear: 90 + x - 1.25 - 8.1 x / 90 = 90.
  EXPECT_NEAR(c, 90.0 + 1.25 / (1.0 - 8.1 / 90.0), 1e-6);
  // -90° executes 2.95° short of the command's magnitude (the -90 row), so the command is beyond -90.
  EXPECT_LT(compensate_rotation_deg(-90.0, model), -92.0);
}

TEST(Compensation, TranslationDividesByEquation33) {
  const MotionModel model;
  EXPECT_NEAR(compensate_translation_m(0.9706, model), 1.0, 1e-12);
  EXPECT_NEAR(compensate_translation_m(-2.0, model), -2.0 / 0.9706, 1e-12);
  EXPECT_EQ(compensate_translation_m(0.0, model), 0.0);
}

// ---- SimBase: compensation removes the simulated bias ----

double mean_rotation_deg(bool compensate) {
  MotionService service = sim_service(31, compensate);
  double sum = 0.0;
  for (int i = 0; i < 200; ++i) {
    const auto out = service.execute({Control::Kind::Rotate, 90.0 * kDeg});
    EXPECT_TRUE(out.has_value());
    sum += out->report.executed_deg;
  }
  return sum / 200.0;
}

TEST(SimBase, CompensatedRotationIsUnbiased) {
  EXPECT_NEAR(mean_rotation_deg(true), 90.0, 0.3);
  EXPECT_NEAR(mean_rotation_deg(false), 90.0 - 1.25, 0.3);  // Table 3.1: 90° -> -1.25° mean
}

// Distance moved along the heading, from the true poses (not the report, so
// the drift across the heading does not count).
double mean_translation_m(bool compensate) {
  MotionService service = sim_service(32, compensate);
  double sum = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Pose2 before = drive_of(service).pose();
    const auto out = service.execute({Control::Kind::Translate, 1.0});
    EXPECT_TRUE(out.has_value());
    EXPECT_FALSE(out->report.bumped);
    const Pose2& after = drive_of(service).pose();
    sum += (Eigen::Vector2d(after.x_m, after.y_m) - Eigen::Vector2d(before.x_m, before.y_m)).dot(before.forward());
  }
  return sum / 200.0;
}

TEST(SimBase, CompensatedTranslationIsUnbiased) {
  EXPECT_NEAR(mean_translation_m(true), 1.0, 0.005);
  EXPECT_NEAR(mean_translation_m(false), 0.9706, 0.005);  // Eq. 3.3
}

TEST(SimBase, ReportsWhatTheDriveDid) {
  SimBase base(std::make_unique<DifferentialDrive>(nullptr, Pose2{}, 3));
  const BaseReport r = base.rotate_deg(45.0);
  EXPECT_FALSE(r.bumped);
  EXPECT_NEAR(base.drive().pose().yaw_rad, r.executed_deg * kDeg, 1e-12);
  EXPECT_EQ(r.executed_m, 0.0);
  EXPECT_TRUE(base.has_truth());
  EXPECT_TRUE(base.truth().isApprox(base.drive().pose().isometry()));
}

// act(), the motion stage of a cycle: radians for rotations, metres for
// translations, whatever units the base speaks.
TEST(Act, ReportsRotationsInRadiansAndTranslationsInMetres) {
  MotionService service = sim_service(7, true);
  const auto turn = act(service, {Control::Kind::Rotate, 0.5});
  ASSERT_TRUE(turn.has_value());
  EXPECT_NEAR(turn->executed_rad, 0.5, 0.1);  // Table 3.1 noise is a few degrees at most
  EXPECT_EQ(turn->executed_m, 0.0);
  EXPECT_NEAR(Eigen::AngleAxisd(turn->truth_T_robot.linear()).angle(), std::abs(turn->executed_rad), 1e-9);
  EXPECT_TRUE(turn->has_truth);
  const auto drive = act(service, {Control::Kind::Translate, 0.4});
  ASSERT_TRUE(drive.has_value());
  EXPECT_NEAR(drive->executed_m, 0.4, 0.05);
  EXPECT_EQ(drive->executed_rad, 0.0);
  EXPECT_TRUE(drive->odometry.isometry().isApprox(service.odometry().isometry()));
  EXPECT_FALSE(act(service, {Control::Kind::Rotate, 7.0}).has_value());  // beyond 2π
}

// ---- Algorithm 9 (§5.4.1) ----

TEST(Algorithm9, TranslationMovesAlongRobotPlusY) {
  const MotionModel model;
  const PoseEstimate a = update_pose({}, {Control::Kind::Translate, 1.0}, model);
  // Forward along +Y, and the expected drift (not compensated) to the robot's +X.
  EXPECT_NEAR(a.x_m, model.drift_per_m, 1e-12);
  EXPECT_NEAR(a.y_m, 1.0, 1e-12);
  EXPECT_NEAR(a.yaw_rad, 0.0, 1e-12);
  PoseEstimate west;
  west.yaw_rad = M_PI / 2;
  const PoseEstimate b = update_pose(west, {Control::Kind::Translate, 1.0}, model);
  EXPECT_NEAR(b.x_m, -1.0, 1e-12);
  EXPECT_NEAR(b.y_m, model.drift_per_m, 1e-12);  // facing -X, the robot's +X is world +Y
  // Backwards from yaw 0 goes -Y, drifting to +X all the same (robot/sim's drive).
  const PoseEstimate back = update_pose({}, {Control::Kind::Translate, -0.5}, model);
  EXPECT_NEAR(back.y_m, -0.5, 1e-12);
  EXPECT_NEAR(back.x_m, 0.5 * model.drift_per_m, 1e-12);
}

TEST(Algorithm9, RotationTurnsAndWraps) {
  const MotionModel model;
  PoseEstimate p;
  p.yaw_rad = 170 * kDeg;
  const PoseEstimate q = update_pose(p, {Control::Kind::Rotate, 20 * kDeg}, model);
  EXPECT_NEAR(q.yaw_rad, -170 * kDeg, 1e-12);
  EXPECT_EQ(q.x_m, 0.0);
  EXPECT_EQ(q.y_m, 0.0);
  // Exactly -π is reported as π: the interval is (-π, π].
  p.yaw_rad = -M_PI / 2;
  EXPECT_NEAR(update_pose(p, {Control::Kind::Rotate, -M_PI / 2}, model).yaw_rad, M_PI, 1e-12);
  EXPECT_GT(update_pose(p, {Control::Kind::Rotate, -M_PI / 2}, model).yaw_rad, 0.0);
}

TEST(Algorithm9, RotationAddsTheTableVariance) {
  const MotionModel model;
  PoseEstimate p;
  p.covariance << 0.01, 0.002, 0.001, 0.002, 0.02, 0.003, 0.001, 0.003, 0.004;
  for (double deg : {90.0, -30.0, 45.0}) {
    const PoseEstimate q = update_pose(p, {Control::Kind::Rotate, deg * kDeg}, model);
    const double added = q.covariance(2, 2) - p.covariance(2, 2);
    EXPECT_NEAR(added, model.rotation_error(deg).variance_deg2 * kDeg * kDeg, 1e-15) << deg;
    // Nothing else changes: G = I for a rotation in place.
    Eigen::Matrix3d rest = q.covariance - p.covariance;
    rest(2, 2) = 0.0;
    EXPECT_LT(rest.cwiseAbs().maxCoeff(), 1e-15) << deg;
  }
  EXPECT_NEAR(update_pose({}, {Control::Kind::Rotate, 90 * kDeg}, model).covariance(2, 2), 0.4583 * kDeg * kDeg, 1e-15);
}

TEST(Algorithm9, TranslationCarriesYawUncertaintyIntoPosition) {
  const MotionModel model;
  PoseEstimate p;
  const double yaw_var = 0.01;
  p.covariance(2, 2) = yaw_var;
  const Eigen::Matrix3d s = update_pose(p, {Control::Kind::Translate, 2.0}, model).covariance;
  // From yaw 0 the heading is +Y: dx/dyaw = -d, and the drift is across (along X).
  // Both rates are drawn once per translation, so their variance grows with d².
  EXPECT_NEAR(s(0, 0), 4.0 * yaw_var + model.drift_variance * 4.0, 1e-15);
  EXPECT_NEAR(s(1, 1), model.along_variance * 4.0, 1e-15);
  EXPECT_NEAR(s(0, 1), 0.0, 1e-15);
  EXPECT_NEAR(s(0, 2), -2.0 * yaw_var, 1e-15);
  EXPECT_NEAR(s(1, 2), 0.0, 1e-15);
  EXPECT_NEAR(s(2, 2), yaw_var, 1e-15);
}

TEST(Algorithm9, CovarianceStaysPsdAndGrows) {
  const MotionModel model;
  PoseEstimate p;
  double trace = 0.0;
  const std::vector<Control> controls{{Control::Kind::Translate, 1.0}, {Control::Kind::Rotate, 30 * kDeg},
                                      {Control::Kind::Translate, 0.7}, {Control::Kind::Rotate, -90 * kDeg},
                                      {Control::Kind::Translate, -1.5}, {Control::Kind::Rotate, 135 * kDeg},
                                      {Control::Kind::Translate, 2.0}};
  for (const Control& u : controls) {
    p = update_pose(p, u, model);
    EXPECT_EQ(p.covariance, p.covariance.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p.covariance);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-15);
    EXPECT_GT(p.covariance.trace(), trace);
    trace = p.covariance.trace();
  }
}

TEST(Algorithm9, IsometryIsTheEstimate) {
  PoseEstimate p;
  p.x_m = 1.5;
  p.y_m = -2.0;
  p.yaw_rad = M_PI / 2;
  const Eigen::Isometry3d t = p.isometry();
  // Robot +Y (forward) points to world -X at yaw 90°.
  EXPECT_TRUE((t * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d(0.5, -2.0, 0), 1e-12));
}

// ---- MotionService on the simulated Create ----

// The 0.1% and 99.9% quantiles of chi-square(k) / k, by the Wilson-Hilferty
// approximation (chi-square(k) / k is about (1 - 2/(9k) + z sqrt(2/(9k)))^3
// for the standard normal's quantile z, +-3.0902 here; within 0.1% of the
// tables for k near 100).
std::pair<double, double> chi_square_over_k_bounds(int k) {
  constexpr double z = 3.090232306167813;  // the normal's 99.9% point
  const double a = 2.0 / (9.0 * k);
  return {std::pow(1 - a - z * std::sqrt(a), 3), std::pow(1 - a + z * std::sqrt(a), 3)};
}

// Four sides of a 1 m square, turning left: odometry closes the loop (its
// mean), the truth ends near the start, and the covariance predicts the spread.
TEST(MotionService, SquareClosesAndCovariancePredictsSpread) {
  constexpr int kRuns = 100;
  std::vector<Eigen::Vector2d> ends;
  PoseEstimate odometry;
  for (int run = 0; run < kRuns; ++run) {
    MotionService service = sim_service(5000 + static_cast<std::uint64_t>(run));
    for (int side = 0; side < 4; ++side) {
      ASSERT_TRUE(service.execute({Control::Kind::Translate, 1.0}).has_value());
      ASSERT_TRUE(service.execute({Control::Kind::Rotate, M_PI / 2}).has_value());
    }
    odometry = service.odometry();
    const Pose2& truth = drive_of(service).pose();
    ends.emplace_back(truth.x_m, truth.y_m);
  }
  EXPECT_NEAR(odometry.x_m, 0.0, 1e-12);
  EXPECT_NEAR(odometry.y_m, 0.0, 1e-12);
  EXPECT_NEAR(odometry.yaw_rad, 0.0, 1e-12);

  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& e : ends) mean += e;
  mean /= kRuns;
  EXPECT_LT(mean.norm(), 0.03);  // compensation removes the bias; the mean drift cancels around the square

  // The covariance predicts the spread when, along each principal axis v of
  // the predicted position covariance P (variance v'Pv), the sample variance
  // of the 100 true end positions over the predicted variance lies where
  // chi-square(99) / 99 does 99.8% of the time; so does the sample
  // covariance's trace over P's (its spread is at most chi-square(99) / 99's).
  const Eigen::Matrix2d predicted = odometry.covariance.topLeftCorner<2, 2>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> axes(predicted);
  ASSERT_GT(axes.eigenvalues().minCoeff(), 0.0) << predicted;
  Eigen::Matrix2d sample = Eigen::Matrix2d::Zero();
  for (const auto& e : ends) sample += (e - mean) * (e - mean).transpose();
  sample /= kRuns - 1;
  const auto [lo, hi] = chi_square_over_k_bounds(kRuns - 1);
  EXPECT_NEAR(lo, 61.1 / 99, 0.002);   // the tabulated 0.1% point of chi-square(99), 61.1
  EXPECT_NEAR(hi, 148.2 / 99, 0.002);  // and its 99.9% point, 148.2
  std::vector<double> ratios;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector2d v = axes.eigenvectors().col(i);
    ratios.push_back(v.dot(sample * v) / axes.eigenvalues()(i));
  }
  ratios.push_back(sample.trace() / predicted.trace());
  const char* what[] = {"minor axis", "major axis", "trace"};
  std::cout << "sample / predicted variance: minor axis " << ratios[0] << ", major axis " << ratios[1] << ", trace " << ratios[2] << " (bounds "
            << lo << " .. " << hi << ")\n";
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    EXPECT_GT(ratios[i], lo) << what[i] << ": sample / predicted variance; predicted\n" << predicted << "\nsample\n" << sample;
    EXPECT_LT(ratios[i], hi) << what[i] << ": sample / predicted variance; predicted\n" << predicted << "\nsample\n" << sample;
    // The bounds are tight enough: a covariance 2.5 times too large, or too small, fails them.
    EXPECT_LT(ratios[i] / 2.5, lo) << what[i];
    EXPECT_GT(ratios[i] * 2.5, hi) << what[i];
  }
}

TEST(MotionService, RejectsBadControlsNamingTheValue) {
  MotionService service = sim_service(1);
  const struct {
    Control control;
    const char* named;
  } bad[] = {{{Control::Kind::Rotate, std::nan("")}, "nan"},
             {{Control::Kind::Translate, std::nan("")}, "nan"},
             {{Control::Kind::Rotate, std::numeric_limits<double>::infinity()}, "inf"},
             {{Control::Kind::Translate, -std::numeric_limits<double>::infinity()}, "-inf"},
             {{Control::Kind::Rotate, 7.0}, "7 rad"},
             {{Control::Kind::Rotate, -7.0}, "-7 rad"},
             {{Control::Kind::Translate, 25.0}, "25 m"}};
  for (const auto& b : bad) {
    const auto out = service.execute(b.control);
    ASSERT_FALSE(out.has_value()) << b.named;
    EXPECT_EQ(out.error().code, ErrorCode::Invalid) << b.named;
    EXPECT_NE(out.error().message.find(b.named), std::string::npos) << out.error().message;
  }
  // Nothing reached the base and the odometry did not move.
  EXPECT_EQ(drive_of(service).time_s(), 0.0);
  EXPECT_EQ(service.odometry().covariance, Eigen::Matrix3d::Zero());
  // The limits themselves are allowed.
  EXPECT_TRUE(service.execute({Control::Kind::Rotate, 2 * M_PI}).has_value());
  EXPECT_TRUE(service.execute({Control::Kind::Translate, -20.0}).has_value());
}

TEST(MotionService, UncompensatedSendsTheRequest) {
  MotionService service = sim_service(2, false);
  const auto out = service.execute({Control::Kind::Rotate, 90 * kDeg});
  ASSERT_TRUE(out.has_value());
  EXPECT_NEAR(out->sent_deg, 90.0, 1e-12);
  const auto compensated = sim_service(2).execute({Control::Kind::Rotate, 90 * kDeg});
  ASSERT_TRUE(compensated.has_value());
  EXPECT_NEAR(compensated->sent_deg, compensate_rotation_deg(90.0, MotionModel{}), 1e-12);
  EXPECT_NEAR(compensated->odometry.yaw_rad, M_PI / 2, 1e-12);  // odometry integrates the request
}

// Table 3.1's variance grows fast beyond 90°: a half turn is sent as two
// quarter turns, each compensated, and odometry integrates each.
TEST(MotionService, AHalfTurnIsTwoQuarterTurns) {
  const auto half = sim_service(3).execute({Control::Kind::Rotate, -180 * kDeg});
  ASSERT_TRUE(half.has_value());
  EXPECT_NEAR(half->sent_deg, 2 * compensate_rotation_deg(-90.0, MotionModel{}), 1e-9);
  EXPECT_NEAR(std::abs(half->odometry.yaw_rad), M_PI, 1e-9);
  const MotionModel model;
  const double two_quarters = 2 * model.rotation_error(-90.0).variance_deg2 * kDeg * kDeg;
  EXPECT_NEAR(half->odometry.covariance(2, 2), two_quarters, 1e-12);
  EXPECT_LT(half->odometry.covariance(2, 2), model.rotation_error(-180.0).variance_deg2 * kDeg * kDeg / 5);
  // A quarter turn or less is one turn; max_turn_deg 0 sends any turn whole.
  const auto quarter = sim_service(3).execute({Control::Kind::Rotate, -90 * kDeg});
  ASSERT_TRUE(quarter.has_value());
  EXPECT_NEAR(quarter->sent_deg, compensate_rotation_deg(-90.0, MotionModel{}), 1e-12);
  MotionConfig whole;
  whole.max_turn_deg = 0;
  MotionService one(std::make_unique<SimBase>(std::make_unique<DifferentialDrive>(nullptr, Pose2{}, 3)), whole);
  const auto at_once = one.execute({Control::Kind::Rotate, -180 * kDeg});
  ASSERT_TRUE(at_once.has_value());
  EXPECT_NEAR(at_once->sent_deg, compensate_rotation_deg(-180.0, MotionModel{}), 1e-12);
  EXPECT_NEAR(at_once->odometry.covariance(2, 2), model.rotation_error(-180.0).variance_deg2 * kDeg * kDeg, 1e-12);
}

// Lab wall x = 0; from (1, 2) facing west the bumper hits after ~0.83 m.
TEST(MotionService, BumpAdvancesOdometryByTheReportedDistance) {
  const Pose2 start{1.0, 2.0, M_PI / 2};
  MotionService service = sim_service(5, true, &lab(), start);
  PoseEstimate at_start;
  at_start.x_m = start.x_m;
  at_start.y_m = start.y_m;
  at_start.yaw_rad = start.yaw_rad;
  service.set_odometry(at_start);  // odometry in the world frame, to compare with the truth
  const auto out = service.execute({Control::Kind::Translate, 3.0});
  ASSERT_TRUE(out.has_value());
  EXPECT_TRUE(out->report.bumped);
  EXPECT_GT(out->report.executed_m, 0.5);
  EXPECT_LT(out->report.executed_m, 1.0);
  // West by the reported distance, not by 3 m (or the compensated 3.09 m).
  EXPECT_NEAR(out->odometry.x_m, start.x_m - out->report.executed_m, 1e-12);
  // Facing west the expected drift to the robot's +X is north, by the distance driven.
  EXPECT_NEAR(out->odometry.y_m, start.y_m + out->report.executed_m * MotionModel{}.drift_per_m, 1e-12);
  const Pose2& truth = drive_of(service).pose();
  EXPECT_NEAR(out->odometry.x_m, truth.x_m, 0.01);
  EXPECT_NEAR(out->odometry.y_m, truth.y_m, 0.05);  // the drift, across the heading
  EXPECT_EQ(service.odometry().x_m, out->odometry.x_m);
}

// ---- Resuming the simulated drive ----

void drive_second_half(DifferentialDrive& d, std::vector<Pose2>& poses) {
  d.rotate(45);
  d.translate(0.3);
  poses.push_back(d.pose());
  d.rotate(-120);
  d.translate(0.4);
  poses.push_back(d.pose());
}

TEST(DriveState, RestoreContinuesTheUninterruptedRun) {
  DifferentialDrive whole(&lab(), {2, 2, 0}, 9);
  whole.rotate(30);
  whole.translate(0.5);
  whole.rotate(-90);
  whole.translate(1.0);
  const DriveState saved = whole.state();
  EXPECT_EQ(saved.draws, 6u);  // one per rotation, two per translation
  EXPECT_EQ(saved.time_s, whole.time_s());
  std::vector<Pose2> uninterrupted, resumed, unseeded;
  drive_second_half(whole, uninterrupted);

  DifferentialDrive resume(&lab(), {0.5, 0.5, 1.0}, 9);  // any start: restore overrides it
  resume.restore(saved);
  EXPECT_EQ(resume.pose().x_m, saved.pose.x_m);
  drive_second_half(resume, resumed);
  ASSERT_EQ(resumed.size(), uninterrupted.size());
  for (std::size_t i = 0; i < resumed.size(); ++i) {
    EXPECT_EQ(resumed[i].x_m, uninterrupted[i].x_m) << i;
    EXPECT_EQ(resumed[i].y_m, uninterrupted[i].y_m) << i;
    EXPECT_EQ(resumed[i].yaw_rad, uninterrupted[i].yaw_rad) << i;
  }
  EXPECT_EQ(resume.time_s(), whole.time_s());
  EXPECT_EQ(resume.state().draws, whole.state().draws);
  // The resumed trajectory starts at the restore: header, restored pose, four motions.
  const std::string tum = resume.tum_trajectory();
  EXPECT_EQ(std::count(tum.begin(), tum.end(), '\n'), 6);

  // Without the generator's position the run differs: the draws matter.
  DriveState no_draws = saved;
  no_draws.draws = 0;
  DifferentialDrive fresh(&lab(), {}, 9);
  fresh.restore(no_draws);
  drive_second_half(fresh, unseeded);
  EXPECT_NE(unseeded.back().x_m, uninterrupted.back().x_m);
}

}  // namespace
}  // namespace wpca::motion
