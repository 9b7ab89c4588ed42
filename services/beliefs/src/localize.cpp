// Landmark localization (thesis §5.4.2, Algorithms 10-12) and the pose
// filter's prediction (§5.4.1, Algorithm 9): the pose belief (1) is an EKF in
// (x, y, yaw) of world_T_robot. See RevisionConfig::localize for the model.

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "store_impl.hpp"

namespace wpca::beliefs {

namespace {

struct Planar {
  double x = 0, y = 0, yaw = 0;
};

double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

Planar planar(const Eigen::Isometry3d& t) {
  return {t.translation().x(), t.translation().y(), std::atan2(t.linear()(1, 0), t.linear()(0, 0))};
}

// `t` moved to the planar pose `p`: its yaw turned about z, its roll and
// pitch (a world frame's slight tilt) and height kept.
Eigen::Isometry3d with_planar(const Eigen::Isometry3d& t, const Planar& p) {
  Eigen::Isometry3d out = t;
  out.linear() = Eigen::AngleAxisd(wrap(p.yaw - planar(t).yaw), Eigen::Vector3d::UnitZ()).toRotationMatrix() * t.linear();
  out.translation().x() = p.x;
  out.translation().y() = p.y;
  return out;
}

Eigen::Matrix2d rot2(double a) {
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

// An upright plane on the floor (z = 0) as a 2D line n·p = d, n unit: what
// Algorithm 10's I (the intersection with the floor) and Φ, η give.
struct FloorLine {
  Eigen::Vector2d n = Eigen::Vector2d::UnitX();
  double d = 0;
};
std::optional<FloorLine> floor_line(const Eigen::Vector3d& normal, double offset_m, double max_nz) {
  const Eigen::Vector2d h(normal.x(), normal.y());
  if (std::abs(normal.z()) > max_nz || h.norm() < 1e-6) return std::nullopt;
  return FloorLine{h / h.norm(), offset_m / h.norm()};
}

// An upright plane's extent across the floor: its in-plane extents projected
// onto the horizontal direction in the plane.
double floor_width_m(const wp::Plane& plane) {
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(plane.normal);
  if (across.norm() < 1e-6) return 0.0;
  const Eigen::Vector3d a = plane.extent_axis, b = plane.normal.cross(plane.extent_axis);
  const Eigen::Vector3d h = across.normalized();
  return std::max(std::abs(a.dot(h)) * plane.extent_m.x(), std::abs(b.dot(h)) * plane.extent_m.y());
}

// One correspondence's constraint. A wall: the robot-frame distance and
// normal direction of the plane (line constraint and orientation); a point
// landmark: its robot-frame position (range and bearing).
struct Constraint {
  bool wall = true;
  FloorLine landmark;              // wall: the map's line (world)
  double seen_d = 0, seen_alpha = 0;  // wall: the observed line (robot frame)
  double var_d = 0, var_alpha = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // point: the map's (world)
  Eigen::Vector2d seen = Eigen::Vector2d::Zero();      // point: observed (robot frame)
  double var_p = 0;
  [[nodiscard]] int rows() const { return 2; }
};

// h(x) and its Jacobian for one constraint at the planar pose x.
void predict(const Constraint& c, const Eigen::Vector3d& x, Eigen::Vector2d& z_pred, Eigen::Matrix<double, 2, 3>& h) {
  h.setZero();
  if (c.wall) {
    // Seen from the robot the wall is at d_map - n·t, facing alpha_map - yaw.
    z_pred << c.landmark.d - c.landmark.n.dot(x.head<2>()), std::atan2(c.landmark.n.y(), c.landmark.n.x()) - x.z();
    h(0, 0) = -c.landmark.n.x();
    h(0, 1) = -c.landmark.n.y();
    h(1, 2) = -1.0;
  } else {
    const Eigen::Matrix2d rt = rot2(x.z()).transpose();
    const Eigen::Vector2d delta = c.position - x.head<2>();
    z_pred = rt * delta;
    h.block<2, 2>(0, 0) = -rt;
    Eigen::Matrix2d drt;  // d(R(yaw)ᵀ)/d yaw
    drt << -std::sin(x.z()), std::cos(x.z()), -std::cos(x.z()), -std::sin(x.z());
    h.col(2) = drt * delta;
  }
}

Eigen::Vector2d measured(const Constraint& c) { return c.wall ? Eigen::Vector2d(c.seen_d, c.seen_alpha) : c.seen; }
Eigen::Matrix2d noise(const Constraint& c) {
  return c.wall ? Eigen::Vector2d(c.var_d, c.var_alpha).asDiagonal().toDenseMatrix() : Eigen::Matrix2d(c.var_p * Eigen::Matrix2d::Identity());
}
Eigen::Vector2d innovation(const Constraint& c, const Eigen::Vector2d& z_pred) {
  Eigen::Vector2d v = measured(c) - z_pred;
  if (c.wall) v.y() = wrap(v.y());
  return v;
}

// The Mahalanobis distance² of a constraint at the prior, and whether each
// component lies within `gate` sigmas (τ of Algorithm 11).
double gate_distance(const Constraint& c, const Eigen::Vector3d& x, const Eigen::Matrix3d& p, double gate, bool& inside) {
  Eigen::Vector2d z;
  Eigen::Matrix<double, 2, 3> h;
  predict(c, x, z, h);
  const Eigen::Matrix2d s = h * p * h.transpose() + noise(c);
  const Eigen::Vector2d v = innovation(c, z);
  inside = std::abs(v.x()) <= gate * std::sqrt(s(0, 0)) && std::abs(v.y()) <= gate * std::sqrt(s(1, 1));
  return v.dot(s.ldlt().solve(v));
}

}  // namespace

const mapping::FloorMap& BeliefStore::floor_map() const { return impl_->state.floor_map; }

Eigen::Matrix3d BeliefStore::Impl::pose_covariance() const {
  const Belief* pose = named("robot_pose", 1);
  if (pose && pose->type == BeliefType::Pose && pose->flat_sigma().size() == 9) return pose->sigma<PoseCovariance>().covariance;
  const double m = config.lost_sigma_m, r = config.lost_sigma_rad;
  return Eigen::Vector3d(m * m, m * m, r * r).asDiagonal();
}

void BeliefStore::Impl::set_pose(const Eigen::Isometry3d& world_T_robot, const Eigen::Matrix3d& covariance) {
  const Belief* pose = named("robot_pose", 1);
  if (!pose || pose->type != BeliefType::Pose) return;
  Belief& m = modify_begin(pose->id);
  m.set(PoseValue{world_T_robot});
  m.set_sigma(PoseCovariance{covariance});
  modify_end(m.id, Change::Kind::Updated);
}

bool BeliefStore::Impl::lost(const Eigen::Matrix3d& covariance) const {
  // Half the inflated sigma: a lost robot's covariance only shrinks by relocalizing.
  return std::sqrt(std::max(covariance(0, 0), covariance(1, 1))) > config.lost_sigma_m / 2;
}

Eigen::Matrix3d BeliefStore::Impl::predict_pose(const Eigen::Isometry3d& odom_before, const Eigen::Isometry3d& odom_after,
                                               const Eigen::Matrix3d& odom_covariance_after, const Eigen::Matrix3d& covariance) const {
  // Algorithm 9 in the world frame. The odometry's covariance grew by
  // G Σ Gᵀ + R over this motion (motion::update_pose); R is what the motion
  // added, rotated from the odometry frame into the world frame.
  const Planar before = planar(odom_before), after = planar(odom_after);
  auto jacobian = [](const Planar& a, const Planar& b) {
    Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
    g(0, 2) = -(b.y - a.y);
    g(1, 2) = b.x - a.x;
    return g;
  };
  const Eigen::Matrix3d g_odom = jacobian(before, after);
  Eigen::Matrix3d r = odom_covariance_after - g_odom * state.odom_covariance * g_odom.transpose();
  r = 0.5 * (r + r.transpose());
  // Rounding (or an odometry reset) can leave it slightly indefinite: clamp.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(r);
  r = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  rot.topLeftCorner<2, 2>() = rot2(planar(state.world_T_odom).yaw);
  const Planar w_before = planar(state.world_T_odom * odom_before), w_after = planar(state.world_T_odom * odom_after);
  const Eigen::Matrix3d g = jacobian(w_before, w_after);
  Eigen::Matrix3d out = g * covariance * g.transpose() + rot * r * rot.transpose();
  return 0.5 * (out + out.transpose());
}

BeliefStore::Impl::Localized BeliefStore::Impl::localize(const wp::WpSet& wps, const Eigen::Isometry3d& predicted,
                                                         const Eigen::Matrix3d& covariance) const {
  const RevisionConfig& c = config;
  Localized out;
  out.world_T_robot = predicted;
  out.covariance = covariance;
  if (lost(covariance)) return out;  // nothing to gate against: relocalization (find_world_frame) first
  const Planar p0 = planar(predicted);
  const Eigen::Vector3d x0(p0.x, p0.y, p0.yaw);
  const double max_nz = 0.1;  // upright: within ~6° of vertical
  const double cos_max = std::cos(deg(c.localize_max_angle_deg));
  const double gate = c.localize_gate_sigmas;
  // Seen first since the frames stopped matching the map: placed by a pose
  // nothing confirmed, so no landmark (StoreState::unmatched_since_seq).
  auto suspect = [&](const Belief& b) { return state.unmatched_frames > 0 && b.first_seq >= state.unmatched_since_seq; };
  // How far a landmark may lie from its prediction and still pass the gate
  // (the pose's spread, the landmarks' noise), capped: the index cells to visit.
  const double reach_m = std::min(2.0, 0.3 + gate * std::sqrt(covariance(0, 0) + covariance(1, 1)));
  // Ψ over the indexes, so that a frame costs the same in a large store.
  auto planes_near = [&](const Eigen::Vector3d& normal, double offset_m, auto&& visit) {
    const int rn = normal_radius(deg(c.localize_max_angle_deg));
    const int ro = std::max(1, static_cast<int>(std::ceil(reach_m / kOffsetCell_m)));
    const long nx = cell(normal.x(), kNormalCell), ny = cell(normal.y(), kNormalCell), nz = cell(normal.z(), kNormalCell);
    const long od = cell(offset_m, kOffsetCell_m);
    for (long a = nx - rn; a <= nx + rn; ++a)
      for (long b = ny - rn; b <= ny + rn; ++b)
        for (long z = nz - rn; z <= nz + rn; ++z)
          for (long o = od - ro; o <= od + ro; ++o)
            if (const auto* ids = plane_by_normal_offset.at(pack(a, b, z, o)))
              for (BeliefId id : *ids) visit(beliefs.at(id));
  };
  auto points_near = [&](const Eigen::Vector3d& at, auto&& visit) {
    const int r = std::max(1, static_cast<int>(std::ceil(reach_m / kPointCell_m)));
    const long px = cell(at.x(), kPointCell_m), py = cell(at.y(), kPointCell_m), pz = cell(at.z(), kPointCell_m);
    for (long a = px - r; a <= px + r; ++a)
      for (long b = py - r; b <= py + r; ++b)
        for (long z = pz - 1; z <= pz + 1; ++z)
          if (const auto* ids = point_position.at(pack(a, b, z)))
            for (BeliefId id : *ids) visit(beliefs.at(id));
  };

  // Algorithm 11: each observation against every landmark of its kind; the
  // nearest within the gate, unless a second one is as near (ambiguous:
  // none; a wrong correspondence is worse than none).
  std::vector<Constraint> constraints;
  std::size_t walls_seen = 0;
  std::size_t narrow_matched = 0;  // narrow planes explained by the map: no constraint, but no sign of being lost either
  auto choose = [&](std::vector<std::pair<double, Constraint>>& candidates, bool constrains = true) {
    if (candidates.empty()) return;
    std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    if (candidates.size() > 1 && candidates[1].first < candidates[0].first + 4.0) {
      // Two landmarks explain it: the same surface twice (one wall as two
      // beliefs) agrees; different ones do not.
      const Constraint& a = candidates[0].second;
      const Constraint& b = candidates[1].second;
      const bool same = a.wall ? std::abs(a.landmark.d - b.landmark.d) < 0.05 && a.landmark.n.dot(b.landmark.n) > 0.999
                               : (a.position - b.position).norm() < 0.05;
      // Or one wall mapped twice, a hand's width apart, from poses that had
      // slipped (parallel, localize_duplicate_wall_m): either is that wall,
      // and the nearer is the better guess. Refusing both would leave a robot
      // that sees the map's walls unmatched, and soon lost (§3.7), in a
      // map that has been mapped long enough to hold such pairs.
      const bool one_wall_twice =
          a.wall && b.wall && a.landmark.n.dot(b.landmark.n) > 0.996 && std::abs(a.landmark.d - b.landmark.d) < c.localize_duplicate_wall_m;
      if (!same && !one_wall_twice) return;
    }
    if (constrains) constraints.push_back(candidates[0].second);
    else ++narrow_matched;
  };

  for (const auto& seen : wps.planes) {
    if (seen.area_m2 < c.localize_min_area_m2) continue;
    const auto line = floor_line(seen.normal, seen.offset_m, max_nz);
    if (!line) continue;
    ++walls_seen;
    const bool narrow = floor_width_m(seen) < c.localize_min_wall_width_m;
    const double fit_sigma = seen.rms_m / std::sqrt(std::max<double>(1.0, static_cast<double>(seen.support) / 100.0));
    const Eigen::Vector2d n_world = rot2(p0.yaw) * line->n;
    std::vector<std::pair<double, Constraint>> candidates;
    const geom::Plane predicted_plane = static_cast<const geom::Plane&>(seen).transformed(predicted);
    planes_near(predicted_plane.normal, predicted_plane.offset_m, [&](const Belief& b) {
      if (b.frame != Frame::World || plane_area(b) < c.localize_min_area_m2 || suspect(b)) return;
      const auto map_line = floor_line(plane_normal(b), plane_offset(b), max_nz);
      if (!map_line || map_line->n.dot(n_world) < cos_max) return;
      Constraint k;
      k.wall = true;
      k.landmark = *map_line;
      k.seen_d = line->d;
      k.seen_alpha = std::atan2(line->n.y(), line->n.x());
      const PlaneSigma sigma = b.sigma<PlaneSigma>();
      k.var_d = std::pow(std::max(c.localize_offset_sigma_m, fit_sigma), 2) + std::pow(sigma.offset_m, 2);
      const double extent = std::max(0.3, std::sqrt(seen.area_m2));
      k.var_alpha = std::pow(std::max(c.localize_normal_sigma_rad, seen.rms_m / extent), 2) + std::pow(sigma.normal_rad, 2);
      bool inside = false;
      const double m2 = gate_distance(k, x0, covariance, gate, inside);
      if (inside) candidates.emplace_back(m2, k);
    });
    choose(candidates, !narrow);
  }
  auto point_constraints = [&](const Eigen::Vector3d& seen_robot, BeliefType type, auto&& accept, double var_p) {
    const Eigen::Vector3d seen_world = predicted * seen_robot;
    std::vector<std::pair<double, Constraint>> candidates;
    auto consider = [&](const Belief& b) {
      if (b.frame != Frame::World || suspect(b)) return;
      const auto at = accept(b);
      if (!at || std::abs(at->z() - seen_world.z()) > 0.15) return;
      Constraint k;
      k.wall = false;
      k.position = Eigen::Vector2d(at->x(), at->y());
      k.seen = seen_robot.head<2>();
      k.var_p = var_p + std::pow(b.largest_sigma(), 2);
      bool inside = false;
      const double m2 = gate_distance(k, x0, covariance, gate, inside);
      if (inside) candidates.emplace_back(m2, k);
    };
    // Points through their index; pillars are few (a building has tens).
    if (type == BeliefType::Point) points_near(seen_world, consider);
    else
      for (BeliefId id : by_type[static_cast<std::size_t>(type)]) consider(beliefs.at(id));
    choose(candidates);
  };
  const double var_point = std::pow(c.localize_point_sigma_m, 2);
  for (const auto& pt : wps.points) {
    if (pt.corner == geom::CornerKind::Unknown) continue;
    point_constraints(pt.position, BeliefType::Point,
                      [&](const Belief& b) -> std::optional<Eigen::Vector3d> {
                        const auto& v = b.as<PointValue>();
                        if (v.corner_kind() != pt.corner) return std::nullopt;
                        return v.position;
                      },
                      var_point);
  }
  for (const auto& cy : wps.cylinders) {
    if (std::abs(cy.axis.z()) < 0.99) continue;  // pillars stand upright
    // The axis where it crosses the robot's floor-level view: its 2D position is what constrains.
    const Eigen::Vector3d axis_at = cy.axis_point;
    point_constraints(axis_at, BeliefType::Cylinder,
                      [&](const Belief& b) -> std::optional<Eigen::Vector3d> {
                        if (std::abs(cylinder_axis(b).z()) < 0.99 || std::abs(cylinder_radius(b) - cy.radius_m) > 2 * c.cylinder_radius_m)
                          return std::nullopt;
                        // The landmark's axis at the observation's height.
                        const Eigen::Vector3d a = cylinder_axis(b), q = cylinder_point(b);
                        const double seen_z = (predicted * axis_at).z();
                        return Eigen::Vector3d(q + a * (seen_z - q.z()) / a.z());
                      },
                      var_point + std::pow(cy.rms_m, 2));
  }
  out.walls_seen = walls_seen;
  out.matched = constraints.size();
  out.walls_matched = narrow_matched;
  for (const auto& k : constraints) out.walls_matched += k.wall ? 1 : 0;
  if (walls_seen >= 2 && 2 * out.walls_matched < walls_seen) {
    // Most walls in view unmatched: new walls (a room entered), or the wrong
    // place (one wall matching by chance)? Only the latter when a wall of the
    // map should be in view: its centroid within the camera's field and
    // range, and the robot on its front side.
    const Eigen::Vector2d at(p0.x, p0.y), heading(-std::sin(p0.yaw), std::cos(p0.yaw));  // +Y forward
    for (BeliefId id : by_type[static_cast<std::size_t>(BeliefType::Plane)]) {
      const Belief& b = beliefs.at(id);
      if (b.frame != Frame::World || plane_area(b) < c.localize_min_area_m2 || suspect(b)) continue;
      const auto line = floor_line(plane_normal(b), plane_offset(b), max_nz);
      if (!line || line->n.dot(at) - line->d <= 0.3) continue;
      const Eigen::Vector2d to = plane_centroid(b).head<2>() - at;
      const double range = to.norm();
      if (range < 0.6 || range > c.localize_expect_range_m || to.normalized().dot(heading) < std::cos(c.localize_expect_half_fov_rad)) continue;
      ++out.expected;
    }
  }
  if (constraints.empty()) return out;

  // Algorithm 12, as one update over every constraint (iterated: the yaw
  // turns the point landmarks' bearings).
  const int m = 2 * static_cast<int>(constraints.size());
  Eigen::VectorXd z(m);
  Eigen::MatrixXd h(m, 3), r = Eigen::MatrixXd::Zero(m, m);
  Eigen::Vector3d x = x0;
  Eigen::MatrixXd k;
  for (int iteration = 0; iteration < std::max(1, c.localize_iterations); ++iteration) {
    for (std::size_t i = 0; i < constraints.size(); ++i) {
      Eigen::Vector2d zp;
      Eigen::Matrix<double, 2, 3> hi;
      predict(constraints[i], x, zp, hi);
      const int row = 2 * static_cast<int>(i);
      // The innovation at x, carried back to the prior (z - h(x) - H (x0 - x)).
      z.segment<2>(row) = innovation(constraints[i], zp);
      h.block<2, 3>(row, 0) = hi;
      r.block<2, 2>(row, row) = noise(constraints[i]);
    }
    const Eigen::MatrixXd s = h * covariance * h.transpose() + r;
    k = covariance * h.transpose() * s.ldlt().solve(Eigen::MatrixXd::Identity(m, m));
    const Eigen::Vector3d next = x0 + k * (z - h * (x0 - x));
    x = next;
  }
  Eigen::Matrix3d p = (Eigen::Matrix3d::Identity() - k * h) * covariance;
  p = 0.5 * (p + p.transpose());
  out.covariance = p;
  out.world_T_robot = with_planar(predicted, {x.x(), x.y(), wrap(x.z())});
  out.correction_m = (x.head<2>() - x0.head<2>()).norm();
  out.correction_rad = std::abs(wrap(x.z() - x0.z()));
  return out;
}

}  // namespace wpca::beliefs

namespace wpca::beliefs {

namespace {

// A concave corner's frame as Algorithm 7 builds it: x, y the walls' inward
// normals with x × y = z (the floor's normal), the origin where they meet.
std::optional<Eigen::Isometry3d> corner_frame(const Eigen::Vector3d& at, Eigen::Vector3d a, Eigen::Vector3d b) {
  a.z() = 0;
  b.z() = 0;
  if (a.norm() < 0.9 || b.norm() < 0.9 || std::abs(a.normalized().dot(b.normalized())) > 0.17) return std::nullopt;  // not ~perpendicular
  a.normalize();
  if (a.cross(b).z() < 0) std::swap(a, b), a.normalize();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = a;
  t.linear().col(1) = Eigen::Vector3d::UnitZ().cross(a);
  t.linear().col(2) = Eigen::Vector3d::UnitZ();
  t.translation() = Eigen::Vector3d(at.x(), at.y(), 0);
  return t;
}

// Of the 3 x 3 points `r_m` apart around xy, how many are on free floor.
int free_around(const mapping::FloorMap& map, const Eigen::Vector2d& xy, double r_m) {
  int n = 0;
  for (double dx : {-r_m, 0.0, r_m})
    for (double dy : {-r_m, 0.0, r_m}) n += map.at(xy + Eigen::Vector2d(dx, dy)) == mapping::Occupancy::Free ? 1 : 0;
  return n;
}

}  // namespace

BeliefStore::Impl::FloorAgreement BeliefStore::Impl::floor_agreement(const wp::FloorScan& scan, const Eigen::Isometry3d& world_T_robot,
                                                                     double deep_m) const {
  FloorAgreement a;
  for (const Eigen::Vector2f& f : scan.floor_xy) {
    ++a.cells;
    a.on_free += state.floor_map.at((world_T_robot * Eigen::Vector3d(f.x(), f.y(), 0.0)).head<2>()) == mapping::Occupancy::Free ? 1 : 0;
  }
  for (const auto& e : scan.boundary) {
    if (!e.obstacle) continue;
    ++a.edges;
    a.deep += free_around(state.floor_map, (world_T_robot * Eigen::Vector3d(e.xy.x(), e.xy.y(), 0.0)).head<2>(), deep_m) == 9 ? 1 : 0;
  }
  return a;
}

Expected<BeliefStore::Impl::Relocalized> BeliefStore::Impl::relocalize(const wp::WpSet& wps) const {
  const RevisionConfig& c = config;
  if (!wps.world_frame) return Error{ErrorCode::NotFound, "relocalize: the frame has no corner to relocalize from"};
  const Eigen::Isometry3d robot_T_seen = wps.world_frame->robot_T_world;
  // The map's concave room corners: the world frame itself and every
  // concave corner belief of two upright walls.
  std::vector<Eigen::Isometry3d> corners{Eigen::Isometry3d::Identity()};
  for (BeliefId id : by_type[static_cast<std::size_t>(BeliefType::Corner)]) {
    const Belief& b = beliefs.at(id);
    if (b.frame != Frame::World || b.as<CornerValue>().corner_kind() != CornerKind::Concave) continue;
    std::vector<Eigen::Vector3d> walls;
    for (BeliefId child : b.children)
      if (auto it = beliefs.find(child); it != beliefs.end() && it->second.type == BeliefType::Plane && std::abs(plane_normal(it->second).z()) < 0.1)
        walls.push_back(plane_normal(it->second));
    if (walls.size() != 2) continue;
    if (auto f = corner_frame(b.as<CornerValue>().position, walls[0], walls[1])) corners.push_back(*f);
  }
  // Each corner of the map the seen one might be: a pose, scored by the
  // frame's other landmarks that it puts onto the map's, and refused when
  // anything in view contradicts it: a wall (wide enough to be one) where
  // the map has none, or the robot standing off the map's free floor. A
  // wrong corner is worse than none (the robot stays lost and looks on).
  struct Hypothesis {
    Eigen::Isometry3d world_T_robot;
    int score = 0, contradictions = 0;
  };
  std::vector<Hypothesis> hypotheses;
  const double cos_tol = std::cos(deg(5.0));
  const bool have_floor = state.floor_map.count(mapping::Occupancy::Free) > 0;
  for (const Eigen::Isometry3d& world_T_corner : corners) {
    Eigen::Isometry3d pose = world_T_corner * robot_T_seen.inverse();
    pose = with_planar(Eigen::Isometry3d::Identity(), planar(pose));
    bool duplicate = false;
    for (const auto& h : hypotheses)
      duplicate |= (h.world_T_robot.translation() - pose.translation()).norm() < 0.15 && std::abs(wrap(planar(h.world_T_robot).yaw - planar(pose).yaw)) < deg(5.0);
    if (duplicate) continue;
    Hypothesis h{pose, 0, 0};
    if (have_floor) {
      // The floor underfoot is rarely in view: free floor within 0.3 m will do.
      if (free_around(state.floor_map, pose.translation().head<2>(), 0.3) == 0) ++h.contradictions;
      // The frame's floor, placed by the hypothesis, on the map's. A corner
      // that looks like another has other floor around it.
      const FloorAgreement floor = floor_agreement(wps.floor_scan, pose);
      if (floor.floor_off_map()) ++h.contradictions;
      if (floor.walls_on_free_floor()) ++h.contradictions;
    }
    for (std::size_t i = 0; i < wps.planes.size(); ++i) {
      const auto& seen = wps.planes[i];
      if (seen.area_m2 < c.localize_min_area_m2 || floor_width_m(seen) < c.localize_min_wall_width_m) continue;
      const auto line = floor_line(seen.normal, seen.offset_m, 0.1);
      if (!line) continue;
      const Eigen::Vector2d n = rot2(planar(pose).yaw) * line->n;
      const double d = line->d + n.dot(pose.translation().head<2>());
      // On the map's wall itself, not on another wall of the same line (a
      // building has many): the seen centroid within the two extents.
      const Eigen::Vector2d seen_at = (pose * seen.centroid).head<2>();
      bool matched = false;
      for (BeliefId id : by_type[static_cast<std::size_t>(BeliefType::Plane)]) {
        const Belief& b = beliefs.at(id);
        const auto map_line = b.frame == Frame::World ? floor_line(plane_normal(b), plane_offset(b), 0.1) : std::nullopt;
        if (map_line && map_line->n.dot(n) > cos_tol && std::abs(map_line->d - d) < 0.10 &&
            (plane_centroid(b).head<2>() - seen_at).norm() <= plane_extent(b) + floor_width_m(seen)) {
          matched = true;
          break;
        }
      }
      matched ? ++h.score : ++h.contradictions;
    }
    for (const auto& cy : wps.cylinders) {
      const Eigen::Vector3d at = pose * cy.axis_point;
      for (BeliefId id : by_type[static_cast<std::size_t>(BeliefType::Cylinder)]) {
        const Belief& b = beliefs.at(id);
        if (b.frame == Frame::World && (cylinder_point(b) - at).head<2>().norm() < 0.15 && std::abs(cylinder_radius(b) - cy.radius_m) < 0.1) {
          ++h.score;
          break;
        }
      }
    }
    hypotheses.push_back(h);
  }
  const std::size_t considered = hypotheses.size();
  std::erase_if(hypotheses, [](const Hypothesis& h) { return h.contradictions > 0; });
  std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; });
  // The corner's own two walls agree under every hypothesis: only what
  // else is in view tells the corners apart.
  if (hypotheses.empty() || hypotheses[0].score < 3)
    return Error{ErrorCode::NotFound,
                 fmt::format("relocalize: no corner of the map explains the view (of {} corners, {} contradicted by a wall or the floor; best: {} of its "
                             "walls and pillars)",
                             considered, considered - hypotheses.size(), hypotheses.empty() ? 0 : hypotheses[0].score)};
  // A unique best by a margin: one wall or pillar more is a chance match.
  if (hypotheses.size() > 1 && hypotheses[1].score + 1 >= hypotheses[0].score)
    return Error{ErrorCode::Invalid, fmt::format("relocalize: ambiguous: {} corners of the map explain the view about as well (the best two: {} and {} "
                                                 "walls and pillars)",
                                                 std::count_if(hypotheses.begin(), hypotheses.end(), [&](const Hypothesis& h) { return h.score + 1 >= hypotheses[0].score; }),
                                                 hypotheses[0].score, hypotheses[1].score)};
  Relocalized out;
  out.world_T_robot = hypotheses[0].world_T_robot;
  out.score = hypotheses[0].score;
  out.corners = hypotheses.size();
  return out;
}

}  // namespace wpca::beliefs
