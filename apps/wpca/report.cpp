#include "report.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace wpca::report {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

std::string one_line(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  return text;
}

// ---- the scene: everything drawable, flattened onto the simulator's floor ----

struct Segment {
  Vector2d a, b;
};
struct Axes {
  Vector2d origin, x, y;  // x, y: unit directions
};
struct Track {
  std::vector<Vector2d> points;
  std::vector<Segment> ticks;  // heading marks (estimate only)
};

struct Scene {
  std::vector<Vector2d> outline;                      // the room, closed
  std::vector<std::vector<Vector2d>> obstacle_tops;   // filled footprints (box tops)
  std::vector<std::vector<Vector2d>> obstacle_sides;  // vertical faces, walls and panels: segments on the floor
  std::vector<std::pair<Vector2d, double>> cylinders;  // centre, radius_m
  std::vector<Axes> room_corners;
  Track truth, estimated;
  std::vector<Segment> walls;  // vertical PLANE beliefs
  std::vector<Vector2d> corner_beliefs, point_beliefs;
  std::optional<Axes> world_frame;
  std::vector<std::pair<Vector2d, Ellipse>> ellipses;  // centre, 2-sigma ellipse (simulator frame), scaled
  double ellipse_scale = 1.0;
};

bool finite(const Vector2d& p) { return p.allFinite(); }

Vector2d floor_of(const Vector3d& p) { return p.head<2>(); }

// Heading marks every kTickSpacing_m of travel: readable at any sampling rate.
constexpr double kTickSpacing_m = 0.25;
constexpr double kTickLength_m = 0.15;

Track track_of(const std::vector<Stamped>& poses, const Eigen::Isometry3d& sim_T_frame, bool with_ticks) {
  Track t;
  std::optional<Vector2d> last_tick;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Isometry3d sim_T_robot = sim_T_frame * poses[i].pose;
    const Vector2d at = floor_of(sim_T_robot.translation());
    if (!finite(at)) continue;
    t.points.push_back(at);
    if (!with_ticks) continue;
    if (last_tick && (at - *last_tick).norm() < kTickSpacing_m && i + 1 != poses.size()) continue;
    // Robot frame: y forward (wpca/robot/frame.hpp).
    const Vector2d forward = floor_of(sim_T_robot.linear() * Vector3d::UnitY());
    if (!finite(forward) || forward.norm() < 1e-6) continue;
    t.ticks.push_back({at, at + kTickLength_m * forward.normalized()});
    last_tick = at;
  }
  return t;
}

bool is_room_surface(const std::string& name) {
  return name.find(".floor") != std::string::npos || name.find(".wall") != std::string::npos || name.find(".ceiling") != std::string::npos;
}

void add_world(const robot::sim::World& world, Scene& s) {
  s.outline = world.outline();
  for (const auto& p : world.polygons()) {
    if (is_room_surface(p.name)) continue;  // the outline draws those
    std::vector<Vector2d> foot;
    for (const auto& v : p.vertices) foot.push_back(floor_of(v));
    const bool horizontal = std::abs(p.normal.z()) > 0.9;
    (horizontal ? s.obstacle_tops : s.obstacle_sides).push_back(std::move(foot));
  }
  for (const auto& c : world.cylinders()) s.cylinders.emplace_back(c.center, c.radius_m);
  for (const auto& c : world.room_corners()) s.room_corners.push_back({floor_of(c.position), floor_of(c.x_axis), floor_of(c.y_axis)});
}

void add_beliefs(const BirdsEye& in, Scene& s) {
  const Eigen::Isometry3d& sim_T_world = in.sim_T_world;
  for (const auto& b : in.beliefs) {
    // Robot-frame beliefs move with the robot: meaningless on a fixed map once the world frame is known.
    if (in.world_frame_known && b.frame != beliefs::Frame::World) continue;
    if (b.type == beliefs::BeliefType::Plane) {
      const beliefs::PlaneValue plane = b.as<beliefs::PlaneValue>();
      const Vector3d n = plane.normal;
      if (!(std::abs(n.z()) < 0.3) || n.head<2>().norm() < 1e-6) continue;  // the floor, a table top, or NaN
      const Vector3d along = Vector3d(-n.y(), n.x(), 0.0).normalized();   // horizontal, in the plane
      const Vector3d centroid = plane.centroid;
      const double half_m = std::sqrt(std::max(plane.area_m2, 0.0)) / 2;
      const Vector2d a = floor_of(sim_T_world * (centroid - half_m * along)), e = floor_of(sim_T_world * (centroid + half_m * along));
      if (finite(a) && finite(e)) s.walls.push_back({a, e});
    } else if (b.type == beliefs::BeliefType::Corner || b.type == beliefs::BeliefType::Point) {
      const Vector3d at = b.type == beliefs::BeliefType::Corner ? b.as<beliefs::CornerValue>().position : b.as<beliefs::PointValue>().position;
      const Vector2d p = floor_of(sim_T_world * at);
      if (finite(p)) (b.type == beliefs::BeliefType::Corner ? s.corner_beliefs : s.point_beliefs).push_back(p);
    }
  }
}

