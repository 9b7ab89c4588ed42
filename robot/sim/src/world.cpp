#include "wpca/robot/sim/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numeric>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/schema.hpp"
#include "wpca/wplang/sema.hpp"

#include "ray_cast.hpp"

namespace wpca::robot::sim {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using detail::inside_2d;

// Coordinates and sizes beyond this are not a room (and would overflow the
// ray caster's arithmetic): 10 km.
constexpr double kMaxExtent_m = 1e4;

// The first problem found in the world's values. The checker enforces types
// and required properties; the values themselves (finite, positive, in range)
// are checked here, so that unchecked programs (from_program is public) and
// numbers such as 1e999 (inf) give an error, not NaN geometry.
struct Problems {
  std::optional<Error> first;
  void add(const lang::Component& c, const std::string& field, const lang::Value& got, const std::string& must) {
    if (first) return;
    std::string text = lang::print(got);
    if (text.size() > 60) text = text.substr(0, 60) + "...";
    first = Error{ErrorCode::Invalid, fmt::format("{} '{}': {} must be {}, got {}", c.kind, c.name, field, must, text), lang::to_location(got.range)};
  }
  void add(const Error& e) {
    if (!first) first = e;
  }
};

// Every property is read through the schema (wpca/wplang/schema.hpp): its
// documented default when it has one, else an error; never a local fallback.
// On an error the value is `neutral` (the world is rejected anyway).
template <typename T>
T or_record(Expected<T> got, T neutral, Problems& bad) {
  if (got) return *got;
  bad.add(got.error());
  return neutral;
}

std::vector<Vector3d> points_of(const lang::Component& c, const char* key, const lang::Value& list, Problems& bad) {
  std::vector<Vector3d> out;
  const lang::Unit outer = lang::collective_unit(list);
  for (const auto& p : list.items) {
    if (p.kind != lang::Value::Kind::Tuple) continue;
    const lang::Unit unit = lang::collective_unit(p) != lang::Unit::None ? lang::collective_unit(p) : outer;
    Vector3d v = Vector3d::Zero();
    for (std::size_t i = 0; i < p.items.size() && i < 3; ++i) {
      const double x = lang::number_si(p.items[i], unit).value_or(0);
      if (!(std::abs(x) <= kMaxExtent_m)) bad.add(c, key, p.items[i], "a finite coordinate within 10 km");
      v[static_cast<Eigen::Index>(i)] = std::isfinite(x) ? x : 0.0;
    }
    out.push_back(v);
  }
  return out;
}

Vector3d point_of(const lang::Component& c, const char* key, const lang::Value& tuple, Problems& bad) {
  lang::Value list;
  list.kind = lang::Value::Kind::List;
  list.items.push_back(tuple);
  const auto pts = points_of(c, key, list, bad);
  return pts.empty() ? Vector3d::Zero() : pts.front();
}

enum class Sign { Any, Positive };

// A length or angle (SI) from the schema, checked finite (and positive).
double measure_of(const lang::PropertyReader& r, const char* key, Expected<double> got, Problems& bad, Sign sign = Sign::Any) {
  const double x = or_record(std::move(got), 0.0, bad);
  if (!(std::abs(x) <= kMaxExtent_m) || (sign == Sign::Positive && !(x > 0))) {
    const lang::Property* p = r.component().find(key);
    if (p) bad.add(r.component(), key, p->value, sign == Sign::Positive ? "a positive finite number (within 10 km)" : "a finite number (within 10 km)");
    return 0.0;
  }
  return x;
}
double length_of(const lang::PropertyReader& r, const char* key, Problems& bad, Sign sign = Sign::Any) {
  return measure_of(r, key, r.length(key), bad, sign);
}
double angle_of(const lang::PropertyReader& r, const char* key, Problems& bad) { return measure_of(r, key, r.angle(key), bad); }

// A required value (points, lists); an empty value when it is missing (and recorded).
const lang::Value& required(const lang::PropertyReader& r, const char* key, Problems& bad) {
  static const lang::Value none;
  const lang::Value* v = or_record<const lang::Value*>(r.required(key), nullptr, bad);
  return v ? *v : none;
}

Eigen::Vector3f colour_of(const lang::Component& c, const char* key, const lang::Value& v, Eigen::Vector3f fallback, Problems& bad) {
  Eigen::Vector3f out = fallback;
  for (std::size_t i = 0; i < 3 && i < v.items.size(); ++i) {
    const double x = v.items[i].number;
    if (!(x >= 0.0 && x <= 1.0)) bad.add(c, key, v.items[i], "a colour component in [0, 1]");
    out[static_cast<Eigen::Index>(i)] = static_cast<float>(std::clamp(std::isfinite(x) ? x : 0.0, 0.0, 1.0));
  }
  return out;
}

Eigen::Vector3f checked_colour(const lang::Component& c, const char* key, const std::array<double, 3>& rgb, const lang::Value* written, Problems& bad) {
  Eigen::Vector3f out;
  for (std::size_t i = 0; i < 3; ++i) {
    const double x = rgb[i];
    if (!(x >= 0.0 && x <= 1.0) && written) bad.add(c, key, written->items[i], "a colour component in [0, 1]");
    out[static_cast<Eigen::Index>(i)] = static_cast<float>(std::clamp(std::isfinite(x) ? x : 0.0, 0.0, 1.0));
  }
  return out;
}

// A colour property: as written, or the schema's default.
Eigen::Vector3f colour_property(const lang::PropertyReader& r, const char* key, Problems& bad) {
  const auto rgb = or_record(r.colour(key), std::array<double, 3>{}, bad);
  const lang::Property* p = r.component().find(key);
  return checked_colour(r.component(), key, rgb, p ? &p->value : nullptr, bad);
}

Texture texture_named(const std::string& t) {
  return t == "checker" ? Texture::Checker : t == "stripes" ? Texture::Stripes : t == "bricks" ? Texture::Bricks : Texture::Plain;
}

// Surface: the index-th of `colours`/`textures` (rooms, one per wall) when
// given, else `colour`/`texture` (or their schema defaults).
Material material_of(const lang::PropertyReader& r, Problems& bad, std::size_t index = 0) {
  const lang::Component& c = r.component();
  Material m;
  const lang::Value* colours = r.declares("colours") ? or_record<const lang::Value*>(r.find("colours"), nullptr, bad) : nullptr;
  if (colours && !colours->items.empty())
    m.colour = colour_of(c, "colours", colours->items[index % colours->items.size()], m.colour, bad);
  else
    m.colour = colour_property(r, "colour", bad);
  const lang::Value* textures = r.declares("textures") ? or_record<const lang::Value*>(r.find("textures"), nullptr, bad) : nullptr;
  if (textures && !textures->items.empty())
    m.texture = texture_named(textures->items[index % textures->items.size()].text);
  else
    m.texture = texture_named(or_record(r.text("texture"), std::string(), bad));
  return m;
}

Polygon make_polygon(std::string name, std::vector<Vector3d> vertices, const Material& material) {
  Polygon p;
  p.name = std::move(name);
  p.vertices = std::move(vertices);
  p.material = material;
  // Newell's method: robust for any planar polygon.
  Vector3d n = Vector3d::Zero();
  for (std::size_t i = 0; i < p.vertices.size(); ++i) {
    const Vector3d& a = p.vertices[i];
    const Vector3d& b = p.vertices[(i + 1) % p.vertices.size()];
    n += Vector3d((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()), (a.x() - b.x()) * (a.y() + b.y()));
  }
  p.normal = n.norm() > 0 ? n.normalized() : Vector3d::UnitZ();
  p.offset_m = p.normal.dot(p.vertices.front());
  p.u_axis = (std::abs(p.normal.z()) > 0.9 ? Vector3d::UnitX() : Vector3d::UnitZ().cross(p.normal)).normalized();
  p.v_axis = p.normal.cross(p.u_axis).normalized();
  for (const auto& v : p.vertices) p.local.emplace_back((v - p.vertices[0]).dot(p.u_axis), (v - p.vertices[0]).dot(p.v_axis));
  return p;
}

double signed_area(const std::vector<Vector2d>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vector2d& p = poly[i];
    const Vector2d& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

double segment_distance(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

}  // namespace

Expected<World> World::load(const std::string& path, const std::string& name) {
  auto program = lang::load_program(path);
  if (!program) return program.error();
  auto world = from_program(*program, name);
  if (!world) {
    // The program's text is gone (load_program): name the file and the line, not a caret.
    const auto& at = world.error().where;
    if (at && at->line > 0) return Error{world.error().code, fmt::format("{}:{}:{}: {}", path, at->line, at->column, world.error().message)};
    return Error{world.error().code, fmt::format("{}: {}", path, world.error().message)};
  }
  return world;
}

Expected<World> World::from_program(const lang::Program& program, const std::string& name) {
  const lang::Decl* chosen = nullptr;
  for (const auto& d : program.decls)
    if (std::holds_alternative<lang::WorldDecl>(d.body) && (name.empty() || d.name == name)) {
      chosen = &d;  // the named one, or the first (as `--world-name` says)
      break;
    }
  if (!chosen) return Error{ErrorCode::NotFound, name.empty() ? std::string("the file declares no world") : fmt::format("no world named '{}'", name)};
  World world;
  world.name_ = chosen->name;
  Problems bad;
  for (const auto& item : std::get<lang::WorldDecl>(chosen->body).items) {
    if (bad.first) break;
    auto reader = lang::PropertyReader::world_item(item);
    if (!reader) continue;  // not a world item the simulator builds
    const lang::PropertyReader& r = *reader;
    if (item.kind == "room") {
      std::vector<Vector2d> outline;
      for (const auto& p : points_of(item, "corners", required(r, "corners", bad), bad)) outline.emplace_back(p.x(), p.y());
      if (outline.size() < 3) return Error{ErrorCode::Invalid, fmt::format("room '{}' needs at least three corners", item.name)};
      const bool reversed = signed_area(outline) < 0;
      if (reversed) std::reverse(outline.begin(), outline.end());  // counter-clockwise
      const double height = length_of(r, "height", bad, Sign::Positive);
      world.outline_ = outline;
      world.wall_height_m_ = height;
      std::vector<Vector3d> floor;
      for (const auto& p : outline) floor.emplace_back(p.x(), p.y(), 0.0);
      Material floor_material = material_of(r, bad);
      floor_material.texture = Texture::Checker;  // a tiled floor
      floor_material.colour = colour_property(r, "floor_colour", bad);
      world.polygons_.push_back(make_polygon(item.name + ".floor", floor, floor_material));
      for (std::size_t i = 0; i < outline.size(); ++i) {
        const Vector2d a = outline[i], b = outline[(i + 1) % outline.size()];
        // Wound so that Newell's normal points into the room.
        world.polygons_.push_back(make_polygon(fmt::format("{}.wall{}", item.name, i + 1),
                                               {Vector3d(a.x(), a.y(), 0), Vector3d(a.x(), a.y(), height), Vector3d(b.x(), b.y(), height),
                                                Vector3d(b.x(), b.y(), 0)},
                                               // `colours` follow the corners as written.
                                               material_of(r, bad, reversed ? (2 * outline.size() - 2 - i) % outline.size() : i)));
      }
      if (or_record(r.flag("ceiling"), false, bad)) {
        std::vector<Vector3d> ceiling;
        for (auto it = outline.rbegin(); it != outline.rend(); ++it) ceiling.emplace_back(it->x(), it->y(), height);
        world.polygons_.push_back(make_polygon(item.name + ".ceiling", ceiling, material_of(r, bad)));
      }
    } else if (item.kind == "wall") {
      const Vector3d a = point_of(item, "from", required(r, "from", bad), bad), b = point_of(item, "to", required(r, "to", bad), bad);
      const double h = length_of(r, "height", bad, Sign::Positive);
      world.polygons_.push_back(make_polygon(item.name, {Vector3d(a.x(), a.y(), 0), Vector3d(a.x(), a.y(), h), Vector3d(b.x(), b.y(), h), Vector3d(b.x(), b.y(), 0)},
                                             material_of(r, bad)));
      world.obstacles_.emplace_back();  // walls are thin: handled as segments below
      world.obstacles_.back().extend(Vector2d(a.x(), a.y()));
      world.obstacles_.back().extend(Vector2d(b.x(), b.y()));
      world.obstacle_yaw_.push_back(NAN);
    } else if (item.kind == "box") {
      const auto size_values = required(r, "size", bad);
      Vector3d size(0.5, 0.5, 0.5);
      const lang::Unit unit = lang::collective_unit(size_values);
      for (std::size_t i = 0; i < 3 && i < size_values.items.size(); ++i) {
        const double x = lang::number_si(size_values.items[i], unit).value_or(0.5);
        if (!(x > 0 && x <= kMaxExtent_m)) bad.add(item, "size", size_values.items[i], "a positive finite length (within 10 km)");
        else size[static_cast<Eigen::Index>(i)] = x;
      }
      const Vector3d at = point_of(item, "at", required(r, "at", bad), bad);
      const double yaw = angle_of(r, "yaw", bad);
      const Eigen::Rotation2Dd rotation(yaw);
      std::vector<Vector2d> foot;
      for (const Vector2d& c : {Vector2d(-1, -1), Vector2d(1, -1), Vector2d(1, 1), Vector2d(-1, 1)})
        foot.push_back(Vector2d(at.x(), at.y()) + rotation * Vector2d(c.x() * size.x() / 2, c.y() * size.y() / 2));
      const double z0 = at.z(), z1 = at.z() + size.z();
      const Material m = material_of(r, bad);
      for (std::size_t i = 0; i < 4; ++i) {
        const Vector2d a = foot[i], b = foot[(i + 1) % 4];
        // Outward normals (counter-clockwise footprint).
        world.polygons_.push_back(make_polygon(fmt::format("{}.side{}", item.name, i + 1),
                                               {Vector3d(a.x(), a.y(), z0), Vector3d(b.x(), b.y(), z0), Vector3d(b.x(), b.y(), z1), Vector3d(a.x(), a.y(), z1)}, m));
      }
      std::vector<Vector3d> top;
      for (const auto& c : foot) top.emplace_back(c.x(), c.y(), z1);
      world.polygons_.push_back(make_polygon(item.name + ".top", top, m));
      Eigen::AlignedBox2d box;
      box.extend(Vector2d(-size.x() / 2, -size.y() / 2));
      box.extend(Vector2d(size.x() / 2, size.y() / 2));
      box.translate(Vector2d(at.x(), at.y()));
      world.obstacles_.push_back(box);
      world.obstacle_yaw_.push_back(yaw);
    } else if (item.kind == "cylinder") {
      const Vector3d at = point_of(item, "at", required(r, "at", bad), bad);
      world.cylinders_.push_back({item.name, Vector2d(at.x(), at.y()), length_of(r, "radius", bad, Sign::Positive),
                                  length_of(r, "height", bad, Sign::Positive), material_of(r, bad)});
    } else if (item.kind == "plane") {
      auto corners = points_of(item, "corners", required(r, "corners", bad), bad);
      if (corners.size() < 3) return Error{ErrorCode::Invalid, fmt::format("plane '{}' needs at least three corners", item.name)};
      world.polygons_.push_back(make_polygon(item.name, std::move(corners), material_of(r, bad)));
    }
    // `shape` items are generated point sets: drawn by later issues, not ray cast.
  }
  if (bad.first) return Error{bad.first->code, fmt::format("world '{}': {}", world.name_, bad.first->message), bad.first->where};
  if (world.outline_.empty()) return Error{ErrorCode::Invalid, fmt::format("world '{}' has no room: give it a 'room' with corners", world.name_)};
  world.build_bvh();
  return world;
}

void World::build_bvh() {
  boxes_.clear();
  for (const auto& p : polygons_) {
    Eigen::AlignedBox3d b;
    for (const auto& v : p.vertices) b.extend(v);
    boxes_.push_back(b);
  }
  for (const auto& c : cylinders_) {
    Eigen::AlignedBox3d b;
    b.extend(Vector3d(c.center.x() - c.radius_m, c.center.y() - c.radius_m, 0));
    b.extend(Vector3d(c.center.x() + c.radius_m, c.center.y() + c.radius_m, c.height_m));
    boxes_.push_back(b);
  }
  order_.resize(boxes_.size());
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.clear();
  // Median split on the longest axis of the centroids' box; leaves of <= 4.
  std::vector<std::pair<int, int>> todo{{0, static_cast<int>(order_.size())}};
  nodes_.push_back({});
  std::vector<int> node_of_task{0};
  while (!todo.empty()) {
    const auto [first, last] = todo.back();
    todo.pop_back();
    const int node = node_of_task.back();
    node_of_task.pop_back();
    Eigen::AlignedBox3d box, centroids;
    for (int i = first; i < last; ++i) {
      box.extend(boxes_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
      centroids.extend(boxes_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])].center());
    }
    nodes_[static_cast<std::size_t>(node)].box = box;
    if (last - first <= 4) {
      nodes_[static_cast<std::size_t>(node)].first = first;
      nodes_[static_cast<std::size_t>(node)].count = last - first;
      continue;
    }
    Eigen::Index axis;
    centroids.sizes().maxCoeff(&axis);
    const int mid = (first + last) / 2;
    std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + last, [&](int a, int b) {
      return boxes_[static_cast<std::size_t>(a)].center()[axis] < boxes_[static_cast<std::size_t>(b)].center()[axis];
    });
    const int left = static_cast<int>(nodes_.size());
    nodes_.push_back({});
    nodes_.push_back({});
    nodes_[static_cast<std::size_t>(node)].left = left;
    nodes_[static_cast<std::size_t>(node)].right = left + 1;
    todo.emplace_back(first, mid);
    node_of_task.push_back(left);
    todo.emplace_back(mid, last);
    node_of_task.push_back(left + 1);
  }
  // The order in which intersect() meets the primitives when no box is
  // culled: depth first, the right child popped first, a leaf in order_.
  ray_rank_.assign(order_.size(), 0);
  int rank = 0;
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const Node& n = nodes_[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (n.left >= 0) {
      stack.push_back(n.left);
      stack.push_back(n.right);
      continue;
    }
    for (int k = n.first; k < n.first + n.count; ++k) ray_rank_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])] = rank++;
  }
}

