#include "convert.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace wpca::nodes {

namespace {

template <class Range>
bool all_finite(const Range& values) {
  for (const auto v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

Error bad(const std::string& what) { return Error{ErrorCode::Invalid, what}; }

std::array<double, 3> arr3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

const char* wire_status(wp::Status s) {
  switch (s) {
    case wp::Status::Ok: return "ok";
    case wp::Status::EmptyFrame: return "empty-frame";
    case wp::Status::NoPlanes: return "no-planes";
    case wp::Status::NoFloor: return "no-floor";
  }
  return "ok";
}

}  // namespace

std::array<double, 16> to_wire(const Eigen::Isometry3d& pose) {
  std::array<double, 16> m{};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[static_cast<std::size_t>(r * 4 + c)] = pose.matrix()(r, c);
  return m;
}

Expected<Eigen::Isometry3d> pose_from_wire(const std::array<double, 16>& m, const std::string& field) {
  if (!all_finite(m)) return bad(field + " has a NaN or infinite entry");
  Eigen::Matrix4d mat;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) mat(r, c) = m[static_cast<std::size_t>(r * 4 + c)];
  if (mat.row(3).head<3>().norm() > 1e-9 || std::abs(mat(3, 3) - 1.0) > 1e-9) return bad(field + " is not a rigid transform (last row must be 0 0 0 1)");
  const Eigen::Matrix3d r = mat.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-3 || r.determinant() < 0)
    return bad(field + " is not a rigid transform (its rotation is not orthonormal)");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.matrix() = mat;
  return pose;
}

std::array<double, 9> covariance_to_wire(const Eigen::Matrix3d& c) {
  std::array<double, 9> out{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(r * 3 + k)] = c(r, k);
  return out;
}

Eigen::Matrix3d covariance_from_wire(const std::array<double, 9>& c) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 9; ++i) out(i / 3, i % 3) = c[static_cast<std::size_t>(i)];
  return out;
}

msg::DepthFrame to_wire(const robot::DepthFrame& frame, const std::string& robot, std::uint64_t seq,
                        const std::optional<Eigen::Isometry3d>& odom_T_robot) {
  msg::DepthFrame out;
  out.robot(robot);
  out.seq(seq);
  out.stamp_s(frame.timestamp_s);
  auto& c = out.camera();
  c.width(static_cast<std::uint16_t>(frame.camera.width));
  c.height(static_cast<std::uint16_t>(frame.camera.height));
  c.fx_px(frame.camera.fx);
  c.fy_px(frame.camera.fy);
  c.cx_px(frame.camera.cx);
  c.cy_px(frame.camera.cy);
  c.k1(frame.camera.k1);
  c.k2(frame.camera.k2);
  c.p1(frame.camera.p1);
  c.p2(frame.camera.p2);
  c.k3(frame.camera.k3);
  c.min_range_m(frame.camera.min_range_m);
  c.max_range_m(frame.camera.max_range_m);
  out.robot_T_camera(to_wire(frame.robot_T_camera));
  out.has_odometry(odom_T_robot.has_value());
  out.odom_T_robot(to_wire(odom_T_robot.value_or(Eigen::Isometry3d::Identity())));
  out.has_truth(frame.has_true_pose);
  out.truth_T_robot(to_wire(frame.world_T_robot));
  out.depth_m(frame.depth_m);
  out.rgb(frame.rgb);
  return out;
}