Scene scene_of(const BirdsEye& in) {
  Scene s;
  if (in.world) add_world(*in.world, s);
  add_beliefs(in, s);
  s.truth = track_of(in.truth, Eigen::Isometry3d::Identity(), false);
  s.estimated = track_of(in.estimated, in.sim_T_world, true);
  // The ellipses through sim_T_world's rotation about z: C_sim = R C R^T.
  const Eigen::Matrix2d r = in.sim_T_world.linear().topLeftCorner<2, 2>();
  for (const auto& c : in.covariances) {
    const Vector2d at = floor_of(in.sim_T_world * Vector3d(c.xy_m.x(), c.xy_m.y(), 0.0));
    if (auto e = sigma_ellipse(r * c.covariance * r.transpose()); e && finite(at) && in.ellipse_scale > 0 && std::isfinite(in.ellipse_scale)) {
      e->major_m *= in.ellipse_scale;
      e->minor_m *= in.ellipse_scale;
      s.ellipses.emplace_back(at, *e);
    }
  }
  s.ellipse_scale = in.ellipse_scale;
  if (in.world_frame_known) {
    const Vector2d o = floor_of(in.sim_T_world.translation());
    const Vector2d x = floor_of(in.sim_T_world.linear() * Vector3d::UnitX()), y = floor_of(in.sim_T_world.linear() * Vector3d::UnitY());
    if (finite(o) && finite(x) && finite(y) && x.norm() > 1e-6 && y.norm() > 1e-6) s.world_frame = Axes{o, x.normalized(), y.normalized()};
  }
  return s;
}

Eigen::AlignedBox2d bounds_of(const Scene& s) {
  Eigen::AlignedBox2d box;
  const auto add = [&](const Vector2d& p) {
    if (finite(p)) box.extend(p);
  };
  for (const auto& p : s.outline) add(p);
  for (const auto& poly : s.obstacle_tops)
    for (const auto& p : poly) add(p);
  for (const auto& poly : s.obstacle_sides)
    for (const auto& p : poly) add(p);
  for (const auto& [c, r] : s.cylinders) {
    add(c - Vector2d(r, r));
    add(c + Vector2d(r, r));
  }
  for (const auto* track : {&s.truth, &s.estimated}) {
    for (const auto& p : track->points) add(p);
    for (const auto& t : track->ticks) add(t.b);
  }
  for (const auto& w : s.walls) {
    add(w.a);
    add(w.b);
  }
  for (const auto& p : s.corner_beliefs) add(p);
  for (const auto& p : s.point_beliefs) add(p);
  if (s.world_frame) add(s.world_frame->origin);
  return box;
}

// ---- pixels ----

constexpr double kPxPerM = 100;
constexpr double kMaxMapPx = 4000;  // a 40 m map at 100 px/m; larger ones are scaled down
constexpr double kContentMargin_m = 0.3;
constexpr double kMinExtent_m = 1.0;
constexpr int kLeftPx = 40, kTopPx = 36, kBottomPx = 30, kLegendPx = 220;
constexpr int kShift = 4;  // sub-pixel bits for OpenCV's drawing

// BGR.
const cv::Scalar kBackground(255, 255, 255), kGrid(232, 232, 232), kGridText(150, 150, 150), kMap(120, 120, 120), kObstacleFill(215, 215, 215),
    kTruth(0, 170, 0), kEstimate(210, 90, 20), kWall(0, 0, 220), kCornerBelief(0, 140, 255), kPointBelief(200, 0, 200), kAxisX(0, 0, 255),
    kAxisY(0, 190, 0), kRoomCorner(0, 0, 0), kText(30, 30, 30), kEllipse(160, 40, 120);

struct Painter {
  cv::Mat image;
  Layout layout;