namespace {
bool ray_box(const Eigen::AlignedBox3d& b, const Vector3d& o, const Vector3d& inv, double t_max) {
  double t0 = 0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    double near = (b.min()[a] - o[a]) * inv[a], far = (b.max()[a] - o[a]) * inv[a];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far * (1 + 1e-12));
    if (t0 > t1) return false;
  }
  return true;
}
}  // namespace

std::optional<Hit> World::intersect(const Vector3d& o, const Vector3d& d, double t_max) const {
  const Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  std::optional<Hit> best;
  double limit = t_max;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  const int polygon_count = static_cast<int>(polygons_.size());
  while (top > 0) {
    const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
    if (!ray_box(n.box, o, inv, limit)) continue;
    if (n.left >= 0) {
      stack[top++] = n.left;
      stack[top++] = n.right;
      continue;
    }
    for (int k = n.first; k < n.first + n.count; ++k) {
      const int id = order_[static_cast<std::size_t>(k)];
      double t = 0;
      if (id < polygon_count) {
        const Polygon& p = polygons_[static_cast<std::size_t>(id)];
        Vector2d q;
        if (!detail::polygon_hit(p, p.normal.dot(o), o, d, limit, t, q)) continue;
        limit = t;
        best = detail::polygon_shade(p, d, t, q, id);
      } else {
        const Cylinder& c = cylinders_[static_cast<std::size_t>(id - polygon_count)];
        if (!detail::cylinder_hit(c, o, d, limit, t)) continue;
        limit = t;
        best = detail::cylinder_shade(c, o, d, t, id);
      }
    }
  }
  return best;
}

