// The one conversion of belief values (belief_values.hpp) to and from their
// flat layout (the IDL's `sequence<double> value`, the SQLite BLOB) and to
// and from JSON. The layouts are those of idl/wpca.idl's BeliefType.
#include "wpca/beliefs/belief_values.hpp"

#include "wpca/beliefs/belief.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace wpca::beliefs {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Reads numbers in order from a flat value; past its end, NaN.
struct Reader {
  const std::vector<double>& flat;
  std::size_t at = 0;
  double num() { return at < flat.size() ? flat[at++] : (++at, kNaN); }
  Eigen::Vector3d vec3() {
    const double x = num(), y = num(), z = num();
    return {x, y, z};
  }
  Eigen::Isometry3d pose() {
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    if (flat.size() < at + 16) {  // a short pose reads as the identity
      at += 16;
      return out;
    }
    out = pose_of_flat(flat, at);
    at += 16;
    return out;
  }
};

struct Writer {
  std::vector<double> out;
  void num(double x) { out.push_back(x); }
  void vec3(const Eigen::Vector3d& v) { out.insert(out.end(), {v.x(), v.y(), v.z()}); }
  void pose(const Eigen::Isometry3d& p) {
    const auto f = flat_pose(p);
    out.insert(out.end(), f.begin(), f.end());
  }
};

// One table of the fields: the same function reads, writes and names them.
// `f(name, field)` is called for each field in flat order.
template <typename F>
void fields(PoseValue& v, F&& f) { f("pose", v.pose); }
template <typename F>
void fields(VectorValue& v, F&& f) { f("v", v.v); }
template <typename F>
void fields(ActionValue& v, F&& f) { f("state", v.state); }
template <typename F>
void fields(FactValue& v, F&& f) { f("value", v.value); }
template <typename F>
void fields(PlaneValue& v, F&& f) {
  f("normal", v.normal);
  f("offset_m", v.offset_m);
  f("centroid", v.centroid);
  f("area_m2", v.area_m2);
}
template <typename F>
void fields(LineValue& v, F&& f) {
  f("point", v.point);
  f("direction", v.direction);
}
template <typename F>
void fields(PointValue& v, F&& f) {
  f("position", v.position);
  f("kind", v.kind);
}
template <typename F>
void fields(PlanePairValue& v, F&& f) {
  f("normal", v.normal);
  f("separation_m", v.separation_m);
}
template <typename F>
void fields(CornerValue& v, F&& f) {
  f("position", v.position);
  f("kind", v.kind);
}
template <typename F>
void fields(CubeValue& v, F&& f) {
  f("centre", v.centre);
  f("size", v.size);
}
template <typename F>
void fields(WorldFrameValue& v, F&& f) { f("robot_T_world", v.robot_T_world); }
template <typename F>
void fields(CylinderValue& v, F&& f) {
  f("axis_point", v.axis_point);
  f("axis", v.axis);
  f("radius_m", v.radius_m);
  f("length_m", v.length_m);
  f("support", v.support);
}
// IMAGE2: width, height, then the camera if it has one (22 in all).
template <typename F>
void fields(Image2Value& v, F&& f) {
  f("width", v.width);
  f("height", v.height);
}

template <typename V>
V read(const std::vector<double>& flat) {
  V v;
  Reader r{flat};
  fields(v, [&r](const char*, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, double>) field = r.num();
    else if constexpr (std::is_same_v<T, Eigen::Vector3d>) field = r.vec3();
    else field = r.pose();
  });
  if constexpr (std::is_same_v<V, Image2Value>) {
    if (flat.size() == 22) {
      ImageCamera c;
      c.fx = r.num();
      c.fy = r.num();
      c.cx = r.num();
      c.cy = r.num();
      c.camera_T_world = r.pose();
      v.camera = c;
    }
  }
  return v;
}

template <typename V>
std::vector<double> write(const V& value) {
  V v = value;
  Writer w;
  fields(v, [&w](const char*, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, double>) w.num(field);
    else if constexpr (std::is_same_v<T, Eigen::Vector3d>) w.vec3(field);
    else w.pose(field);
  });
  if constexpr (std::is_same_v<V, Image2Value>) {
    if (v.camera) {
      w.out.insert(w.out.end(), {v.camera->fx, v.camera->fy, v.camera->cx, v.camera->cy});
      w.pose(v.camera->camera_T_world);
    }
  }
  return std::move(w.out);
}

nlohmann::json number(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : x > 0 ? "inf" : "-inf";
}
std::optional<double> number_of(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  if (j == "nan") return kNaN;
  if (j == "inf") return std::numeric_limits<double>::infinity();
  if (j == "-inf") return -std::numeric_limits<double>::infinity();
  return std::nullopt;
}
nlohmann::json vec_json(const Eigen::Vector3d& v) { return nlohmann::json::array({number(v.x()), number(v.y()), number(v.z())}); }
nlohmann::json pose_json(const Eigen::Isometry3d& p) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(number(p.matrix()(r, c)));
    rows.push_back(std::move(row));
  }
  return rows;
}

