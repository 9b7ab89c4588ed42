// Belief revision (thesis §3.6.4, Algorithm 4) and the world frame (§3.2.3).

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include <Eigen/Eigenvalues>

#include "store_impl.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::beliefs {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Inverse-variance weighted mean (Γ of Algorithm 4): the merged sigma is
// 1/sqrt(1/σ1² + 1/σ2²), below both, so every merge shrinks it.
struct Weights {
  double w1, w2, sigma;
};
Weights weights(double sigma1, double sigma2) {
  const double w1 = 1.0 / (sigma1 * sigma1), w2 = 1.0 / (sigma2 * sigma2);
  return {w1 / (w1 + w2), w2 / (w1 + w2), 1.0 / std::sqrt(w1 + w2)};
}

// The part of a view's sigma that its placing pose contributes is shared by
// every view placed from poses localized against the same landmarks: it does
// not average out as the fit's noise does. So a merge never takes a
// landmark's sigma below the smaller of its own and the view's pose part
// (§5.4; beyond the thesis, whose landmarks carry no sigma): a dozen views
// from one uncertain pose do not make a wall a dozen times surer. Views from
// poses the wall itself corrected still do (no pose-landmark correlation).
double correlated_floor(double fused, double had, double pose_part) { return std::max(fused, std::min(had, pose_part)); }

// Covariance intersection of two scalar estimates whose correlation is
// unknown (Julier & Uhlmann 1997): 1/σ² = ω/σ1² + (1-ω)/σ2², with ω
// minimising σ, is the more certain estimate (ω = 1 or 0); equal sigmas
// average (ω = 1/2, so CI(a, b) = CI(b, a)). Each of a belief's sigmas is
// a scalar of its own (PlaneSigma's offset_m and normal_rad, ...), so each
// is intersected on its own. Never below the smaller sigma: evidence that
// comes back from a peer adds no certainty.
Weights intersect(double sigma1, double sigma2) {
  if (sigma1 < sigma2) return {1.0, 0.0, sigma1};
  if (sigma2 < sigma1) return {0.0, 1.0, sigma2};
  return {0.5, 0.5, sigma1};
}

// Whether two beliefs carry the same numbers, up to rounding (a merge under
// peer evidence that changed nothing).
bool same_within_rounding(const Belief& a, const Belief& b) {
  auto close = [](const std::vector<double>& x, const std::vector<double>& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!(std::abs(x[i] - y[i]) <= 1e-12 + 1e-9 * std::max(std::abs(x[i]), std::abs(y[i])))) return false;
    return true;
  };
  return a.observations == b.observations && close(a.flat_value(), b.flat_value()) && close(a.flat_sigma(), b.flat_sigma());
}

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.dot(b), -1.0, 1.0)); }

// For every pair (i, j), plane j's centroid in front of plane i (normals
// face the sensor, so a room's corner is seen from inside: §3.6.7).
CornerKind classify(const std::array<const wp::Plane*, 3>& p) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j && p[static_cast<std::size_t>(i)]->distance(p[static_cast<std::size_t>(j)]->centroid) <= 0) return CornerKind::Convex;
  return CornerKind::Concave;
}

}  // namespace

// --- Ψ and Γ per kind ---------------------------------------------------------

BeliefId BeliefStore::Impl::match_plane(const Eigen::Vector3d& normal, double offset_m, Frame frame, BeliefId exclude) const {
  const RevisionConfig& c = config;
  const double max_angle = deg(c.plane_angle_deg);
  // Ψ_[R×R] over the (normal, offset) cells that can hold a match.
  const int rn = normal_radius(max_angle);
  const int ro = std::max(1, static_cast<int>(std::ceil(c.plane_offset_m / kOffsetCell_m)));
  const long nx = cell(normal.x(), kNormalCell), ny = cell(normal.y(), kNormalCell), nz = cell(normal.z(), kNormalCell);
  const long od = cell(offset_m, kOffsetCell_m);
  BeliefId best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (long a = nx - rn; a <= nx + rn; ++a)
    for (long b = ny - rn; b <= ny + rn; ++b)
      for (long z = nz - rn; z <= nz + rn; ++z)
        for (long o = od - ro; o <= od + ro; ++o) {
          const auto* ids = plane_by_normal_offset.at(pack(a, b, z, o));
          if (!ids) continue;
          for (BeliefId id : *ids) {
            if (id == exclude) continue;
            const Belief& q = beliefs.at(id);
            if (q.frame != frame) continue;
            const double da = angle(normal, plane_normal(q)), dd = std::abs(offset_m - plane_offset(q));
            if (da >= max_angle || dd >= c.plane_offset_m) continue;
            const double score = da / max_angle + dd / c.plane_offset_m;
            if (score < best_score || (score == best_score && id < best)) best_score = score, best = id;
          }
        }
  return best;
}

bool BeliefStore::Impl::shared_evidence(const Belief& b) const {
  if (!peer_evidence) return false;
  const std::vector<std::string> mine = evidence_tokens(b);
  const auto& theirs = peer_evidence->tokens;
  auto i = mine.begin();
  auto j = theirs.begin();
  while (i != mine.end() && j != theirs.end()) {  // both sorted
    if (*i == *j) return true;
    if (*i < *j) ++i;
    else ++j;
  }
  return false;
}

void BeliefStore::Impl::finish_merge(BeliefId id, const std::optional<Belief>& before) {
  Belief& b = beliefs.at(id);
  const std::string own = origin_token(b);
  auto join = [&](const std::string& token) {  // evidence that is now in it
    if (token != own && !std::binary_search(b.contributors.begin(), b.contributors.end(), token))
      b.contributors.insert(std::upper_bound(b.contributors.begin(), b.contributors.end(), token), token);
  };
  if (!peer_evidence) {
    ++b.observations;
    merged_changed = true;
    modify_end(id, Change::Kind::Merged);
    return;
  }
  const bool shared = before && shared_evidence(*before);
  // The robots of the peer's evidence join this one's.
  for (const auto& token : peer_evidence->tokens) join(token);
  if (!shared) {  // independent evidence: counted as the observations it is
    b.observations += peer_evidence->observations;
    merged_changed = true;
    modify_end(id, Change::Kind::Merged);
    return;
  }
  b.observations = std::max(b.observations, peer_evidence->observations);
  if (same_within_rounding(*before, b) && before->contributors == b.contributors) {  // the peer's evidence is in already: no change
    b = *before;
    index(b);
    merged_changed = false;
    return;
  }
  merged_changed = true;
  modify_end(id, Change::Kind::Merged);
}

BeliefId BeliefStore::Impl::revise_plane(const wp::Plane& p, Frame frame, std::uint64_t seq, const std::string& source) {
  const RevisionConfig& c = config;
  const double sigma_d = std::max(p.rms_m, c.min_sigma_m);
  // A fit's normal error is about its RMS over its extent.
  const double sigma_n = std::max(sigma_d / std::max(std::sqrt(p.area_m2), 0.1), c.min_sigma_rad);
  return revise_plane(p, sigma_d, sigma_n, frame, seq, source);
}

