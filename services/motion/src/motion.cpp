#include "wpca/motion/motion.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace wpca::motion {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kMaxRotationRad = 2.0 * M_PI;  // one full turn: anything more is a caller's mistake
constexpr double kMaxTranslationM = 20.0;       // longer than any room the robot maps (§5.4: the atrium is ~12 m)

// (-π, π]: std::remainder gives [-π, π], and -π is the same heading as π.
double wrap_rad(double angle_rad) {
  const double wrapped = std::remainder(angle_rad, 2.0 * M_PI);
  return wrapped <= -M_PI ? M_PI : wrapped;
}

}  // namespace

Eigen::Isometry3d PoseEstimate::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x_m, y_m, 0.0);
  return t;
}

// Thesis §3.6.8.1, Table 3.1: a command c executes as c + N(mean(c), var(c))
// (robot/sim drive.cpp does exactly this), so the command for `wanted` solves
// c + mean(c) = wanted. mean(c) is piecewise linear and only defined per sign,
// so the root is searched on wanted's side: bracket [0, hi], then bisect.
double compensate_rotation_deg(double wanted_deg, const MotionModel& model) {
  if (wanted_deg == 0.0 || !std::isfinite(wanted_deg)) return wanted_deg;
  const double sign = wanted_deg > 0 ? 1.0 : -1.0;
  const double target = std::abs(wanted_deg);
  // The expected executed magnitude for a command of magnitude a on this side.
  const auto executed = [&](double a) { return sign * (sign * a + model.rotation_error(sign * a).mean_deg); };
  double lo = 0.0, hi = target;
  // Beyond the table the error is clamped, so executed(a) grows like a: a bracket exists.
  for (int i = 0; i < 64 && executed(hi) < target; ++i) {
    lo = hi;
    hi *= 2.0;
  }
  if (executed(hi) < target) return wanted_deg;  // a model without a solution: send as asked
  for (int i = 0; i < 200 && hi - lo > 1e-12 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (executed(mid) < target ? lo : hi) = mid;
  }
  return sign * 0.5 * (lo + hi);
}

// Eq. 3.3 (§3.6.8.1): the base moves (1 - 0.0294) = 0.9706 of the command.
double compensate_translation_m(double wanted_m, const MotionModel& model) {
  return wanted_m / (1.0 - model.along_error_per_m);
}

// Algorithm 9 (§5.4.1). The Create either rotates in place or drives straight,
// so the general velocity-model branch (line 6) never applies: a rotation only
// moves yaw (G = I), a translation moves x, y along the heading yaw + π/2 (the
// robot's +Y is forward, §3.4) and G carries the yaw uncertainty into x, y.
PoseEstimate update_pose(const PoseEstimate& prior, const Control& control, const MotionModel& model) {
  PoseEstimate next = prior;
  Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
  if (control.kind == Control::Kind::Rotate) {
    next.yaw_rad = wrap_rad(prior.yaw_rad + control.value);
    // Table 3.1 variance of the command, deg² -> rad².
    r(2, 2) = model.rotation_error(control.value / kDegToRad).variance_deg2 * kDegToRad * kDegToRad;
  } else {
    const double d = control.value;
    const double heading = prior.yaw_rad + M_PI / 2.0;
    const Eigen::Vector2d along(std::cos(heading), std::sin(heading));
    const Eigen::Vector2d across(std::sin(heading), -std::cos(heading));  // the robot's +X, where it drifts
    // The drift to +X is not compensated (only Eq. 3.3's shortfall is): its mean is predicted.
    const double drift_m = std::abs(d) * model.drift_per_m;
    next.x_m = prior.x_m + d * along.x() + drift_m * across.x();
    next.y_m = prior.y_m + d * along.y() + drift_m * across.y();
    next.yaw_rad = wrap_rad(prior.yaw_rad);
    g(0, 2) = -d * along.y();  // d x / d yaw
    g(1, 2) = d * along.x();   // d y / d yaw
    // Eq. 3.3 shortfall along the heading, drift across it: each a rate per
    // metre drawn once per translation, so their spread grows with d².
    const double d2 = d * d;
    r.topLeftCorner<2, 2>() = model.along_variance * d2 * along * along.transpose() + model.drift_variance * d2 * across * across.transpose();
  }
  const Eigen::Matrix3d sigma = g * prior.covariance * g.transpose() + r;
  next.covariance = 0.5 * (sigma + sigma.transpose());  // keep it exactly symmetric against rounding
  return next;
}