  cv::Point at(const Vector2d& sim_xy_m) const {
    const Vector2d px = layout.pixel_of(sim_xy_m) * (1 << kShift);
    return {static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y()))};
  }
  void line(const Vector2d& a, const Vector2d& b, const cv::Scalar& colour, int thickness = 1) {
    cv::line(image, at(a), at(b), colour, thickness, cv::LINE_AA, kShift);
  }
  void polyline(const std::vector<Vector2d>& points, bool closed, const cv::Scalar& colour, int thickness = 1) {
    if (points.size() < 2) return;
    std::vector<cv::Point> px;
    for (const auto& p : points) px.push_back(at(p));
    cv::polylines(image, px, closed, colour, thickness, cv::LINE_AA, kShift);
  }
  void fill(const std::vector<Vector2d>& points, const cv::Scalar& colour) {
    if (points.size() < 3) return;
    std::vector<cv::Point> px;
    for (const auto& p : points) px.push_back(at(p));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{px}, colour, cv::LINE_AA, kShift);
  }
  void circle(const Vector2d& c, double radius_px, const cv::Scalar& colour, int thickness) {
    cv::circle(image, at(c), static_cast<int>(std::lround(radius_px * (1 << kShift))), colour, thickness, cv::LINE_AA, kShift);
  }
  void cross(const Vector2d& c, double half_px, const cv::Scalar& colour) {
    const double h = half_px / layout.px_per_m;
    line(c + Vector2d(-h, -h), c + Vector2d(h, h), colour, 2);
    line(c + Vector2d(-h, h), c + Vector2d(h, -h), colour, 2);
  }
  void text(const std::string& s, cv::Point origin, double scale, const cv::Scalar& colour) {
    cv::putText(image, s, origin, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
  }
};

// A 1 m grid; 10, 100 m... when a huge map is scaled down so far that lines would touch.
double grid_step_m(const Layout& l) { return l.px_per_m >= 10 ? 1.0 : std::pow(10.0, std::ceil(std::log10(10.0 / l.px_per_m))); }

void draw_grid(Painter& p) {
  const auto& b = p.layout.bounds_m;
  const double step_m = grid_step_m(p.layout);
  // Label every line, or every few when they are close.
  const long label_every = std::max(1L, static_cast<long>(std::ceil(30.0 / (p.layout.px_per_m * step_m)))) * static_cast<long>(step_m);
  for (double x = std::ceil(b.min().x() / step_m) * step_m; x <= b.max().x(); x += step_m) {
    p.line({x, b.min().y()}, {x, b.max().y()}, kGrid);
    const long k = std::lround(x);
    if (k % label_every == 0) {
      const Vector2d px = p.layout.pixel_of({x, b.min().y()});
      p.text(fmt::format("{}", k), {static_cast<int>(px.x()) - 4, static_cast<int>(px.y()) + 16}, 0.4, kGridText);
    }
  }
  for (double y = std::ceil(b.min().y() / step_m) * step_m; y <= b.max().y(); y += step_m) {
    p.line({b.min().x(), y}, {b.max().x(), y}, kGrid);
    const long k = std::lround(y);
    if (k % label_every == 0) {
      const Vector2d px = p.layout.pixel_of({b.min().x(), y});
      p.text(fmt::format("{}", k), {std::max(2, static_cast<int>(px.x()) - 30), static_cast<int>(px.y()) + 4}, 0.4, kGridText);
    }
  }
}

void draw_legend(Painter& p, const Scene& s) {
  struct Entry {
    const char* label;
    cv::Scalar colour;
    enum { Line, Dot, Cross } mark;
  };
  std::vector<Entry> entries;
  if (!s.outline.empty()) entries.push_back({"true map", kMap, Entry::Line});
  if (!s.room_corners.empty()) entries.push_back({"room corners (true)", kRoomCorner, Entry::Cross});
  if (!s.truth.points.empty()) entries.push_back({"true trajectory", kTruth, Entry::Line});
  if (!s.estimated.points.empty()) entries.push_back({"estimated trajectory", kEstimate, Entry::Line});
  const std::string ellipse_label = s.ellipse_scale == 1.0 ? std::string("2-sigma ellipses") : fmt::format("2-sigma ellipses x{:g}", s.ellipse_scale);
  if (!s.ellipses.empty()) entries.push_back({ellipse_label.c_str(), kEllipse, Entry::Line});
  if (!s.walls.empty()) entries.push_back({"estimated walls", kWall, Entry::Line});
  if (!s.corner_beliefs.empty()) entries.push_back({"corner beliefs", kCornerBelief, Entry::Dot});
  if (!s.point_beliefs.empty()) entries.push_back({"point beliefs", kPointBelief, Entry::Dot});
  if (s.world_frame) {
    entries.push_back({"world frame x", kAxisX, Entry::Line});
    entries.push_back({"world frame y", kAxisY, Entry::Line});
  }
  const int x0 = p.image.cols - kLegendPx + 12;
  int y = kTopPx + 10;
  for (const auto& e : entries) {
    const cv::Point mid(x0 + 12, y);
    switch (e.mark) {
      case Entry::Line: cv::line(p.image, {x0, y}, {x0 + 24, y}, e.colour, 2, cv::LINE_AA); break;
      case Entry::Dot: cv::circle(p.image, mid, 4, e.colour, cv::FILLED, cv::LINE_AA); break;
      case Entry::Cross:
        cv::line(p.image, mid + cv::Point(-5, -5), mid + cv::Point(5, 5), e.colour, 2, cv::LINE_AA);
        cv::line(p.image, mid + cv::Point(-5, 5), mid + cv::Point(5, -5), e.colour, 2, cv::LINE_AA);
        break;
    }
    p.text(e.label, {x0 + 32, y + 5}, 0.45, kText);
    y += 22;
  }
  p.text(fmt::format("grid: {} m", grid_step_m(p.layout)), {x0, y + 5}, 0.45, kGridText);
}