BeliefId BeliefStore::Impl::revise_plane(const wp::Plane& p, double sigma_d, double sigma_n, Frame frame, std::uint64_t seq,
                                         const std::string& source, const PlaneSigma& pose_part) {
  const BeliefId best = match_plane(p.normal, p.offset_m, frame);

  if (best == 0) {
    Belief b;
    b.set(PlaneValue{p.normal, p.offset_m, p.centroid, p.area_m2});
    b.set_sigma(PlaneSigma{sigma_d, sigma_n});
    b.wp = plane_wp(p.normal, p.centroid, frame);
    b.source_robot = source;
    b.observations = 1;
    b.frame = frame;
    b.first_seq = b.last_seq = seq;
    return add(std::move(b));
  }

  Belief& b = modify_begin(best);
  const std::optional<Belief> before = peer_evidence ? std::optional<Belief>(b) : std::nullopt;
  const PlaneSigma had = b.sigma<PlaneSigma>();
  const bool shared = shared_evidence(b);
  const auto fuse = shared ? intersect : weights;
  const Weights wd = fuse(had.offset_m, sigma_d), wn = fuse(had.normal_rad, sigma_n);
  const Eigen::Vector3d n = (wn.w1 * plane_normal(b) + wn.w2 * p.normal).normalized();
  const double d = wd.w1 * plane_offset(b) + wd.w2 * p.offset_m;
  // Extent: area-weighted centroid; the area of the union of two views is
  // at least the larger one and grows with how far apart they are.
  const double a1 = plane_area(b), a2 = p.area_m2;
  const Eigen::Vector3d c1 = plane_centroid(b);
  Eigen::Vector3d centroid = a1 + a2 > 0 ? Eigen::Vector3d((a1 * c1 + a2 * p.centroid) / (a1 + a2)) : Eigen::Vector3d(0.5 * (c1 + p.centroid));
  double area = std::min(a1 + a2, std::max(a1, a2) + (c1 - p.centroid).norm() * std::sqrt(std::min(a1, a2)));
  if (shared) {
    // The peer's extent may be grown from this one's already: the larger of
    // the two, not their union (which would grow on every resync).
    centroid = a2 > a1 ? p.centroid : c1;
    area = std::max(a1, a2);
  }
  centroid -= (n.dot(centroid) - d) * n;  // on the merged plane
  b.set(PlaneValue{n, d, centroid, area});
  b.set_sigma(PlaneSigma{correlated_floor(wd.sigma, had.offset_m, pose_part.offset_m), correlated_floor(wn.sigma, had.normal_rad, pose_part.normal_rad)});
  b.wp = plane_wp(n, centroid, frame);
  b.last_seq = std::max(b.last_seq, seq);
  finish_merge(best, before);
  return best;
}

BeliefId BeliefStore::Impl::revise_line(const Eigen::Vector3d& point, const Eigen::Vector3d& direction, double sigma_m, Frame frame,
                                        std::uint64_t seq, const std::string& source) {
  const RevisionConfig& c = config;
  const double cos_max = std::cos(deg(c.line_angle_deg));
  const Eigen::Vector3d f = point - point.dot(direction) * direction;
  const long fx = cell(f.x(), kLineCell_m), fy = cell(f.y(), kLineCell_m), fz = cell(f.z(), kLineCell_m);
  BeliefId best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (long a = fx - 1; a <= fx + 1; ++a)
    for (long b = fy - 1; b <= fy + 1; ++b)
      for (long z = fz - 1; z <= fz + 1; ++z) {
        const auto* ids = line_foot.at(pack(a, b, z));
        if (!ids) continue;
        for (BeliefId id : *ids) {
          const Belief& q = beliefs.at(id);
          if (q.frame != frame) continue;
          const auto ql = q.as<LineValue>();
          const double cosine = std::abs(direction.dot(ql.direction));
          const double dist = geom::Line{ql.point, ql.direction}.distance(point);
          if (cosine <= cos_max || dist >= c.line_distance_m) continue;
          const double score = (1.0 - cosine) / (1.0 - cos_max) + dist / c.line_distance_m;
          if (score < best_score || (score == best_score && id < best)) best_score = score, best = id;
        }
      }
  if (best == 0) {
    Belief b;
    b.set(LineValue{point, direction});
    b.set_sigma(PositionSigma{sigma_m});
    b.wp = line_wp(point, direction, frame);
    b.source_robot = source;
    b.observations = 1;
    b.frame = frame;
    b.first_seq = b.last_seq = seq;
    return add(std::move(b));
  }
  Belief& b = modify_begin(best);
  const std::optional<Belief> before = peer_evidence ? std::optional<Belief>(b) : std::nullopt;
  const Weights w = (shared_evidence(b) ? intersect : weights)(b.sigma<PositionSigma>().position_m, sigma_m);
  const LineValue had = b.as<LineValue>();
  const Eigen::Vector3d p1 = had.point, d1 = had.direction;
  const Eigen::Vector3d d2 = d1.dot(direction) < 0 ? Eigen::Vector3d(-direction) : direction;
  const Eigen::Vector3d p2 = point + (p1 - point).dot(d2) * d2;  // the new line's point nearest the old one's
  const Eigen::Vector3d d = (w.w1 * d1 + w.w2 * d2).normalized();
  const Eigen::Vector3d p = w.w1 * p1 + w.w2 * p2;
  b.set(LineValue{p, d});
  b.set_sigma(PositionSigma{w.sigma});
  b.wp = line_wp(p, d, frame);
  b.last_seq = std::max(b.last_seq, seq);
  finish_merge(best, before);
  return best;
}

BeliefId BeliefStore::Impl::revise_point(const Eigen::Vector3d& position, double sigma_m, CornerKind kind, Frame frame, std::uint64_t seq,
                                         const std::string& source, double pose_part_m) {
  const RevisionConfig& c = config;
  const long px = cell(position.x(), kPointCell_m), py = cell(position.y(), kPointCell_m), pz = cell(position.z(), kPointCell_m);
  const int r = std::max(1, static_cast<int>(std::ceil(c.point_distance_m / kPointCell_m)));
  BeliefId best = 0;
  double best_dist = std::numeric_limits<double>::infinity();
  for (long a = px - r; a <= px + r; ++a)
    for (long b = py - r; b <= py + r; ++b)
      for (long z = pz - r; z <= pz + r; ++z) {
        const auto* ids = point_position.at(pack(a, b, z));
        if (!ids) continue;
        for (BeliefId id : *ids) {
          const Belief& q = beliefs.at(id);
          if (q.frame != frame) continue;
          const double dist = (q.as<PointValue>().position - position).norm();
          if (dist < c.point_distance_m && (dist < best_dist || (dist == best_dist && id < best))) best_dist = dist, best = id;
        }
      }
  if (best == 0) {
    Belief b;
    b.set(PointValue{position, static_cast<double>(kind)});
    b.set_sigma(PositionSigma{sigma_m});
    b.wp = point_wp(position, frame);
    b.source_robot = source;
    b.observations = 1;
    b.frame = frame;
    b.first_seq = b.last_seq = seq;
    return add(std::move(b));
  }
  Belief& b = modify_begin(best);
  const std::optional<Belief> before = peer_evidence ? std::optional<Belief>(b) : std::nullopt;
  const double had_sigma = b.sigma<PositionSigma>().position_m;
  const Weights w = (shared_evidence(b) ? intersect : weights)(had_sigma, sigma_m);
  const PointValue had = b.as<PointValue>();
  const Eigen::Vector3d p = w.w1 * had.position + w.w2 * position;
  const double k = had.kind == static_cast<double>(CornerKind::Unknown) ? static_cast<double>(kind) : had.kind;
  b.set(PointValue{p, k});
  b.set_sigma(PositionSigma{correlated_floor(w.sigma, had_sigma, pose_part_m)});
  b.wp = point_wp(p, frame);
  b.last_seq = std::max(b.last_seq, seq);
  finish_merge(best, before);
  return best;
}