template <typename V>
nlohmann::json to_json_fields(const V& value) {
  V v = value;
  nlohmann::json j = nlohmann::json::object();
  fields(v, [&j](const char* name, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, double>) j[name] = number(field);
    else if constexpr (std::is_same_v<T, Eigen::Vector3d>) j[name] = vec_json(field);
    else j[name] = pose_json(field);
  });
  if constexpr (std::is_same_v<V, Image2Value>) {
    if (v.camera)
      j["camera"] = {{"fx", number(v.camera->fx)},
                     {"fy", number(v.camera->fy)},
                     {"cx", number(v.camera->cx)},
                     {"cy", number(v.camera->cy)},
                     {"camera_T_world", pose_json(v.camera->camera_T_world)}};
  }
  if constexpr (std::is_same_v<V, PointValue> || std::is_same_v<V, CornerValue>) j["kind_name"] = corner_kind_name(v.corner_kind());
  return j;
}

template <typename V>
std::optional<V> from_json_fields(const nlohmann::json& j) {
  if (!j.is_object()) return std::nullopt;
  V v;
  bool ok = true;
  auto pose_from = [&ok](const nlohmann::json& rows, Eigen::Isometry3d& out) {
    if (!rows.is_array() || rows.size() != 4) return void(ok = false);
    for (int r = 0; r < 4; ++r) {
      const auto& row = rows[static_cast<std::size_t>(r)];
      if (!row.is_array() || row.size() != 4) return void(ok = false);
      for (int c = 0; c < 4; ++c) {
        const auto x = number_of(row[static_cast<std::size_t>(c)]);
        if (!x) return void(ok = false);
        out.matrix()(r, c) = *x;
      }
    }
  };
  fields(v, [&](const char* name, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if (!j.contains(name)) return void(ok = false);
    const auto& x = j.at(name);
    if constexpr (std::is_same_v<T, double>) {
      const auto n = number_of(x);
      if (n) field = *n;
      else ok = false;
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      if (!x.is_array() || x.size() != 3) return void(ok = false);
      for (int k = 0; k < 3; ++k) {
        const auto n = number_of(x[static_cast<std::size_t>(k)]);
        if (!n) return void(ok = false);
        field[k] = *n;
      }
    } else {
      pose_from(x, field);
    }
  });
  if constexpr (std::is_same_v<V, Image2Value>) {
    if (j.contains("camera")) {
      const auto& c = j.at("camera");
      ImageCamera cam;
      const auto fx = c.contains("fx") ? number_of(c["fx"]) : std::nullopt, fy = c.contains("fy") ? number_of(c["fy"]) : std::nullopt,
                 cx = c.contains("cx") ? number_of(c["cx"]) : std::nullopt, cy = c.contains("cy") ? number_of(c["cy"]) : std::nullopt;
      if (!fx || !fy || !cx || !cy || !c.contains("camera_T_world")) return std::nullopt;
      cam.fx = *fx, cam.fy = *fy, cam.cx = *cx, cam.cy = *cy;
      pose_from(c["camera_T_world"], cam.camera_T_world);
      v.camera = cam;
    }
  }
  if (!ok) return std::nullopt;
  return v;
}

template <std::size_t I = 0>
BeliefValue decode_index(std::size_t index, const std::vector<double>& flat) {
  if constexpr (I < std::variant_size_v<BeliefValue>) {
    if (index == I) return read<std::variant_alternative_t<I, BeliefValue>>(flat);
    return decode_index<I + 1>(index, flat);
  } else {
    return FactValue{kNaN};
  }
}

template <std::size_t I = 0>
std::optional<BeliefValue> from_json_index(std::size_t index, const nlohmann::json& j) {
  if constexpr (I < std::variant_size_v<BeliefValue>) {
    if (index == I) {
      auto v = from_json_fields<std::variant_alternative_t<I, BeliefValue>>(j);
      if (!v) return std::nullopt;
      return BeliefValue{*v};
    }
    return from_json_index<I + 1>(index, j);
  } else {
    return std::nullopt;
  }
}

double at_or_zero(const std::vector<double>& flat, std::size_t i) { return i < flat.size() ? flat[i] : 0.0; }

}  // namespace

double PlaneValue::extent_m() const { return std::sqrt(std::max(0.0, area_m2)); }

std::vector<double> encode(const BeliefValue& value) {
  return std::visit([](const auto& v) { return write(v); }, value);
}

BeliefValue decode(BeliefType type, const std::vector<double>& flat) { return decode_index(static_cast<std::size_t>(type), flat); }