Expected<ReceivedFrame> from_wire(const msg::DepthFrame& in) {
  ReceivedFrame received;
  robot::DepthFrame& f = received.frame;
  const auto& c = in.camera();
  f.camera.width = c.width();
  f.camera.height = c.height();
  if (f.camera.width == 0 || f.camera.height == 0) return bad(fmt::format("camera size {} x {} is empty", c.width(), c.height()));
  const std::array<double, 13> numbers{c.fx_px(), c.fy_px(), c.cx_px(), c.cy_px(), c.k1(), c.k2(), c.p1(), c.p2(), c.k3(), c.min_range_m(), c.max_range_m(), in.stamp_s(), 0.0};
  if (!all_finite(numbers)) return bad("camera intrinsics or stamp_s hold a NaN or infinite value");
  // fy may be negative (ICL-NUIM); zero focal lengths cannot back-project.
  if (c.fx_px() == 0 || c.fy_px() == 0) return bad("camera focal length fx or fy is zero");
  if (c.min_range_m() < 0 || c.max_range_m() <= c.min_range_m()) return bad("camera range [min_range_m, max_range_m] is empty or negative");
  f.camera.fx = c.fx_px();
  f.camera.fy = c.fy_px();
  f.camera.cx = c.cx_px();
  f.camera.cy = c.cy_px();
  f.camera.k1 = c.k1();
  f.camera.k2 = c.k2();
  f.camera.p1 = c.p1();
  f.camera.p2 = c.p2();
  f.camera.k3 = c.k3();
  f.camera.min_range_m = c.min_range_m();
  f.camera.max_range_m = c.max_range_m();
  if (in.depth_m().size() != f.pixels())
    return bad(fmt::format("depth_m has {} values, the camera has {} x {} = {} pixels", in.depth_m().size(), c.width(), c.height(), f.pixels()));
  if (!in.rgb().empty() && in.rgb().size() != 3 * f.pixels())
    return bad(fmt::format("rgb has {} bytes, expected 0 or 3 x {} pixels", in.rgb().size(), f.pixels()));
  auto mount = pose_from_wire(in.robot_T_camera(), "robot_T_camera");
  if (!mount) return mount.error();
  f.robot_T_camera = *mount;
  if (in.has_odometry()) {
    auto odom = pose_from_wire(in.odom_T_robot(), "odom_T_robot");
    if (!odom) return odom.error();
    received.odom_T_robot = *odom;
  }
  if (in.has_truth()) {
    auto truth = pose_from_wire(in.truth_T_robot(), "truth_T_robot");
    if (!truth) return truth.error();
    f.has_true_pose = true;
    f.world_T_robot = *truth;
  }
  f.timestamp_s = in.stamp_s();
  f.depth_m = in.depth_m();  // NaN means "no depth"; infinities too (perception skips non-finite depth)
  f.rgb = in.rgb();
  return received;
}

msg::WpSet to_wire(const wp::WpSet& set, const std::string& robot, std::uint64_t seq, double stamp_s, bool has_odometry,
                   const Eigen::Isometry3d& odom_T_robot) {
  msg::WpSet out;
  out.robot(robot);
  out.seq(seq);
  out.stamp_s(stamp_s);
  out.status(wire_status(set.status));
  out.message(set.message.substr(0, 255));
  out.has_odometry(has_odometry);
  out.odom_T_robot(to_wire(odom_T_robot));
  for (const auto& p : set.planes) {
    msg::PlaneWp w;
    w.normal(arr3(p.normal));
    w.offset_m(p.offset_m);
    w.rms_m(p.rms_m);
    w.support(static_cast<std::uint32_t>(p.support));
    w.centroid_m(arr3(p.centroid));
    w.area_m2(p.area_m2);
    w.extent_m({p.extent_m.x(), p.extent_m.y()});
    w.extent_axis(arr3(p.extent_axis));
    out.planes().push_back(w);
  }
  for (const auto& l : set.lines) {
    msg::LineWp w;
    w.point_m(arr3(l.point));
    w.direction(arr3(l.direction));
    w.plane_a(l.plane_a);
    w.plane_b(l.plane_b);
    w.uncertainty_m(l.uncertainty);
    out.lines().push_back(w);
  }
  for (const auto& p : set.points) {
    msg::PointWp w;
    w.position_m(arr3(p.position));
    w.plane_a(p.plane_a);
    w.plane_b(p.plane_b);
    w.plane_c(p.plane_c);
    w.uncertainty_m(p.uncertainty);
    w.corner(static_cast<msg::CornerKind>(p.corner));
    out.points().push_back(w);
  }
  for (const auto& c : set.cylinders) {
    msg::CylinderWp w;
    w.axis_point_m(arr3(c.axis_point));
    w.axis(arr3(c.axis));
    w.radius_m(c.radius_m);
    w.length_m(c.length_m);
    w.rms_m(c.rms_m);
    w.support(static_cast<std::uint32_t>(c.support));
    w.area_m2(c.area_m2);
    w.convex(c.convex);
    out.cylinders().push_back(w);
  }
  out.floor(set.floor);
  out.clear_ahead_m(set.clear_ahead_m);
  out.floor_ahead_m(set.floor_ahead_m);
  out.floor_cell_m(static_cast<float>(set.floor_scan.cell_m));
  out.floor_xy_m().reserve(2 * set.floor_scan.floor_xy.size());
  for (const auto& xy : set.floor_scan.floor_xy) out.floor_xy_m().push_back(xy.x()), out.floor_xy_m().push_back(xy.y());
  for (const auto& e : set.floor_scan.boundary) {
    msg::FloorEdgeWp w;
    w.xy_m({e.xy.x(), e.xy.y()});
    w.range_m(e.range_m);
    w.obstacle(e.obstacle);
    w.jump_before(e.jump_before);
    out.floor_boundary().push_back(w);
  }
  if (set.world_frame) {
    auto& wf = out.world_frame();
    wf.found(true);
    wf.robot_T_world(to_wire(set.world_frame->robot_T_world));
    wf.planes(set.world_frame->planes);
    wf.score(set.world_frame->score);
    wf.uncertainty_m(set.world_frame->uncertainty);
  }
  return out;
}