BaseReport SimBase::rotate_deg(double command_deg) {
  const robot::sim::MotionResult r = drive_->rotate(command_deg);
  return {.bumped = r.bumped, .executed_deg = r.executed, .executed_m = 0.0};
}

BaseReport SimBase::translate_m(double command_m) {
  const robot::sim::MotionResult r = drive_->translate(command_m);
  return {.bumped = r.bumped, .executed_deg = 0.0, .executed_m = r.executed};
}

MotionService::MotionService(std::unique_ptr<Base> base, MotionConfig config)
    : base_(std::move(base)), config_(std::move(config)) {}

Expected<MotionOutcome> MotionService::execute(const Control& control) {
  const bool rotate = control.kind == Control::Kind::Rotate;
  const char* what = rotate ? "rotation" : "translation";
  const char* unit = rotate ? "rad" : "m";
  if (!std::isfinite(control.value))
    return Error{ErrorCode::Invalid, fmt::format("motion: the {} {} {} is not finite", what, control.value, unit)};
  const double limit = rotate ? kMaxRotationRad : kMaxTranslationM;
  if (std::abs(control.value) > limit)
    return Error{ErrorCode::Invalid,
                 fmt::format("motion: the {} {} {} exceeds the limit of {:.4g} {}", what, control.value, unit, limit, unit)};
  if (!base_) return Error{ErrorCode::Internal, "motion: the service has no base"};

  MotionOutcome out;
  out.requested = control;
  Control happened = control;  // what odometry integrates: the request, as compensation intends
  if (rotate) {
    const double wanted_deg = control.value / kDegToRad;
    const int turns = config_.max_turn_deg > 0 ? std::max(1, static_cast<int>(std::ceil(std::abs(wanted_deg) / config_.max_turn_deg - 1e-9))) : 1;
    Control turn = control;
    turn.value = control.value / turns;
    for (int i = 0; i < turns; ++i) {
      const double step_deg = wanted_deg / turns;
      const double sent = config_.compensate ? compensate_rotation_deg(step_deg, config_.model) : step_deg;
      const BaseReport r = base_->rotate_deg(sent);
      out.sent_deg += sent;
      out.report.bumped = out.report.bumped || r.bumped;
      out.report.executed_deg += r.executed_deg;
      if (i + 1 < turns) odometry_ = update_pose(odometry_, turn, config_.model);
    }
    happened = turn;  // the last turn; the others are integrated above
    out.executed_rad = out.report.executed_deg * kDegToRad;
  } else {
    out.sent_m = config_.compensate ? compensate_translation_m(control.value, config_.model) : control.value;
    out.report = base_->translate_m(out.sent_m);
    out.executed_m = out.report.executed_m;
    // A bump stops the base early; its encoders' distance is the best we know.
    if (out.report.bumped) happened.value = out.report.executed_m;
  }
  odometry_ = update_pose(odometry_, happened, config_.model);
  out.odometry = odometry_;
  return out;
}

Expected<ActResult> act(MotionService& service, const Control& control) {
  auto outcome = service.execute(control);
  if (!outcome) return outcome.error();
  ActResult r;
  r.bumped = outcome->report.bumped;
  r.executed_rad = outcome->executed_rad;
  r.executed_m = outcome->executed_m;
  r.odometry = outcome->odometry;
  r.has_truth = service.base().has_truth();
  r.truth_T_robot = service.base().truth();
  return r;
}

}  // namespace wpca::motion
