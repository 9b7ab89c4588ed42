#include "percept_json.hpp"

#include <cmath>

namespace wpca::app {

namespace {
using nlohmann::json;

// nlohmann writes NaN and infinity as null when dumping but keeps them as
// numbers in the value (a round trip then differs): null them here.
json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json vec(const Eigen::Vector3d& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); }

// The three frames an element is written in: camera (OpenCV), robot, world.
struct Frames {
  Eigen::Isometry3d camera_T_robot;
  std::optional<Eigen::Isometry3d> world_T_robot;
};

json plane_in(const wp::Plane& p, const Eigen::Isometry3d& a_T_robot) {
  const geom::Plane q = p.transformed(a_T_robot);  // n' = R n, d' = d + n'·t
  return {{"normal", vec(q.normal)}, {"offset_m", num(q.offset_m)}, {"centroid_m", vec(a_T_robot * p.centroid)}};
}

json cylinder_in(const wp::Cylinder& c, const Eigen::Isometry3d& a_T_robot) {
  return {{"axis", vec(a_T_robot.linear() * c.axis)}, {"axis_point_m", vec(a_T_robot * c.axis_point)}};
}

json line_in(const wp::Line& l, const Eigen::Isometry3d& a_T_robot) {
  return {{"point_m", vec(a_T_robot * l.point)},
          {"direction", vec(a_T_robot.linear() * l.direction)},
          {"start_m", l.bounded ? vec(a_T_robot * l.start()) : json(nullptr)},
          {"end_m", l.bounded ? vec(a_T_robot * l.end()) : json(nullptr)}};
}

json point_in(const wp::Point& p, const Eigen::Isometry3d& a_T_robot) { return {{"position_m", vec(a_T_robot * p.position)}}; }

// {"camera": f(camera_T_robot), "robot": f(identity), "world": f(world_T_robot) when known}.
template <class F>
void add_frames(json& out, const Frames& frames, F&& in) {
  out["camera"] = in(frames.camera_T_robot);
  out["robot"] = in(Eigen::Isometry3d::Identity());
  if (frames.world_T_robot) out["world"] = in(*frames.world_T_robot);
}
}  // namespace

const char* status_key(wp::Status s) {
  switch (s) {
    case wp::Status::Ok: return "ok";
    case wp::Status::EmptyFrame: return "empty_frame";
    case wp::Status::NoPlanes: return "no_planes";
    case wp::Status::NoFloor: return "no_floor";
  }
  return "?";
}

json percept_json(std::size_t index, const robot::DepthFrame& frame, const wp::WpSet& set,
                  const std::vector<perception::PlaneLabel>& labels, const perception::Gravity& gravity) {
  Frames frames{frame.robot_T_camera.inverse(), std::nullopt};
  if (frame.has_true_pose) frames.world_T_robot = frame.world_T_robot;
  json out;
  out["frame"] = index;
  out["timestamp_s"] = num(frame.timestamp_s);
  out["status"] = status_key(set.status);
  out["message"] = set.message;
  out["valid_pixels"] = frame.depth_m.size() == frame.pixels() ? frame.valid_pixels() : 0;
  out["gravity"] = {{"source", perception::gravity_source_name(gravity.source)},
                    {"down_robot", vec(gravity.down_robot)},
                    {"floor_height_known", gravity.floor_height_known},
                    {"description", gravity.describe()}};
  out["floor"] = set.floor >= 0 ? json(set.floor) : json(nullptr);

  json planes = json::array();
  for (std::size_t i = 0; i < set.planes.size(); ++i) {
    const auto& p = set.planes[i];
    json j;
    j["label"] = i < labels.size() ? json(perception::surface_label_name(labels[i].label)) : json(nullptr);
    j["orientation"] = i < labels.size() ? json(perception::orientation_name(labels[i].orientation)) : json(nullptr);
    j["support"] = p.support;
    j["area_m2"] = num(p.area_m2);
    j["rms_m"] = num(p.rms_m);
    j["extent_m"] = json::array({num(p.extent_m.x()), num(p.extent_m.y())});
    add_frames(j, frames, [&](const Eigen::Isometry3d& t) { return plane_in(p, t); });
    planes.push_back(std::move(j));
  }
  out["planes"] = std::move(planes);

  json cylinders = json::array();
  for (const auto& c : set.cylinders) {
    json j = {{"radius_m", num(c.radius_m)}, {"length_m", num(c.length_m)}, {"rms_m", num(c.rms_m)},
           {"support", c.support},       {"area_m2", num(c.area_m2)},    {"convex", c.convex}};
    add_frames(j, frames, [&](const Eigen::Isometry3d& t) { return cylinder_in(c, t); });
    cylinders.push_back(std::move(j));
  }
  out["cylinders"] = std::move(cylinders);

  json lines = json::array();
  for (const auto& l : set.lines) {
    json j = {{"bounded", l.bounded}, {"length_m", l.bounded ? num(l.t_max - l.t_min) : json(nullptr)},
           {"planes", json::array({l.plane_a, l.plane_b})}, {"uncertainty_m", num(l.uncertainty)}};
    add_frames(j, frames, [&](const Eigen::Isometry3d& t) { return line_in(l, t); });
    lines.push_back(std::move(j));
  }
  out["lines"] = std::move(lines);

  json points = json::array();
  for (const auto& p : set.points) {
    json j = {{"corner", wp::corner_kind_name(p.corner)},
           {"planes", json::array({p.plane_a, p.plane_b, p.plane_c})},
           {"uncertainty_m", num(p.uncertainty)}};
    add_frames(j, frames, [&](const Eigen::Isometry3d& t) { return point_in(p, t); });
    points.push_back(std::move(j));
  }
  out["points"] = std::move(points);

  if (set.world_frame) {
    const Eigen::Matrix4d m = set.world_frame->robot_T_world.matrix();
    json rows = json::array();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) rows.push_back(num(m(r, c)));
    const auto& wp = set.world_frame->planes;
    out["world_frame"] = {{"robot_T_world", std::move(rows)}, {"score", num(set.world_frame->score)}, {"planes", json::array({wp[0], wp[1], wp[2]})}};
  } else {
    out["world_frame"] = nullptr;
  }
  // Candidates (two upright orthogonal walls and the floor) turned down, and why.
  json rejected = json::array();
  for (const auto& r : set.rejected_corners)
    rejected.push_back({{"planes", json::array({r.plane_a, r.plane_b, set.floor})},
                        {"robot_position_m", json::array({num(r.position.x()), num(r.position.y()), num(r.position.z())})},
                        {"reason", r.reason}});
  out["rejected_corners"] = std::move(rejected);
  out["clear_ahead_m"] = num(set.clear_ahead_m);  // infinite (nothing ahead) -> null
  out["floor_ahead_m"] = num(set.floor_ahead_m);
  return out;
}

}  // namespace wpca::app