BeliefId BeliefStore::Impl::match_cylinder(const wp::Cylinder& c, Frame frame, BeliefId exclude) const {
  const RevisionConfig& k = config;
  const double cos_max = std::cos(deg(k.cylinder_angle_deg));
  // Two axes within the angle and distance have feet (the points nearest
  // the origin) within a cell of each other unless they are far along the
  // axis from the origin (> ~10 m for 5°): the ±1 cells, as for lines.
  const Eigen::Vector3d f = axis_foot(c.axis_point, c.axis);
  const long fx = cell(f.x(), kCylinderCell_m), fy = cell(f.y(), kCylinderCell_m), fz = cell(f.z(), kCylinderCell_m);
  BeliefId best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (long a = fx - 1; a <= fx + 1; ++a)
    for (long b = fy - 1; b <= fy + 1; ++b)
      for (long z = fz - 1; z <= fz + 1; ++z) {
        const auto* ids = cylinder_foot.at(pack(a, b, z));
        if (!ids) continue;
        for (BeliefId id : *ids) {
          if (id == exclude) continue;
          const Belief& q = beliefs.at(id);
          if (q.frame != frame) continue;
          const double cosine = std::abs(c.axis.dot(cylinder_axis(q)));  // an axis has no sign
          // The distance between the two axis lines, measured at the new axis point.
          const double dist = geom::Line{cylinder_point(q), cylinder_axis(q)}.distance(c.axis_point);
          const double dr = std::abs(c.radius_m - cylinder_radius(q));
          if (cosine <= cos_max || dist >= k.cylinder_distance_m || dr >= k.cylinder_radius_m) continue;
          const double score = (1.0 - cosine) / (1.0 - cos_max) + dist / k.cylinder_distance_m + dr / k.cylinder_radius_m;
          if (score < best_score || (score == best_score && id < best)) best_score = score, best = id;
        }
      }
  return best;
}

BeliefId BeliefStore::Impl::revise_cylinder(const wp::Cylinder& c, double sigma_m, double sigma_rad, Frame frame, std::uint64_t seq,
                                            const std::string& source) {
  const BeliefId best = match_cylinder(c, frame);
  const double s2 = static_cast<double>(std::max<std::size_t>(c.support, 1));
  if (best == 0) {
    Belief b;
    b.set(CylinderValue{c.axis_point, c.axis, c.radius_m, c.length_m, s2});
    b.set_sigma(CylinderSigma{sigma_m, sigma_rad});
    b.wp = cylinder_wp(c.axis_point, c.axis, c.radius_m, c.length_m, frame);
    b.source_robot = source;
    b.observations = 1;
    b.frame = frame;
    b.first_seq = b.last_seq = seq;
    return add(std::move(b));
  }
  // Γ_O≀R: support-weighted means of the axis and the radius (each view's
  // inliers are its evidence); the merged extent along the axis covers both
  // views' (a pillar seen low, then high, grows).
  Belief& b = modify_begin(best);
  const std::optional<Belief> before = peer_evidence ? std::optional<Belief>(b) : std::nullopt;
  const double s1 = std::max(cylinder_support(b), 1.0);
  double w1 = s1 / (s1 + s2), w2 = s2 / (s1 + s2);
  const bool shared = shared_evidence(b);
  if (shared) {  // the peer's support may hold this one's: intersected on the radial sigma (as planes, above)
    const Weights ci = intersect(b.sigma<CylinderSigma>().radial_m, sigma_m);
    w1 = ci.w1;
    w2 = ci.w2;
  }
  const Eigen::Vector3d p1 = cylinder_point(b), d1 = cylinder_axis(b);
  const Eigen::Vector3d d2 = d1.dot(c.axis) < 0 ? Eigen::Vector3d(-c.axis) : c.axis;
  const Eigen::Vector3d d = (w1 * d1 + w2 * d2).normalized();
  const Eigen::Vector3d centre = w1 * p1 + w2 * c.axis_point;
  const double h1 = 0.5 * cylinder_length(b), h2 = 0.5 * c.length_m;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& end : {Eigen::Vector3d(p1 - h1 * d1), Eigen::Vector3d(p1 + h1 * d1), Eigen::Vector3d(c.axis_point - h2 * d2),
                                     Eigen::Vector3d(c.axis_point + h2 * d2)}) {
    const double t = (end - centre).dot(d);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  const Eigen::Vector3d p = centre + 0.5 * (lo + hi) * d;
  const double radius = w1 * cylinder_radius(b) + w2 * c.radius_m;
  const double length = hi - lo;
  b.set(CylinderValue{p, d, radius, length, shared ? std::max(s1, s2) : s1 + s2});
  // Pooled (support-weighted RMS) sigmas: the residual of the surface.
  auto pooled = [&](double a, double x) { return std::sqrt(w1 * a * a + w2 * x * x); };
  const CylinderSigma had = b.sigma<CylinderSigma>();
  b.set_sigma(CylinderSigma{pooled(had.radial_m, sigma_m), pooled(had.axis_rad, sigma_rad)});
  b.wp = cylinder_wp(p, d, radius, length, frame);
  b.last_seq = std::max(b.last_seq, seq);
  finish_merge(best, before);
  return best;
}

// --- validation -----------------------------------------------------------------

namespace {

Error invalid(std::string message) { return Error{ErrorCode::Invalid, std::move(message)}; }

std::optional<Error> check_vector(const Eigen::Vector3d& v, const std::string& what) {
  if (!finite(v)) return invalid(fmt::format("{} is not finite ({}, {}, {})", what, v.x(), v.y(), v.z()));
  return std::nullopt;
}
std::optional<Error> check_unit(const Eigen::Vector3d& v, const std::string& what) {
  if (auto e = check_vector(v, what)) return e;
  if (std::abs(1.0 - v.norm()) > 1e-3) return invalid(fmt::format("{} is not unit length (|n| = {:g})", what, v.norm()));
  return std::nullopt;
}
std::optional<Error> check_scalar(double x, const std::string& what, bool non_negative = false) {
  if (!std::isfinite(x)) return invalid(fmt::format("{} is not finite ({})", what, x));
  if (non_negative && x < 0) return invalid(fmt::format("{} is negative ({:g})", what, x));
  return std::nullopt;
}
std::optional<Error> check_radius(double r, double max_m, const std::string& what) {
  if (auto e = check_scalar(r, what)) return e;
  if (!(r > 0 && r < max_m)) return invalid(fmt::format("{} = {:g} is not a cylinder radius (0 < r < {:g} m)", what, r, max_m));
  return std::nullopt;
}
std::optional<Error> check_index(int i, std::size_t n, const std::string& what, bool optional) {
  if ((optional && i == -1) || (i >= 0 && static_cast<std::size_t>(i) < n)) return std::nullopt;
  return invalid(fmt::format("{} = {} is not a plane index (the frame has {} planes)", what, i, n));
}
std::optional<Error> check_pose(const Eigen::Isometry3d& pose, const std::string& what) {
  if (!pose.matrix().allFinite()) return invalid(fmt::format("{} is not finite", what));
  const Eigen::Matrix3d r = pose.linear();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || r.determinant() < 0)
    return invalid(fmt::format("{} is not a rigid transform (its rotation is not orthonormal and right-handed)", what));
  if (!pose.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9))
    return invalid(fmt::format("{} is not a rigid transform (last row is not 0, 0, 0, 1)", what));
  return std::nullopt;
}

}  // namespace