Expected<wp::WpSet> from_wire(const msg::WpSet& in) {
  wp::WpSet set;
  const std::string status = in.status().to_string();
  if (status == "ok") set.status = wp::Status::Ok;
  else if (status == "empty-frame") set.status = wp::Status::EmptyFrame;
  else if (status == "no-planes") set.status = wp::Status::NoPlanes;
  else if (status == "no-floor") set.status = wp::Status::NoFloor;
  else return bad(fmt::format("status '{}' is not one of ok, empty-frame, no-planes, no-floor", status));
  set.message = in.message().to_string();
  const auto n_planes = static_cast<long>(in.planes().size());
  auto index_ok = [&](long i) { return i >= 0 && i < n_planes; };
  for (std::size_t i = 0; i < in.planes().size(); ++i) {
    const auto& w = in.planes()[i];
    const std::array<double, 14> v{w.normal()[0],     w.normal()[1],      w.normal()[2],      w.offset_m(),       w.rms_m(),
                                   w.centroid_m()[0], w.centroid_m()[1],  w.centroid_m()[2],  w.area_m2(),        w.extent_m()[0],
                                   w.extent_m()[1],   w.extent_axis()[0], w.extent_axis()[1], w.extent_axis()[2]};
    if (!all_finite(v)) return bad(fmt::format("planes[{}] has a NaN or infinite parameter", i));
    wp::Plane p;
    p.normal = vec3(w.normal());
    p.offset_m = w.offset_m();
    p.rms_m = w.rms_m();
    p.support = w.support();
    p.centroid = vec3(w.centroid_m());
    p.area_m2 = w.area_m2();
    p.extent_m = Eigen::Vector2d(w.extent_m()[0], w.extent_m()[1]);
    p.extent_axis = vec3(w.extent_axis());
    set.planes.push_back(p);
  }
  for (std::size_t i = 0; i < in.lines().size(); ++i) {
    const auto& w = in.lines()[i];
    const std::array<double, 7> v{w.point_m()[0], w.point_m()[1], w.point_m()[2], w.direction()[0], w.direction()[1], w.direction()[2], w.uncertainty_m()};
    if (!all_finite(v)) return bad(fmt::format("lines[{}] has a NaN or infinite parameter", i));
    if (!index_ok(w.plane_a()) || !index_ok(w.plane_b())) return bad(fmt::format("lines[{}] names a plane that is not in the set", i));
    wp::Line l;
    l.point = vec3(w.point_m());
    l.direction = vec3(w.direction());
    l.plane_a = w.plane_a();
    l.plane_b = w.plane_b();
    l.uncertainty = w.uncertainty_m();
    set.lines.push_back(l);
  }
  for (std::size_t i = 0; i < in.points().size(); ++i) {
    const auto& w = in.points()[i];
    const std::array<double, 4> v{w.position_m()[0], w.position_m()[1], w.position_m()[2], w.uncertainty_m()};
    if (!all_finite(v)) return bad(fmt::format("points[{}] has a NaN or infinite parameter", i));
    if (!index_ok(w.plane_a()) || !index_ok(w.plane_b()) || !index_ok(w.plane_c()))
      return bad(fmt::format("points[{}] names a plane that is not in the set", i));
    const auto kind = static_cast<int>(w.corner());
    if (kind < 0 || kind > 2) return bad(fmt::format("points[{}].corner {} is not a corner kind", i, kind));
    wp::Point p;
    p.position = vec3(w.position_m());
    p.plane_a = w.plane_a();
    p.plane_b = w.plane_b();
    p.plane_c = w.plane_c();
    p.uncertainty = w.uncertainty_m();
    p.corner = static_cast<geom::CornerKind>(kind);
    set.points.push_back(p);
  }
  for (std::size_t i = 0; i < in.cylinders().size(); ++i) {
    const auto& w = in.cylinders()[i];
    const std::array<double, 10> v{w.axis_point_m()[0], w.axis_point_m()[1], w.axis_point_m()[2], w.axis()[0], w.axis()[1], w.axis()[2],
                                   w.radius_m(),      w.length_m(),      w.rms_m(),         w.area_m2()};
    if (!all_finite(v)) return bad(fmt::format("cylinders[{}] has a NaN or infinite parameter", i));
    wp::Cylinder c;
    c.axis_point = vec3(w.axis_point_m());
    c.axis = vec3(w.axis());
    c.radius_m = w.radius_m();
    c.length_m = w.length_m();
    c.rms_m = w.rms_m();
    c.support = w.support();
    c.area_m2 = w.area_m2();
    c.convex = w.convex();
    set.cylinders.push_back(c);
  }
  if (in.floor() != -1 && !index_ok(in.floor())) return bad(fmt::format("floor {} is not a plane of the set", in.floor()));
  set.floor = in.floor();
  // clear_ahead_m is infinite when nothing is in the way; never NaN or negative.
  if (std::isnan(in.clear_ahead_m()) || in.clear_ahead_m() < 0 || !std::isfinite(in.floor_ahead_m()) || in.floor_ahead_m() < 0)
    return bad(fmt::format("clear_ahead_m {} / floor_ahead_m {}: not distances", in.clear_ahead_m(), in.floor_ahead_m()));
  set.clear_ahead_m = in.clear_ahead_m();
  set.floor_ahead_m = in.floor_ahead_m();
  // The floor scan: finite numbers within the Kinect's reach (20 m is far
  // beyond it), whole cells.
  if (in.floor_xy_m().size() % 2 != 0) return bad(fmt::format("floor_xy_m has {} numbers, not x, y pairs", in.floor_xy_m().size()));
  if (!(in.floor_cell_m() > 0.0f && in.floor_cell_m() <= 1.0f) && !(in.floor_xy_m().empty() && in.floor_boundary().empty()))
    return bad(fmt::format("floor_cell_m {} is not a cell size (0 < cell <= 1 m)", in.floor_cell_m()));
  set.floor_scan.cell_m = in.floor_cell_m() > 0.0f ? in.floor_cell_m() : set.floor_scan.cell_m;
  auto on_floor = [](float x, float y) { return std::isfinite(x) && std::isfinite(y) && std::abs(x) < 20.0f && std::abs(y) < 20.0f; };
  for (std::size_t i = 0; i + 1 < in.floor_xy_m().size(); i += 2) {
    const float x = in.floor_xy_m()[i], y = in.floor_xy_m()[i + 1];
    if (!on_floor(x, y)) return bad(fmt::format("floor_xy_m[{}] = ({}, {}) is not a floor point within 20 m", i / 2, x, y));
    set.floor_scan.floor_xy.emplace_back(x, y);
  }
  for (std::size_t i = 0; i < in.floor_boundary().size(); ++i) {
    const auto& w = in.floor_boundary()[i];
    if (!on_floor(w.xy_m()[0], w.xy_m()[1]) || !std::isfinite(w.range_m()) || w.range_m() < 0)
      return bad(fmt::format("floor_boundary[{}] = ({}, {}), range {}: not a floor edge within 20 m", i, w.xy_m()[0], w.xy_m()[1], w.range_m()));
    wp::FloorScan::Edge e;
    e.xy = Eigen::Vector2f(w.xy_m()[0], w.xy_m()[1]);
    e.range_m = w.range_m();
    e.obstacle = w.obstacle();
    e.jump_before = w.jump_before();
    set.floor_scan.boundary.push_back(e);
  }
  if (in.world_frame().found()) {
    const auto& wf = in.world_frame();
    auto pose = pose_from_wire(wf.robot_T_world(), "world_frame.robot_T_world");
    if (!pose) return pose.error();
    for (const long i : wf.planes())
      if (!index_ok(i)) return bad("world_frame names a plane that is not in the set");
    if (!std::isfinite(wf.score()) || !all_finite(wf.uncertainty_m())) return bad("world_frame has a NaN or infinite score or uncertainty");
    wp::WorldFrame frame;
    frame.robot_T_world = *pose;
    frame.planes = {wf.planes()[0], wf.planes()[1], wf.planes()[2]};
    frame.score = wf.score();
    frame.uncertainty = wf.uncertainty_m();
    set.world_frame = frame;
  }
  return set;
}