bool World::inside(const Vector2d& xy) const { return std::isfinite(xy.x()) && std::isfinite(xy.y()) && inside_2d(outline_, xy); }

bool World::collides(const Vector2d& xy, double radius) const {
  if (!inside_2d(outline_, xy)) return true;
  for (std::size_t i = 0; i < outline_.size(); ++i)
    if (segment_distance(xy, outline_[i], outline_[(i + 1) % outline_.size()]) < radius) return true;
  for (const auto& c : cylinders_)
    if ((xy - c.center).norm() < radius + c.radius_m) return true;
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const auto& box = obstacles_[i];
    if (std::isnan(obstacle_yaw_[i])) {  // a thin wall from min to max
      if (segment_distance(xy, box.min(), box.max()) < radius) return true;
      continue;
    }
    // Into the box's own frame, then the distance to an axis-aligned box.
    const Vector2d local = Eigen::Rotation2Dd(-obstacle_yaw_[i]) * (xy - box.center()) + box.center();
    const Vector2d nearest = local.cwiseMax(box.min()).cwiseMin(box.max());
    if ((nearest - local).norm() < radius) return true;
  }
  return false;
}

std::vector<RoomCorner> World::room_corners() const {
  std::vector<RoomCorner> out;
  const std::size_t n = outline_.size();
  // Inward normal of a wall from a to b: the left normal, as the outline is counter-clockwise.
  const auto inward = [](const Vector2d& a, const Vector2d& b) {
    const Vector2d d = (b - a).normalized();
    return Vector3d(-d.y(), d.x(), 0.0);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vector2d& prev = outline_[(i + n - 1) % n];
    const Vector2d& at = outline_[i];
    const Vector2d& next = outline_[(i + 1) % n];
    if ((at - prev).norm() < 1e-9 || (next - at).norm() < 1e-9) continue;  // a repeated vertex is no corner
    const Vector3d x = inward(prev, at), y = inward(at, next);
    // A left turn (interior < 180°) gives x × y = +z; collinear walls (about 0.06°) are no corner.
    if (x.cross(y).z() <= 1e-3) continue;
    out.push_back({Vector3d(at.x(), at.y(), 0.0), x, y});
  }
  return out;
}

std::vector<const Polygon*> World::structural_planes() const {
  std::vector<const Polygon*> out;
  for (const auto& p : polygons_)
    if (p.name.find(".floor") != std::string::npos || p.name.find(".wall") != std::string::npos) out.push_back(&p);
  return out;
}

}  // namespace wpca::robot::sim
