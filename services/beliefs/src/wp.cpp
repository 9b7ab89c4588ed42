// WP strings of beliefs and group-structure signatures (thesis §2.1, §2.3;
// DESIGN §4.1 annotations: e{at, frame}, R{dir}, R2{u, v}, Z2:Ref{normal}).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "store_impl.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::beliefs {

std::string num(double x) {
  if (std::abs(x) < 5e-5) return "0";  // no "-0"
  std::string s = fmt::format("{:.4f}", x);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

std::string tuple(const Eigen::Vector3d& v) { return fmt::format("({}, {}, {})", num(v.x()), num(v.y()), num(v.z())); }

namespace {
std::string at(const Eigen::Vector3d& p, Frame frame) {
  return fmt::format("e{{at:{} m{}}}", tuple(p), frame == Frame::Robot ? ", frame:robot" : "");
}
}  // namespace

std::string plane_wp(const Eigen::Vector3d& normal, const Eigen::Vector3d& centroid, Frame frame) {
  // R2{u, v}: two in-plane directions with u x v = normal, so the string
  // carries the normal (the grammar has no `normal` on R2).
  Eigen::Index least = 0;
  normal.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d u = Eigen::Vector3d::Unit(least).cross(normal).normalized();
  const Eigen::Vector3d v = normal.cross(u);
  return fmt::format("{} wr R2{{u:{}, v:{}}}", at(centroid, frame), tuple(u), tuple(v));
}

std::string line_wp(const Eigen::Vector3d& point, const Eigen::Vector3d& direction, Frame frame) {
  return fmt::format("{} wr R{{dir:{}}}", at(point, frame), tuple(direction));
}

std::string point_wp(const Eigen::Vector3d& position, Frame frame) { return at(position, frame); }

std::string pair_wp(const Eigen::Vector3d& normal) {
  // Z2 as the reflection that swaps the two planes (§3.2.5).
  return fmt::format("[R x R] wr Z2:Ref{{normal:{}}}", tuple(normal));
}

std::string corner_wp(const Eigen::Vector3d& position, Frame frame) { return at(position, frame) + " wr [R x R] wr Z3"; }

std::string cube_wp(const Eigen::Vector3d& centre, Frame frame) { return at(centre, frame) + " wr Z2 wr R2 wr Z2 wr Z3"; }

std::string cylinder_wp(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& axis, double radius_m, double length_m, Frame frame) {
  // O{radius, axis}: the circle swept about the axis; R{dir, range}: along
  // it, over the seen extent (centred on the axis point).
  const double h = 0.5 * length_m;
  return fmt::format("{} wr O{{radius:{} m, axis:{}}} wr R{{dir:{}, range:[{}, {} m]}}", at(axis_point, frame), num(radius_m), tuple(axis),
                     tuple(axis), num(-h), num(h));
}

std::string world_frame_wp() { return "e{at:(0, 0, 0) m, frame:world} wr [R x R] wr Z3"; }

namespace {
std::string group_token(const lang::WpGroup& g) {
  using K = lang::GroupKind;
  switch (g.kind) {
    case K::Identity: return "e";
    case K::Translation: return "R";
    case K::Translation2: return "R2";
    case K::Cyclic: {
      std::string d = g.digits;
      while (d.size() > 1 && d.front() == '0') d.erase(d.begin());
      return "Z" + d;
    }
    case K::Rotation: return "O";
    case K::FiniteTranslation: return "T";
    case K::Product: {
      std::vector<std::string> parts;
      for (const auto& f : g.factors) parts.push_back(group_token(f));
      if (parts.size() == 2 && parts[0] == "R" && parts[1] == "R") return "R2";  // [R x R] is R2 (DESIGN §4.1)
      return fmt::format("[{}]", fmt::join(parts, " x "));
    }
  }
  return "?";
}
}  // namespace

std::string signature_of(const lang::WpExpr& wp) {
  // The folded WpTree, root first: read back leaves first (the written order).
  const lang::WpTree tree = lang::WpTree::build(wp);
  std::vector<std::string> tokens;
  for (auto it = tree.levels.rbegin(); it != tree.levels.rend(); ++it) tokens.push_back(group_token(it->group));
  // A leading `e` fiber only says "generated from a point": e wr R2 and R2 are one plane.
  while (tokens.size() > 1 && tokens.front() == "e") tokens.erase(tokens.begin());
  return fmt::format("{}", fmt::join(tokens, " wr "));
}

Expected<std::string> wp_signature(std::string_view wp_text) {
  lang::SourceFile file{"<wp>", std::string(wp_text)};
  lang::DiagnosticSink sink;
  auto unit = lang::parse_expression(file, sink);
  if (sink.has_errors() || !unit || !unit->wp) {
    std::string msg = sink.has_errors() ? sink.render(file.text) : "not a WP expression";
    while (!msg.empty() && msg.back() == '\n') msg.pop_back();
    return Error{ErrorCode::Parse, msg};
  }
  return signature_of(*unit->wp);
}

const char* type_signature(BeliefType type) {
  switch (type) {
    case BeliefType::Plane: return "R2";
    case BeliefType::Line: return "R";
    case BeliefType::Point: return "e";
    case BeliefType::PlanePair: return "R2 wr Z2";
    case BeliefType::Corner:
    case BeliefType::WorldFrame: return "R2 wr Z3";  // the world frame is a corner (§3.2.3)
    case BeliefType::Cube: return "Z2 wr R2 wr Z2 wr Z3";
    case BeliefType::Cylinder: return "O wr R";
    default: return "";
  }
}

}  // namespace wpca::beliefs