msg::QueryError query_error(ErrorCode code) {
  switch (code) {
    case ErrorCode::Parse: return msg::QUERY_SYNTAX;
    case ErrorCode::NotFound: return msg::QUERY_UNKNOWN_NAME;
    default: return msg::QUERY_UNSUPPORTED;
  }
}

msg::WpSet to_wire(const beliefs::Observation& o, double stamp_s) {
  msg::WpSet out = to_wire(o.wps, o.robot_id, o.seq, stamp_s, o.has_odometry, o.odom_T_robot);
  if (!o.rgb.empty()) {  // belief 11: the world frame image and its camera
    out.world_frame_rgb_width(static_cast<std::uint16_t>(o.rgb_width));
    out.world_frame_rgb_height(static_cast<std::uint16_t>(o.rgb_height));
    out.world_frame_rgb(o.rgb);
    out.world_frame_camera_px({o.rgb_fx, o.rgb_fy, o.rgb_cx, o.rgb_cy});
    out.world_frame_robot_T_camera(to_wire(o.robot_T_camera));
  }
  return out;
}

Expected<beliefs::Observation> observation_from_wire(const msg::WpSet& wire) {
  auto set = from_wire(wire);
  if (!set) return set.error();
  beliefs::Observation o;
  o.robot_id = wire.robot().to_string();
  o.seq = wire.seq();
  o.wps = std::move(*set);
  o.has_odometry = wire.has_odometry();
  if (wire.has_odometry()) {
    auto odom = pose_from_wire(wire.odom_T_robot(), "odom_T_robot");
    if (!odom) return odom.error();
    o.odom_T_robot = *odom;
  }
  o.rgb_width = wire.world_frame_rgb_width();
  o.rgb_height = wire.world_frame_rgb_height();
  o.rgb = wire.world_frame_rgb();  // the store checks its size
  if (!o.rgb.empty() && wire.world_frame_camera_px()[0] != 0.0) {  // the camera of belief 11 (§5.5.1)
    const auto& k = wire.world_frame_camera_px();
    o.rgb_fx = k[0];
    o.rgb_fy = k[1];
    o.rgb_cx = k[2];
    o.rgb_cy = k[3];
    auto mount = pose_from_wire(wire.world_frame_robot_T_camera(), "world_frame_robot_T_camera");
    if (!mount) return mount.error();
    o.robot_T_camera = *mount;
  }
  return o;
}