Status BeliefStore::validate(const Observation& o) const {
  const RevisionConfig& c = impl_->config;
  if (o.robot_id != impl_->robot_id)
    return invalid(fmt::format("robot_id '{}' is not this store's robot '{}'", o.robot_id, impl_->robot_id));
  const auto& w = o.wps;
  const std::size_t n = w.planes.size();
  if (n > c.max_planes) return invalid(fmt::format("planes: {} planes, more than max_planes ({})", n, c.max_planes));
  if (w.lines.size() > c.max_lines) return invalid(fmt::format("lines: {} lines, more than max_lines ({})", w.lines.size(), c.max_lines));
  if (w.points.size() > c.max_points)
    return invalid(fmt::format("points: {} points, more than max_points ({})", w.points.size(), c.max_points));
  if (w.cylinders.size() > c.max_cylinders)
    return invalid(fmt::format("cylinders: {} cylinders, more than max_cylinders ({})", w.cylinders.size(), c.max_cylinders));
  if (!o.rgb.empty()) {
    // The world frame image: a Kinect-sized RGB frame or smaller (2 Mpx, the DepthFrame bound).
    if (o.rgb_width <= 0 || o.rgb_height <= 0 || static_cast<long>(o.rgb_width) * o.rgb_height > 2097152 ||
        o.rgb.size() != static_cast<std::size_t>(o.rgb_width) * static_cast<std::size_t>(o.rgb_height) * 3)
      return invalid(fmt::format("rgb: {} bytes for a {} x {} RGB image (3 bytes a pixel, at most 2 Mpx)", o.rgb.size(), o.rgb_width, o.rgb_height));
    if (!w.world_frame) return invalid("rgb: a world frame image comes with a world frame; this set has none");
    if (!(std::isfinite(o.rgb_fx) && std::isfinite(o.rgb_fy) && std::isfinite(o.rgb_cx) && std::isfinite(o.rgb_cy)) ||
        (o.rgb_fx == 0.0) != (o.rgb_fy == 0.0))
      return invalid(fmt::format("rgb camera: fx {} fy {} cx {} cy {} are not finite, or only one focal length is zero", o.rgb_fx, o.rgb_fy, o.rgb_cx,
                                 o.rgb_cy));
    if (!o.robot_T_camera.matrix().allFinite()) return invalid("rgb camera: robot_T_camera is not finite");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = w.planes[i];
    const std::string at = fmt::format("planes[{}]", i);
    if (auto e = check_unit(p.normal, at + ".normal")) return *e;
    if (auto e = check_scalar(p.offset_m, at + ".offset_m")) return *e;
    if (auto e = check_scalar(p.rms_m, at + ".rms_m", true)) return *e;
    if (auto e = check_vector(p.centroid, at + ".centroid")) return *e;
    if (auto e = check_scalar(p.area_m2, at + ".area_m2", true)) return *e;
  }
  for (std::size_t i = 0; i < w.lines.size(); ++i) {
    const auto& l = w.lines[i];
    const std::string at = fmt::format("lines[{}]", i);
    if (auto e = check_vector(l.point, at + ".point")) return *e;
    if (auto e = check_unit(l.direction, at + ".direction")) return *e;
    if (auto e = check_scalar(l.uncertainty, at + ".uncertainty", true)) return *e;
    if (auto e = check_index(l.plane_a, n, at + ".plane_a", true)) return *e;
    if (auto e = check_index(l.plane_b, n, at + ".plane_b", true)) return *e;
  }
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    const auto& p = w.points[i];
    const std::string at = fmt::format("points[{}]", i);
    if (auto e = check_vector(p.position, at + ".position")) return *e;
    if (auto e = check_scalar(p.uncertainty, at + ".uncertainty", true)) return *e;
    if (auto e = check_index(p.plane_a, n, at + ".plane_a", true)) return *e;
    if (auto e = check_index(p.plane_b, n, at + ".plane_b", true)) return *e;
    if (auto e = check_index(p.plane_c, n, at + ".plane_c", true)) return *e;
  }
  for (std::size_t i = 0; i < w.cylinders.size(); ++i) {
    const auto& cy = w.cylinders[i];
    const std::string at = fmt::format("cylinders[{}]", i);
    if (auto e = check_vector(cy.axis_point, at + ".axis_point")) return *e;
    if (auto e = check_unit(cy.axis, at + ".axis")) return *e;
    if (auto e = check_radius(cy.radius_m, c.max_cylinder_radius_m, at + ".radius_m")) return *e;
    if (auto e = check_scalar(cy.length_m, at + ".length_m", true)) return *e;
    if (auto e = check_scalar(cy.rms_m, at + ".rms_m", true)) return *e;
    if (auto e = check_scalar(cy.area_m2, at + ".area_m2", true)) return *e;
  }
  if (auto e = check_index(w.floor, n, "floor", true)) return *e;
  if (w.world_frame) {
    const auto& f = *w.world_frame;
    if (auto e = check_pose(f.robot_T_world, "world_frame.robot_T_world")) return *e;
    for (std::size_t i = 0; i < 3; ++i) {
      if (auto e = check_index(f.planes[i], n, fmt::format("world_frame.planes[{}]", i), true)) return *e;
      if (auto e = check_scalar(f.uncertainty[i], fmt::format("world_frame.uncertainty[{}]", i), true)) return *e;
    }
  }
  if (o.has_odometry)
    if (auto e = check_pose(o.odom_T_robot, "odom_T_robot")) return *e;
  return std::monostate{};
}

// --- one frame ----------------------------------------------------------------

Expected<FrameReport> BeliefStore::revise(const Observation& o) {
  const StoreState& st = impl_->state;
  if (!(st.has_last_seq && o.seq <= st.last_seq))
    if (auto v = validate(o); !v) return v.error();
  return impl_->revise(o, false);
}