void draw_scene(Painter& p, const Scene& s, const std::string& title) {
  draw_grid(p);
  // The true map under everything estimated.
  for (const auto& top : s.obstacle_tops) p.fill(top, kObstacleFill);
  for (const auto& top : s.obstacle_tops) p.polyline(top, true, kMap);
  for (const auto& side : s.obstacle_sides) p.polyline(side, true, kMap);
  for (const auto& [c, r] : s.cylinders) {
    p.circle(c, r * p.layout.px_per_m, kObstacleFill, cv::FILLED);
    p.circle(c, r * p.layout.px_per_m, kMap, 1);
  }
  p.polyline(s.outline, true, kMap, 2);
  for (const auto& c : s.room_corners) p.cross(c.origin, 6, kRoomCorner);
  p.polyline(s.truth.points, false, kTruth, 2);
  p.polyline(s.estimated.points, false, kEstimate, 2);
  for (const auto& t : s.estimated.ticks) p.line(t.a, t.b, kEstimate, 1);
  for (const auto& [c, e] : s.ellipses) {
    // At least a pixel across: a few millimetres still show where they are.
    const double a_px = std::max(e.major_m * p.layout.px_per_m, 1.0), b_px = std::max(e.minor_m * p.layout.px_per_m, 1.0);
    const cv::Size axes(static_cast<int>(std::lround(a_px * (1 << kShift))), static_cast<int>(std::lround(b_px * (1 << kShift))));
    // The image's y points down: an angle from +x counter-clockwise on the floor is clockwise on screen.
    cv::ellipse(p.image, p.at(c), axes, -e.angle_rad * 180 / M_PI, 0, 360, kEllipse, 2, cv::LINE_AA, kShift);
  }
  for (const auto& w : s.walls) p.line(w.a, w.b, kWall, 3);
  for (const auto& c : s.corner_beliefs) p.circle(c, 5, kCornerBelief, cv::FILLED);
  for (const auto& q : s.point_beliefs) p.circle(q, 3, kPointBelief, cv::FILLED);
  if (s.world_frame) {
    const Axes& f = *s.world_frame;
    p.line(f.origin, f.origin + 0.5 * f.x, kAxisX, 3);
    p.line(f.origin, f.origin + 0.5 * f.y, kAxisY, 3);
    p.circle(f.origin, 3, kText, cv::FILLED);
  }
  if (!title.empty()) p.text(one_line(title), {10, 24}, 0.6, kText);
  draw_legend(p, s);
}

Expected<Layout> layout_of(const Scene& s) {
  Eigen::AlignedBox2d box = bounds_of(s);
  if (box.isEmpty()) return Error{ErrorCode::Invalid, "nothing to draw (no world, no drawable beliefs, no trajectory)"};
  // A lone point or a straight line still gets a readable square around it.
  const Vector2d centre = box.center();
  const Vector2d half = (box.sizes() / 2).cwiseMax(kMinExtent_m / 2) + Vector2d::Constant(kContentMargin_m);
  box = Eigen::AlignedBox2d(centre - half, centre + half);
  Layout l;
  l.px_per_m = std::min(kPxPerM, kMaxMapPx / box.sizes().maxCoeff());
  l.bounds_m = box;
  l.left_px = kLeftPx;
  l.top_px = kTopPx;
  const int map_w = static_cast<int>(std::ceil(box.sizes().x() * l.px_per_m)), map_h = static_cast<int>(std::ceil(box.sizes().y() * l.px_per_m));
  l.width_px = kLeftPx + map_w + kLegendPx;
  l.height_px = std::max(kTopPx + map_h + kBottomPx, kTopPx + 260);  // room for the legend
  return l;
}

}  // namespace