msg::Belief to_wire(const beliefs::Belief& b, const std::string& robot) {
  msg::Belief out;
  out.robot(robot);
  out.id(b.id);
  out.type(static_cast<msg::BeliefType>(b.type));
  out.name(b.name.substr(0, 64));
  // The flat layouts (belief_values.hpp) are the IDL's sequences, bounded as the IDL bounds them.
  const std::vector<double>& value = b.flat_value();
  const std::vector<double>& uncertainty = b.flat_sigma();
  out.value(std::vector<double>(value.begin(), value.begin() + static_cast<long>(std::min<std::size_t>(value.size(), 32))));
  out.uncertainty(std::vector<double>(uncertainty.begin(), uncertainty.begin() + static_cast<long>(std::min<std::size_t>(uncertainty.size(), 9))));
  out.parent(b.parent);
  out.children(std::vector<std::uint32_t>(b.children.begin(), b.children.begin() + static_cast<long>(std::min<std::size_t>(b.children.size(), 32))));
  out.wp(b.wp.substr(0, 1024));
  out.source_robot(b.source_robot.substr(0, 64));
  out.revision(b.revision);
  out.observations(b.observations);
  out.frame(static_cast<msg::BeliefFrame>(b.frame));
  // Provenance (§5.5): a transform that is not 16 numbers is not sent (the store never holds one).
  out.source_id(b.provenance.source_id);
  out.source_revision(b.provenance.source_revision);
  if (b.provenance.transform.size() == 16) out.source_transform(b.provenance.transform);
  out.transform_sigma_m(b.provenance.transform_sigma_m);
  out.transform_sigma_rad(b.provenance.transform_sigma_rad);
  // Within the IDL's 1024 characters, one origin a line: a belief of more
  // keeps the first that fit, so a receiver may miss a shared one there.
  std::string contributors;
  for (const auto& origin : b.contributors) {
    if (contributors.size() + origin.size() + 1 > 1024) break;
    contributors += (contributors.empty() ? "" : "\n") + origin;
  }
  out.contributors(contributors);
  return out;
}