Expected<FrameReport> BeliefStore::Impl::revise(const Observation& o, bool adopt_pending) {
  Impl& s = *this;
  const std::size_t wps_in = o.wps.planes.size() + o.wps.lines.size() + o.wps.points.size() + o.wps.cylinders.size();
  if (s.state.has_last_seq && o.seq <= s.state.last_seq) {
    // A replay after a crash, or a late duplicate: already revised.
    FrameReport r;
    r.seq = o.seq;
    r.duplicate = true;
    r.wps_in = wps_in;
    r.world_frame_known = s.state.world_frame_known;
    r.belief_count = s.beliefs.size();
    return r;
  }

  // Where is the robot? Decided before anything changes, so a frame that
  // cannot be placed leaves the store untouched. Before the world frame a
  // frame with odometry is placed in the odometry frame (Algorithm 9's pose,
  // the start pose its origin: DESIGN.md §3, "Frames"), so that views from
  // different poses merge only where they are the same surface; without
  // odometry it stays in that moment's robot frame (thesis §3.2.3).
  std::optional<Eigen::Isometry3d> world_T_robot;
  const bool adopt = !s.state.world_frame_known && o.wps.world_frame.has_value() && (adopt_pending || s.config.adopt_world_frame_on_sight);
  // Where the frame's WPs go (and went) in the odometry frame: odometry
  // corrected by the walls seen again; the pending frame keeps the placement it had.
  // Before the world frame, state.world_T_odom holds the correction so far
  // (the beliefs' frame from odometry's), so a frame without walls to match
  // keeps the last frame's correction rather than odometry's whole drift.
  Eigen::Isometry3d odom_T_placed = o.odom_T_robot;
  if (!s.state.world_frame_known && o.has_odometry)
    odom_T_placed = adopt_pending && s.pending_placement ? *s.pending_placement
                                                         : s.register_in_odometry_frame(o.wps, s.state.world_T_odom * o.odom_T_robot);
  // The brain adopts in state 14 (§3.6.7): until then the candidate waits.
  if (!adopt_pending && !s.config.adopt_world_frame_on_sight) {
    // Lost (§3.7), a corner in view is kept for relocalizing (adopt_world_frame).
    const bool looking = !s.state.world_frame_known || (s.config.localize && s.has_pose_belief() && s.lost(s.pose_covariance()));
    s.pending_world_frame = looking && o.wps.world_frame ? std::optional<Observation>(o) : std::nullopt;
    s.pending_placement = s.pending_world_frame ? std::optional<Eigen::Isometry3d>(odom_T_placed) : std::nullopt;
  }
  if (adopt) s.pending_world_frame.reset(), s.pending_placement.reset();
  // Landmark localization (§5.4.2): the odometry's prediction corrected by
  // the map's landmarks this frame sees again.
  std::optional<Impl::Localized> localized;
  if (adopt) {
    world_T_robot = o.wps.world_frame->robot_T_world.inverse();
  } else if (s.state.world_frame_known) {
    if (o.has_odometry) {
      world_T_robot = s.state.world_T_odom * o.odom_T_robot;
      if (s.config.localize && s.has_pose_belief()) {
        localized = s.localize(o.wps, *world_T_robot, s.pose_covariance());
        world_T_robot = localized->world_T_robot;
      }
    } else if (o.wps.world_frame)
      world_T_robot = o.wps.world_frame->robot_T_world.inverse();  // the corner re-seen: relocalized
    else
      return invalid(fmt::format("frame {} has no odometry and no world frame of its own: it cannot be placed in the world frame", o.seq));
  }

  // The pending frame (state 14) was revised into the odometry frame when
  // it was taken: carried into the world below, it is not revised twice.
  const bool already_revised = adopt && adopt_pending && o.has_odometry;
  if (adopt) {
    // Without odometry the odometry frame is this first frame's robot frame.
    s.state.world_T_odom = *world_T_robot * (o.has_odometry ? o.odom_T_robot.inverse() : Eigen::Isometry3d::Identity());
    if (o.has_odometry) {
      // Beyond the thesis (DESIGN.md §3, "Frames"): what was seen before is
      // in the odometry frame, so it is re-expressed with the corner's
      // transform rather than lost. Plans that forget as they move (Find
      // World Frame's even states) have little left to carry.
      // The beliefs were placed with the corrected pose: its inverse takes them to the corner.
      s.reexpress_in_world(*world_T_robot * odom_T_placed.inverse(), o.seq);
    } else {
      // §3.2.3: "All data acquired in the previous time steps before the world
      // frame is found are deleted, and data found in the current time step are
      // represented in this world frame."
      std::vector<BeliefId> stale;
      for (BeliefType t : {BeliefType::Plane, BeliefType::Line, BeliefType::Point, BeliefType::PlanePair, BeliefType::Corner, BeliefType::Cube,
                           BeliefType::Cylinder})
        for (BeliefId id : s.by_type[static_cast<std::size_t>(t)])
          if (s.beliefs.at(id).frame == Frame::Robot) stale.push_back(id);
      for (BeliefId id : stale) s.remove(id);
    }
    s.state.world_frame_known = true;
  }

  if (!s.state.world_frame_known && o.has_odometry) s.state.world_T_odom = odom_T_placed * o.odom_T_robot.inverse();
  // The correction moves the odometry frame, so the next motion update
  // predicts from the corrected pose.
  bool lost_here = false, revise_wps = true, floor_contradicts = false;
  Eigen::Matrix3d placing_covariance = Eigen::Matrix3d::Zero();  // the pose's that places this frame's landmarks (localized frames)
  if (localized) {
    s.state.world_T_odom = localized->world_T_robot * o.odom_T_robot.inverse();
    Eigen::Matrix3d covariance = localized->covariance;
    const bool was_lost = s.lost(covariance);
    // Lost (§3.7) shows as frames whose walls mostly do not match while the
    // map's should be in view; a match by chance among them does not clear it.
    const bool mostly_unmatched = localized->walls_seen >= 2 && 2 * localized->walls_matched < localized->walls_seen;
    // Or walls stand where the floor map saw open floor: a robot carried
    // along a wall still sees that wall where the map has it, but not the
    // floor that ends at the wall ahead.
    // Deep by the pose's 2 sigma as well: a wall seen from an uncertain pose
    // lies about that far from where the map has it without contradicting it.
    const double deep_m = std::max(0.15, 2 * std::sqrt(std::max(localized->covariance(0, 0), localized->covariance(1, 1))));
    floor_contradicts = s.floor_agreement(o.wps.floor_scan, localized->world_T_robot, deep_m).walls_on_free_floor();
    const bool inconsistent = (mostly_unmatched && localized->expected > 0) || floor_contradicts;
    // A frame of new walls where the map has none in view neither clears nor extends it.
    const bool consistent = localized->matched > 0 && !mostly_unmatched && !floor_contradicts;
    if (consistent) {
      s.state.unmatched_frames = 0;
    } else if (inconsistent && !was_lost) {
      if (s.state.unmatched_frames++ == 0) s.state.unmatched_since_seq = o.seq;
    }
    if (!was_lost && s.state.unmatched_frames >= s.config.lost_after_frames) {
      // Walls in view, frame after frame, and none of them the map's: the
      // robot is not where it believes (moved without odometry, §3.7).
      const double m = s.config.lost_sigma_m, r = s.config.lost_sigma_rad;
      covariance = Eigen::Vector3d(m * m, m * m, r * r).asDiagonal();
      lost_here = true;
      s.report_note = fmt::format("LOST after {} frames that disagree with the map: {} (rediscovery, §3.7)", s.state.unmatched_frames,
                                  floor_contradicts ? "walls stand where the floor map has open floor" : "most walls in view are not the map's");
      // What those frames put into the map was placed wrongly: taken out.
      std::vector<BeliefId> misplaced;
      for (const auto& [id, b] : s.beliefs)
        if (b.frame == Frame::World && b.first_seq >= s.state.unmatched_since_seq && b.name.empty() && b.type != BeliefType::WorldFrame)
          misplaced.push_back(id);
      for (BeliefId id : misplaced) s.remove(id);
    }
    // A lost robot's frames cannot be placed: nothing goes into the map.
    revise_wps = !s.lost(covariance);
    s.set_pose(localized->world_T_robot, covariance);
    placing_covariance = covariance;
  }
  // The robot pose belief follows a correction at once, not at the next
  // motion update: the plans' next decision reads where the robot is
  // (issue 21 §2: drive_to, nearest). Unchanged when nothing was corrected.
  if (o.has_odometry)
    if (const Belief* pose = s.named("robot_pose", 1); pose && pose->type == BeliefType::Pose) {
      const Eigen::Isometry3d now = s.state.world_T_odom * o.odom_T_robot;
      if (!now.matrix().isApprox(pose->as<PoseValue>().pose.matrix(), 1e-12)) {
        Belief& m = s.modify_begin(pose->id);
        m.set(PoseValue{now});
        s.modify_end(m.id, Change::Kind::Updated);
      }
    }
  const Frame frame = world_T_robot ? Frame::World : Frame::Robot;
  const Eigen::Isometry3d T = world_T_robot.value_or(o.has_odometry ? odom_T_placed : Eigen::Isometry3d::Identity());
  // §5.3.2.2-3: the frame's floor points and boundary into the floor map.
  // Not a frame that contradicts the floor map: what it would paint over
  // could not be taken out again as its beliefs are when it proves lost.
  if (frame == Frame::World && revise_wps && !floor_contradicts && !o.wps.floor_scan.empty()) s.state.floor_map.integrate(T, o.wps.floor_scan);
  const auto& w = o.wps;
  std::vector<BeliefId> plane_ids(w.planes.size());
  std::set<BeliefId> changed;
  // §5.4: a landmark placed by a pose is as uncertain as the pose too (to
  // first order): the map's walls then weigh the frames that placed them
  // by how well the robot knew where it was, and gate the frames that
  // localize against them by the same.
  const Eigen::Vector2d placed_at = T.translation().head<2>();
  auto plane_pose_variance = [&](const geom::Plane& p, double& var_d, double& var_n) {
    const Eigen::Vector2d n(p.normal.x(), p.normal.y());
    // d = n·x: a move δt shifts it by n·δt, a turn δψ about the robot by (Jn)·t δψ.
    const Eigen::Vector3d j(n.x(), n.y(), -n.y() * placed_at.x() + n.x() * placed_at.y());
    var_d = j.dot(placing_covariance * j);
    var_n = n.squaredNorm() * placing_covariance(2, 2);
  };
  auto point_pose_variance = [&](const Eigen::Vector3d& world_xyz) {
    const double lever = (world_xyz.head<2>() - placed_at).norm();
    return 0.5 * (placing_covariance(0, 0) + placing_covariance(1, 1)) + lever * lever * placing_covariance(2, 2);
  };
  for (std::size_t i = 0; revise_wps && i < w.planes.size(); ++i) {
    wp::Plane p = w.planes[i];
    static_cast<geom::Plane&>(p) = p.transformed(T);
    p.centroid = T * p.centroid;
    const double sigma_d = std::max(p.rms_m, s.config.min_sigma_m);
    const double sigma_n = std::max(sigma_d / std::max(std::sqrt(p.area_m2), 0.1), s.config.min_sigma_rad);  // a fit's normal error: its RMS over its extent
    double var_d = 0, var_n = 0;
    if (frame == Frame::World) plane_pose_variance(p, var_d, var_n);
    // Re-expressed already: the belief each plane went into, found again.
    plane_ids[i] = already_revised ? s.match_plane(p.normal, p.offset_m, frame)
                                   : s.revise_plane(p, std::sqrt(sigma_d * sigma_d + var_d), std::sqrt(sigma_n * sigma_n + var_n), frame, o.seq, s.robot_id,
                                                    PlaneSigma{std::sqrt(var_d), std::sqrt(var_n)});
    if (plane_ids[i] != 0) changed.insert(plane_ids[i]);
  }
  if (!already_revised && revise_wps) {
    for (const auto& l : w.lines)
      s.revise_line(T * l.point, T.linear() * l.direction, std::max(l.uncertainty, s.config.min_sigma_m), frame, o.seq, s.robot_id);
    for (const auto& p : w.points) {
      CornerKind kind = CornerKind::Unknown;
      if (p.plane_a >= 0 && p.plane_b >= 0 && p.plane_c >= 0)
        kind = classify({&w.planes[static_cast<std::size_t>(p.plane_a)], &w.planes[static_cast<std::size_t>(p.plane_b)],
                         &w.planes[static_cast<std::size_t>(p.plane_c)]});
      const Eigen::Vector3d at = T * p.position;
      const double sigma = std::max(p.uncertainty, s.config.min_sigma_m);
      const double pose_var = frame == Frame::World ? point_pose_variance(at) : 0.0;
      s.revise_point(at, std::sqrt(sigma * sigma + pose_var), kind, frame, o.seq, s.robot_id, std::sqrt(pose_var));
    }
    for (const auto& cy : w.cylinders) {
      wp::Cylinder c = cy;
      c.axis_point = T * cy.axis_point;
      c.axis = (T.linear() * cy.axis).normalized();
      const double fit_m = std::max(c.rms_m, s.config.min_sigma_m);
      // An axis fit's direction error is about its radial RMS over its length.
      const double sigma_rad = std::max(fit_m / std::max(c.length_m, 0.1), s.config.min_sigma_rad);
      const double sigma_m = std::sqrt(fit_m * fit_m + (frame == Frame::World ? point_pose_variance(c.axis_point) : 0.0));
      s.revise_cylinder(c, sigma_m, sigma_rad, frame, o.seq, s.robot_id);
    }
  }

  // Belief 9 holds the id of the floor plane (§3.6.5).
  if (w.floor >= 0 && plane_ids[static_cast<std::size_t>(w.floor)] != 0)
    s.set_innate("floor", 9, FactValue{static_cast<double>(plane_ids[static_cast<std::size_t>(w.floor)])});

  if (adopt) {
    const auto& f = *w.world_frame;
    Belief b;
    b.set(WorldFrameValue{f.robot_T_world});
    b.name = "";
    b.set_sigma(WorldFrameSigma{f.uncertainty[0], f.uncertainty[1], f.uncertainty[2]});
    for (int i : f.planes)
      if (i >= 0 && plane_ids[static_cast<std::size_t>(i)] != 0) b.children.push_back(plane_ids[static_cast<std::size_t>(i)]);
    std::sort(b.children.begin(), b.children.end());
    b.children.erase(std::unique(b.children.begin(), b.children.end()), b.children.end());
    b.wp = world_frame_wp();
    b.source_robot = s.robot_id;
    b.observations = 1;
    b.frame = Frame::World;
    b.first_seq = b.last_seq = o.seq;
    s.add(std::move(b));
    s.set_innate("ever_localized", 8, FactValue{1.0});
    // The pose starts as certain as the corner fit (Algorithm 7 line 16).
    const double sm = std::max({s.config.adopt_sigma_m, f.uncertainty[0], f.uncertainty[1], f.uncertainty[2]});
    s.state.unmatched_frames = 0;
    s.set_pose(*world_T_robot, Eigen::Vector3d(sm * sm, sm * sm, std::pow(s.config.adopt_sigma_rad, 2)).asDiagonal());
    if (!o.rgb.empty()) {
      // Belief 11 (§3.6.5) with its camera (§5.5.1): [w, h, fx, fy, cx, cy, camera_T_world].
      Image2Value value{static_cast<double>(o.rgb_width), static_cast<double>(o.rgb_height), std::nullopt};
      if (o.rgb_fx != 0.0) value.camera = ImageCamera{o.rgb_fx, o.rgb_fy, o.rgb_cx, o.rgb_cy, o.robot_T_camera.inverse() * f.robot_T_world};
      s.set_image("world_frame_image", 11, value, o.rgb);
    }
  }
  if (world_T_robot) s.set_innate("robot_pose", 1, PoseValue{*world_T_robot});

  s.combine(changed, o.seq);
  s.state.has_last_seq = true;
  s.state.last_seq = o.seq;
  FrameReport report = s.finish(o.seq, wps_in);
  if (localized) {
    report.landmarks_matched = localized->matched;
    report.correction_m = localized->correction_m;
    report.correction_rad = localized->correction_rad;
    report.lost = lost_here;
  }
  return report;
}