template <typename V>
V decode_as(const std::vector<double>& flat) {
  return read<V>(flat);
}
template PoseValue decode_as<PoseValue>(const std::vector<double>&);
template VectorValue decode_as<VectorValue>(const std::vector<double>&);
template ActionValue decode_as<ActionValue>(const std::vector<double>&);
template FactValue decode_as<FactValue>(const std::vector<double>&);
template Image2Value decode_as<Image2Value>(const std::vector<double>&);
template PlaneValue decode_as<PlaneValue>(const std::vector<double>&);
template LineValue decode_as<LineValue>(const std::vector<double>&);
template PointValue decode_as<PointValue>(const std::vector<double>&);
template PlanePairValue decode_as<PlanePairValue>(const std::vector<double>&);
template CornerValue decode_as<CornerValue>(const std::vector<double>&);
template CubeValue decode_as<CubeValue>(const std::vector<double>&);
template WorldFrameValue decode_as<WorldFrameValue>(const std::vector<double>&);
template CylinderValue decode_as<CylinderValue>(const std::vector<double>&);

std::size_t flat_size(BeliefType type) {
  switch (type) {
    case BeliefType::Pose:
    case BeliefType::WorldFrame: return 16;
    case BeliefType::Vector: return 3;
    case BeliefType::Action:
    case BeliefType::Fact: return 1;
    case BeliefType::Image2: return 2;
    case BeliefType::Plane: return 8;
    case BeliefType::Line: return 6;
    case BeliefType::Point:
    case BeliefType::PlanePair:
    case BeliefType::Corner: return 4;
    case BeliefType::Cube: return 6;
    case BeliefType::Cylinder: return 9;
  }
  return 0;
}

std::optional<std::string> check_flat(BeliefType type, const std::vector<double>& flat) {
  const std::size_t want = flat_size(type);
  const bool image_with_camera = type == BeliefType::Image2 && flat.size() == 22;
  if (flat.size() != want && !image_with_camera)
    return fmt::format("value has {} numbers; a {} has {}{}", flat.size(), type_name(type), want,
                       type == BeliefType::Image2 ? " (or 22 with its camera)" : "");
  for (std::size_t i = 0; i < flat.size(); ++i)
    if (!std::isfinite(flat[i])) return fmt::format("value[{}] is not finite ({})", i, flat[i]);
  return std::nullopt;
}

std::vector<double> encode_sigma(const PlaneSigma& s) { return {s.offset_m, s.normal_rad}; }
std::vector<double> encode_sigma(const PositionSigma& s) { return {s.position_m}; }
std::vector<double> encode_sigma(const CylinderSigma& s) { return {s.radial_m, s.axis_rad}; }
std::vector<double> encode_sigma(const WorldFrameSigma& s) { return {s.x_m, s.y_m, s.yaw_rad}; }
std::vector<double> encode_sigma(const PoseCovariance& s) {
  std::vector<double> out(9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(c * 3 + r)] = s.covariance(r, c);
  return out;
}
template <>
PlaneSigma decode_sigma<PlaneSigma>(const std::vector<double>& flat) {
  return {at_or_zero(flat, 0), at_or_zero(flat, 1)};
}
template <>
PositionSigma decode_sigma<PositionSigma>(const std::vector<double>& flat) {
  return {at_or_zero(flat, 0)};
}
template <>
CylinderSigma decode_sigma<CylinderSigma>(const std::vector<double>& flat) {
  return {at_or_zero(flat, 0), at_or_zero(flat, 1)};
}
template <>
WorldFrameSigma decode_sigma<WorldFrameSigma>(const std::vector<double>& flat) {
  return {at_or_zero(flat, 0), at_or_zero(flat, 1), at_or_zero(flat, 2)};
}
template <>
PoseCovariance decode_sigma<PoseCovariance>(const std::vector<double>& flat) {
  PoseCovariance s;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s.covariance(r, c) = at_or_zero(flat, static_cast<std::size_t>(c * 3 + r));
  return s;
}

std::vector<double> encode_sigma(const DeclaredSigma& s) { return s.numbers; }
template <>
DeclaredSigma decode_sigma<DeclaredSigma>(const std::vector<double>& flat) {
  return {flat};
}

double largest_sigma(const std::vector<double>& flat) {
  if (flat.size() == 9) {  // a 3x3 covariance (the pose belief): its largest standard deviation
    const Eigen::Matrix3d c = decode_sigma<PoseCovariance>(flat).covariance;
    const double v = std::max({c(0, 0), c(1, 1), c(2, 2)});
    return std::isnan(v) ? v : std::sqrt(std::max(0.0, v));
  }
  double level = 0.0;
  for (double u : flat) {
    if (std::isnan(u)) return u;
    level = std::max(level, u);
  }
  return level;
}

std::vector<double> flat_pose(const Eigen::Isometry3d& pose) {
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[static_cast<std::size_t>(r * 4 + c)] = pose.matrix()(r, c);
  return v;
}

Eigen::Isometry3d pose_of_flat(const std::vector<double>& flat, std::size_t at) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  if (flat.size() < at + 16) return out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.matrix()(r, c) = flat[at + static_cast<std::size_t>(r * 4 + c)];
  return out;
}

nlohmann::json value_json(const BeliefValue& value) {
  return std::visit([](const auto& v) { return to_json_fields(v); }, value);
}

std::optional<BeliefValue> value_from_json(BeliefType type, const nlohmann::json& j) {
  return from_json_index(static_cast<std::size_t>(type), j);
}

}  // namespace wpca::beliefs