Expected<beliefs::Belief> from_wire(const msg::Belief& in) {
  const auto type = static_cast<int>(in.type());
  if (type < 0 || type >= beliefs::kBeliefTypeCount) return bad(fmt::format("belief {}: type {} is not a belief type", in.id(), type));
  const auto frame = static_cast<int>(in.frame());
  if (frame < 0 || frame > 1) return bad(fmt::format("belief {}: frame {} is neither robot nor world", in.id(), frame));
  if (!all_finite(in.value())) return bad(fmt::format("belief {}: value has a NaN or infinite entry", in.id()));
  const auto& u = in.uncertainty();
  if (in.type() == msg::BELIEF_POSE && u.size() == 9) {
    // The pose belief's 3x3 (x, y, yaw) covariance (Algorithm 9): finite,
    // symmetric, a non-negative diagonal; off-diagonal terms may be negative.
    if (!all_finite(u)) return bad(fmt::format("belief {}: the pose covariance has a NaN or infinite entry", in.id()));
    for (int r = 0; r < 3; ++r) {
      if (u[static_cast<std::size_t>(r * 4)] < 0) return bad(fmt::format("belief {}: the pose covariance has a negative variance", in.id()));
      for (int k = r + 1; k < 3; ++k)
        if (std::abs(u[static_cast<std::size_t>(r * 3 + k)] - u[static_cast<std::size_t>(k * 3 + r)]) > 1e-9)
          return bad(fmt::format("belief {}: the pose covariance is not symmetric", in.id()));
    }
  } else {
    for (const double x : u)
      if (std::isnan(x) || x < 0) return bad(fmt::format("belief {}: uncertainty must be >= 0 or inf", in.id()));
  }
  beliefs::Belief b;
  b.id = in.id();
  b.type = static_cast<beliefs::BeliefType>(type);
  b.name = in.name().to_string();
  b.set_flat_value(in.value());
  b.set_flat_sigma(in.uncertainty());
  b.parent = in.parent();
  b.children = in.children();
  b.wp = in.wp().to_string();
  b.source_robot = in.source_robot().to_string();
  b.revision = in.revision();
  b.observations = in.observations();
  b.frame = static_cast<beliefs::Frame>(frame);
  const auto& t = in.source_transform();
  if (!t.empty() && t.size() != 16)
    return bad(fmt::format("belief {}: source_transform has {} numbers; it is empty or 16 (4x4 row-major)", in.id(), t.size()));
  if (!all_finite(t)) return bad(fmt::format("belief {}: source_transform has a NaN or infinite entry", in.id()));
  if (!std::isfinite(in.transform_sigma_m()) || in.transform_sigma_m() < 0 || !std::isfinite(in.transform_sigma_rad()) ||
      in.transform_sigma_rad() < 0)
    return bad(fmt::format("belief {}: transform_sigma_m / transform_sigma_rad must be finite and >= 0", in.id()));
  b.provenance.source_id = in.source_id();
  b.provenance.source_revision = in.source_revision();
  b.provenance.transform = t;
  b.provenance.transform_sigma_m = in.transform_sigma_m();
  b.provenance.transform_sigma_rad = in.transform_sigma_rad();
  const std::string lines = in.contributors().to_string();
  for (std::size_t at = 0; at < lines.size();) {
    const std::size_t end = std::min(lines.find('\n', at), lines.size());
    const std::string robot = lines.substr(at, end - at);
    at = end + 1;
    const bool printable = !robot.empty() && std::all_of(robot.begin(), robot.end(), [](char ch) { return ch > ' ' && ch != 0x7f; });
    if (!printable) return bad(fmt::format("belief {}: contributor '{}' is not a belief's origin (empty, or a space or control character)", in.id(), robot));
    b.contributors.push_back(robot);
  }
  std::sort(b.contributors.begin(), b.contributors.end());
  b.contributors.erase(std::unique(b.contributors.begin(), b.contributors.end()), b.contributors.end());
  return b;
}

}  // namespace wpca::nodes