Eigen::Isometry3d BeliefStore::Impl::register_in_odometry_frame(const wp::WpSet& wps, const Eigen::Isometry3d& odom_T_robot) const {
  const RevisionConfig& c = config;
  if (c.register_max_yaw_deg <= 0) return odom_T_robot;
  const double max_yaw = deg(c.register_max_yaw_deg);
  const Eigen::Vector3d at = odom_T_robot.translation();
  struct Pair {
    double yaw, weight;
    Eigen::Vector3d normal;  // the belief's
    double shift;            // the belief's distance from the robot minus the observation's
  };
  std::vector<Pair> pairs;
  auto horizontal = [](const Eigen::Vector3d& n) { return Eigen::Vector2d(n.x(), n.y()); };
  auto score = [&](const Pair& q) { return std::abs(q.yaw) / max_yaw + std::abs(q.shift) / c.register_max_shift_m; };
  for (const auto& seen : wps.planes) {
    if (std::abs(seen.normal.z()) > 0.1 || seen.area_m2 < c.register_min_area_m2) continue;
    const geom::Plane in_odom = static_cast<const geom::Plane&>(seen).transformed(odom_T_robot);
    const Eigen::Vector3d& n = in_odom.normal;
    const double d = in_odom.offset_m;
    std::optional<Pair> best;  // the nearest match: yaw and shift, each over its bound
    for (BeliefId id : by_type[static_cast<std::size_t>(BeliefType::Plane)]) {
      const Belief& b = beliefs.at(id);
      const Eigen::Vector3d nb = plane_normal(b);
      if (b.frame != Frame::Robot || std::abs(nb.z()) > 0.1 || plane_area(b) < c.register_min_area_m2) continue;
      const Eigen::Vector2d h1 = horizontal(n).normalized(), h2 = horizontal(nb).normalized();
      const double yaw = std::atan2(h1.x() * h2.y() - h1.y() * h2.x(), h1.dot(h2));
      // A turn about the robot keeps a wall's distance from it.
      const double shift = (plane_offset(b) - nb.dot(at)) - (d - n.dot(at));
      if (std::abs(yaw) >= max_yaw || std::abs(shift) >= c.register_max_shift_m) continue;
      const Pair p{yaw, std::min(seen.area_m2, plane_area(b)), nb, shift};
      if (!best || score(p) < score(*best)) best = p;
    }
    if (best) pairs.push_back(*best);
  }
  if (pairs.empty()) return odom_T_robot;
  // The weighted median yaw; pairs more than 2° from it are not the same surface.
  std::vector<Pair> by_yaw = pairs;
  std::sort(by_yaw.begin(), by_yaw.end(), [](const Pair& a, const Pair& b) { return a.yaw < b.yaw; });
  double total = 0, run = 0, median = 0;
  for (const auto& p : by_yaw) total += p.weight;
  for (const auto& p : by_yaw)
    if ((run += p.weight) >= total / 2) {
      median = p.yaw;
      break;
    }
  double sum_w = 0, sum_yaw = 0;
  Eigen::Matrix2d normal_eq = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (const auto& p : pairs) {
    if (std::abs(p.yaw - median) > deg(2.0)) continue;
    sum_w += p.weight;
    sum_yaw += p.weight * p.yaw;
    // n·t = shift for the translation t that moves the seen plane onto the belief.
    const Eigen::Vector2d h = horizontal(p.normal).normalized();
    normal_eq += p.weight * h * h.transpose();
    rhs += p.weight * p.shift * h;
  }
  const double yaw = sum_yaw / sum_w;
  // Only the directions the matched walls constrain (one wall: along its normal).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(normal_eq);
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  for (int k = 0; k < 2; ++k)
    if (eig.eigenvalues()(k) > 1e-3 * eig.eigenvalues().maxCoeff())
      t += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).dot(rhs) / eig.eigenvalues()(k);
  if (t.norm() > c.register_max_shift_m) t *= c.register_max_shift_m / t.norm();
  // Turn about the robot, then shift: odom_T_robot' = (t) · Rz(yaw) about `at` · odom_T_robot.
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
  correction.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  correction.translation() = at - correction.linear() * at + Eigen::Vector3d(t.x(), t.y(), 0);
  return correction * odom_T_robot;
}