TrueWorldFrame true_world_frame(const robot::sim::World& world, const Eigen::Isometry3d& sim_T_world) {
  TrueWorldFrame f;
  f.sim_T_true = sim_T_world;
  f.source = "sim_T_world (no true room corner within 0.5 m and 45 deg of the adopted one)";
  const Vector3d o = sim_T_world.translation();
  const auto corners = world.room_corners();
  const robot::sim::RoomCorner* nearest = nullptr;
  for (const auto& k : corners)
    if (!nearest || (k.position - o).head<2>().norm() < (nearest->position - o).head<2>().norm()) nearest = &k;
  if (!nearest) return f;
  Eigen::Matrix3d r;
  r.col(0) = nearest->x_axis;
  r.col(1) = nearest->y_axis;
  r.col(2) = Vector3d::UnitZ();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = svd.matrixU() * svd.matrixV().transpose();  // = R (RᵀR)^-1/2 (Eq. 3.2)
  t.translation() = nearest->position;
  const double offset = (t.translation() - o).norm();
  const double angle = std::abs(Eigen::AngleAxisd(t.linear().transpose() * sim_T_world.linear()).angle()) * 180 / M_PI;
  if (!(offset <= 0.5) || !(angle <= 45)) return f;
  f.sim_T_true = t;
  f.at_true_corner = true;
  f.source = fmt::format("the true room corner ({:.2f}, {:.2f}) nearest the adopted origin", nearest->position.x(), nearest->position.y());
  f.offset_m = offset;
  f.angle_deg = angle;
  return f;
}

std::optional<Ellipse> sigma_ellipse(const Eigen::Matrix2d& covariance, double sigmas) {
  const Eigen::Matrix2d& c = covariance;
  if (!c.allFinite() || std::abs(c(0, 1) - c(1, 0)) > 1e-9 * std::max(1.0, c.cwiseAbs().maxCoeff()) || !(sigmas > 0)) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(c);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector2d l = eig.eigenvalues();  // ascending
  if (l(0) < -1e-12) return std::nullopt;
  Ellipse e;
  e.major_m = sigmas * std::sqrt(std::max(l(1), 0.0));
  e.minor_m = sigmas * std::sqrt(std::max(l(0), 0.0));
  const Eigen::Vector2d v = eig.eigenvectors().col(1);
  e.angle_rad = std::atan2(v.y(), v.x());
  if (e.angle_rad > M_PI / 2) e.angle_rad -= M_PI;  // an axis, not a direction: (-90°, 90°]
  if (e.angle_rad <= -M_PI / 2) e.angle_rad += M_PI;
  return e;
}

std::string tum_trajectory(const std::vector<Stamped>& poses, const std::string& comment) {
  std::string out = comment.empty() ? "#\n" : fmt::format("# {}\n", one_line(comment));
  for (const auto& s : poses) {
    Eigen::Quaterniond q(s.pose.linear());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two equal quaternions, for stable text
    const Vector3d t = s.pose.translation();
    out += fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", s.t_s, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  return out;
}

Vector2d Layout::pixel_of(const Vector2d& sim_xy_m) const {
  return {left_px + (sim_xy_m.x() - bounds_m.min().x()) * px_per_m, top_px + (bounds_m.max().y() - sim_xy_m.y()) * px_per_m};
}

Expected<Layout> birds_eye_layout(const BirdsEye& input) { return layout_of(scene_of(input)); }

Expected<std::monostate> draw_birds_eye(const BirdsEye& input, const std::string& png_path) {
  const Scene scene = scene_of(input);
  auto layout = layout_of(scene);
  if (!layout) return Error{layout.error().code, fmt::format("{}: {}", png_path, layout.error().message)};
  Painter painter{cv::Mat(layout->height_px, layout->width_px, CV_8UC3, kBackground), *layout};
  draw_scene(painter, scene, input.title);
  // Encoded here and written by us: any path works (imwrite wants a known
  // extension) and the error says why.
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", painter.image, png)) return Error{ErrorCode::Internal, fmt::format("{}: the PNG could not be encoded", png_path)};
  std::ofstream file(png_path, std::ios::binary | std::ios::trunc);
  if (file) file.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  file.close();  // flushes: a full disk shows here
  if (!file) return Error{ErrorCode::Io, fmt::format("cannot write {}: {}", png_path, std::strerror(errno))};
  return std::monostate{};
}

}  // namespace wpca::report