void BeliefStore::Impl::reexpress_in_world(const Eigen::Isometry3d& T, std::uint64_t seq) {
  // Combined WPs go first (their children are about to move); they are
  // re-derived from the carried planes below (§3.2.5).
  std::vector<BeliefId> combos;
  for (BeliefType t : {BeliefType::PlanePair, BeliefType::Corner, BeliefType::Cube})
    for (BeliefId id : by_type[static_cast<std::size_t>(t)])
      if (beliefs.at(id).frame == Frame::Robot) combos.push_back(id);
  for (BeliefId id : combos) remove(id);
  std::set<BeliefId> planes;
  for (BeliefType t : {BeliefType::Plane, BeliefType::Line, BeliefType::Point, BeliefType::Cylinder}) {
    const std::vector<BeliefId> ids(by_type[static_cast<std::size_t>(t)].begin(), by_type[static_cast<std::size_t>(t)].end());
    for (BeliefId id : ids) {
      if (beliefs.at(id).frame != Frame::Robot) continue;
      Belief& b = modify_begin(id);
      b.frame = Frame::World;
      switch (t) {
        case BeliefType::Plane: {
          const geom::Plane moved = geom::Plane{plane_normal(b), plane_offset(b)}.transformed(T);
          const Eigen::Vector3d& n = moved.normal;
          const Eigen::Vector3d c = T * plane_centroid(b);
          b.set(PlaneValue{n, moved.offset_m, c, plane_area(b)});
          b.wp = plane_wp(n, c, b.frame);
          planes.insert(id);
          break;
        }
        case BeliefType::Line: {
          const LineValue had = b.as<LineValue>();
          const Eigen::Vector3d p = T * had.point, d = (T.linear() * had.direction).normalized();
          b.set(LineValue{p, d});
          b.wp = line_wp(p, d, b.frame);
          break;
        }
        case BeliefType::Point: {
          const PointValue had = b.as<PointValue>();
          const Eigen::Vector3d p = T * had.position;
          b.set(PointValue{p, had.kind});
          b.wp = point_wp(p, b.frame);
          break;
        }
        default: {  // Cylinder
          const CylinderValue had = b.as<CylinderValue>();
          const Eigen::Vector3d p = T * had.axis_point, a = (T.linear() * had.axis).normalized();
          b.set(CylinderValue{p, a, had.radius_m, had.length_m, had.support});
          b.wp = cylinder_wp(p, a, cylinder_radius(b), cylinder_length(b), b.frame);
          break;
        }
      }
      modify_end(id, Change::Kind::Updated);
    }
  }
  combine(planes, seq);
}

// --- beliefs proposed by other participants ---------------------------------------

Expected<FrameReport> BeliefStore::assert_belief(const Belief& b, std::string_view from_robot) {
  Impl& s = *impl_;
  if (from_robot != s.robot_id)
    return invalid(fmt::format("from_robot '{}' is not this store's robot '{}'", from_robot, s.robot_id));
  if (static_cast<int>(b.type) >= kBeliefTypeCount) return invalid(fmt::format("type {} is not a belief type", static_cast<int>(b.type)));
  const char* tn = type_name(b.type);
  // The asserted numbers as they came (the flat layout): checked here, read typed below.
  if (auto e = check_flat(b.type, b.flat_value())) return invalid(*e);
  const std::vector<double>& uncertainty = b.flat_sigma();
  for (std::size_t i = 0; i < uncertainty.size(); ++i)
    if (std::isnan(uncertainty[i]) || uncertainty[i] < 0)
      return invalid(fmt::format("uncertainty[{}] is not a non-negative number ({})", i, uncertainty[i]));
  if (b.type == BeliefType::Plane)
    if (auto e = check_unit(b.as<PlaneValue>().normal, "value[0..2] (the plane's normal)")) return *e;
  if (b.type == BeliefType::Line)
    if (auto e = check_unit(b.as<LineValue>().direction, "value[3..5] (the line's direction)")) return *e;
  if (b.type == BeliefType::Cylinder) {
    const CylinderValue c = b.as<CylinderValue>();
    if (auto e = check_unit(c.axis, "value[3..5] (the cylinder's axis)")) return *e;
    if (auto e = check_radius(c.radius_m, s.config.max_cylinder_radius_m, "value[6] (the cylinder's radius_m)")) return *e;
    if (c.length_m < 0) return invalid(fmt::format("value[7] (the cylinder's length_m) is negative ({:g})", c.length_m));
    if (c.support < 0) return invalid(fmt::format("value[8] (the cylinder's support) is negative ({:g})", c.support));
  }
  if (b.type == BeliefType::Image2) {
    const Image2Value im = b.as<Image2Value>();
    if (b.image.size() != im.rgb_bytes())
      return invalid(fmt::format("image has {} bytes; {} x {} RGB needs {}", b.image.size(), im.width, im.height, im.width * im.height * 3));
  }
  const std::string want_sig = type_signature(b.type);
  if (!b.wp.empty() || !want_sig.empty()) {
    auto sig = wp_signature(b.wp);
    if (!sig) return Error{ErrorCode::Parse, fmt::format("wp '{}' does not parse: {}", b.wp, sig.error().message)};
    if (*sig != want_sig)
      return invalid(fmt::format("wp '{}' has the structure '{}'; a {} is '{}'", b.wp, *sig, tn, want_sig.empty() ? "(no WP)" : want_sig));
  }
  const Frame mode = s.state.world_frame_known ? Frame::World : Frame::Robot;
  const std::string source = b.source_robot.empty() ? std::string(from_robot) : b.source_robot;
  const std::uint64_t seq = b.last_seq;
  std::set<BeliefId> changed;
  auto frame_ok = [&]() -> Status {
    if (b.frame != mode)
      return invalid(fmt::format("frame is {} but this store holds {}-frame beliefs", b.frame == Frame::World ? "world" : "robot",
                                 mode == Frame::World ? "world" : "robot"));
    return std::monostate{};
  };
  switch (b.type) {
    case BeliefType::Plane: {
      if (auto r = frame_ok(); !r) return r.error();
      const PlaneValue v = b.as<PlaneValue>();
      wp::Plane p;
      p.normal = v.normal;
      p.offset_m = v.offset_m;
      p.centroid = v.centroid;
      p.area_m2 = std::max(0.0, v.area_m2);
      p.rms_m = b.has_sigma() ? b.sigma<PlaneSigma>().offset_m : s.config.min_sigma_m;
      changed.insert(s.revise_plane(p, mode, seq, source));
      break;
    }
    case BeliefType::Line:
      if (auto r = frame_ok(); !r) return r.error();
      s.revise_line(b.as<LineValue>().point, b.as<LineValue>().direction, std::max(b.sigma<PositionSigma>().position_m, s.config.min_sigma_m), mode, seq,
                    source);
      break;
    case BeliefType::Point: {
      if (auto r = frame_ok(); !r) return r.error();
      const PointValue v = b.as<PointValue>();
      const int k = static_cast<int>(v.kind);
      if (k < 0 || k > 2) return invalid(fmt::format("value[3] = {} is not a corner kind (0 unknown, 1 concave, 2 convex)", v.kind));
      s.revise_point(v.position, std::max(b.sigma<PositionSigma>().position_m, s.config.min_sigma_m), static_cast<CornerKind>(k),
                     mode, seq, source);
      break;
    }
    case BeliefType::Cylinder: {
      if (auto r = frame_ok(); !r) return r.error();
      const CylinderSigma sigma = b.sigma<CylinderSigma>();
      const double sigma_m = std::max(sigma.radial_m, s.config.min_sigma_m);
      const double sigma_rad = std::max(sigma.axis_rad, s.config.min_sigma_rad);
      s.revise_cylinder(cylinder_of(b), sigma_m, sigma_rad, mode, seq, source);
      break;
    }
    case BeliefType::PlanePair:
    case BeliefType::Corner:
    case BeliefType::Cube: {
      // Combined WPs are derived, not trusted: this store re-derives them
      // from its own planes, the children named.
      const std::size_t need = b.type == BeliefType::PlanePair ? 2 : b.type == BeliefType::Corner ? 3 : 6;
      if (b.children.size() != need) return invalid(fmt::format("children: a {} has {} planes, got {}", tn, need, b.children.size()));
      for (BeliefId c : b.children) {
        const Belief* child = find(c);
        if (!child || child->type != BeliefType::Plane) return Error{ErrorCode::NotFound, fmt::format("children: {} is not a plane belief of this store", c)};
        changed.insert(c);
      }
      break;
    }
    case BeliefType::WorldFrame:
      return Error{ErrorCode::Unsupported, "a WORLD_FRAME is adopted from perception, not asserted (sharing matches world frames)"};
    default: {
      const Belief* target = find(b.id);
      if (!target && !b.name.empty()) target = find(b.name);
      if (!target) return Error{ErrorCode::NotFound, fmt::format("no belief with id {} or name '{}' to update", b.id, b.name)};
      if (target->type != b.type) return invalid(fmt::format("belief {} is a {}, not a {}", target->id, type_name(target->type), tn));
      if (!target->same_numbers(b) || target->image != b.image) {
        Belief& m = s.modify_begin(target->id);
        m.set(b.typed());
        m.set_sigma(b.sigma<DeclaredSigma>());  // an innate kind: the numbers as asserted
        m.image = b.image;
        s.modify_end(m.id, Change::Kind::Updated);
      }
      break;
    }
  }
  s.combine(changed, seq);
  return s.finish(seq, 1);
}

}  // namespace wpca::beliefs
