// The robot and world schemas: one table read by the checker and the simulator.
#include "wpca/wplang/schema.hpp"

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

const char* describe(PropertyType t) {
  using T = PropertyType;
  switch (t) {
    case T::Number: return "a number";
    case T::Integer: return "a whole number >= 0 (0, 1, 2, ...)";
    case T::Count: return "a whole number >= 1 (1, 2, 3, ...)";
    case T::PositiveLength: return "a length greater than zero (m, cm, mm)";
    case T::Probability: return "a probability in [0, 1]";
    case T::Length: return "a length (m, cm, mm)";
    case T::Angle: return "an angle (deg, rad)";
    case T::LengthOrAngle: return "a length or an angle";
    case T::Direction: return "a direction vector like (0, 1)";
    case T::Point: return "a point like (1, 2) m";
    case T::Lengths: return "a tuple of lengths like (1.6, 0.8, 0.75) m";
    case T::Numbers: return "a tuple of numbers";
    case T::Probabilities2: return "a pair of probabilities (p_if_parent, p_if_not_parent)";
    case T::Range: return "a range [a, b] of lengths or angles";
    case T::LengthRange: return "a range [a, b] of lengths";
    case T::Points: return "a list of points like [(0,0), (5,0), (5,4)] m";
    case T::Colour: return "a colour (r, g, b) with components in [0, 1]";
    case T::Colours: return "a list of colours";
    case T::Size: return "a size like 512 x 424";
    case T::Pose: return "a pose (identity, rot_x(a) then translate(x, y, z), or a reference)";
    case T::Name: return "a name";
    case T::Axis: return "an axis (x, y, z or a direction vector)";
    case T::Text: return "a string";
    case T::Texts: return "a list of strings";
    case T::Bool: return "true or false";
    case T::Wp: return "a WP expression";
    case T::Uncertainty: return "an uncertainty (a number >= 0, inf, or a tuple of those)";
    case T::Any: return "a value";
  }
  return "a value";
}

const PropertySpec* ComponentSpec::find(std::string_view key) const {
  for (const auto& p : properties)
    if (key == p.key) return &p;
  return nullptr;
}

const ComponentSpec* find_component(const std::vector<ComponentSpec>& schema, std::string_view kind) {
  for (const auto& s : schema)
    if (kind == s.kind) return &s;
  return nullptr;
}

const std::vector<ComponentSpec>& robot_schema() {
  using T = PropertyType;
  static const std::vector<ComponentSpec> specs{
      // §3.6.8.1: the iRobot Create differential base.
      {"base", {"differential"},
       {{"axle", T::Length}, {"wheel_radius", T::Length}, {"translate_gain", T::Number},
        {"bias", T::Name}, {"max_speed", T::Number}, {"radius", T::Length}}},
      // §3.4: the Kinect v2.
      {"sensor", {"depth", "rgb", "rgbd"},
       {{"size", T::Size}, {"fx", T::Number}, {"fy", T::Number}, {"cx", T::Number},
        {"cy", T::Number}, {"distortion", T::Numbers}, {"range", T::LengthRange},
        {"fps", T::Number}, {"fov", T::Any}, {"mount", T::Pose}}},
      // §4.5.1: the virtual pan-tilt camera above the drawing.
      {"camera", {"pan_tilt"}, {{"position", T::Point}, {"height", T::PositiveLength, true}, {"mount", T::Pose}}},
      // §4.5.2: the RR hand with equal links.
      {"arm", {"rr"}, {{"link", T::PositiveLength, true}, {"base", T::Point}}},
  };
  return specs;
}

const std::vector<ComponentSpec>& world_schema() {
  using T = PropertyType;
  using D = PropertyDefault;
  // Every surface: light grey, untextured unless told otherwise.
  static const std::vector<PropertySpec> surface{
      {"colour", T::Colour, D::of_colour(0.8, 0.8, 0.8)},
      {"texture", T::Text, D::of_text("plain")}};  // plain | checker | stripes | bricks
  auto with_surface = [&](std::vector<PropertySpec> p) {
    p.insert(p.end(), surface.begin(), surface.end());
    return p;
  };
  static const std::vector<ComponentSpec> specs{
      // Walls follow the corners; `colours`/`textures` (one per wall, cycled) override colour/texture.
      {"room", {}, with_surface({{"corners", T::Points, true}, {"height", T::Length, true}, {"colours", T::Colours},
                                 {"textures", T::Texts}, {"floor_colour", T::Colour, D::of_colour(0.55, 0.55, 0.5)},
                                 {"ceiling", T::Bool, D::of_flag(false)}})},
      {"wall", {}, with_surface({{"from", T::Point, true}, {"to", T::Point, true}, {"height", T::Length, true},
                                 {"thickness", T::Length}})},
      {"box", {}, with_surface({{"size", T::Lengths, true}, {"at", T::Point, true}, {"yaw", T::Angle, D::of_number(0.0)}})},
      {"cylinder", {}, with_surface({{"at", T::Point, true}, {"radius", T::Length, true}, {"height", T::Length, true}})},
      {"plane", {}, with_surface({{"corners", T::Points, true}})},
      {"shape", {}, with_surface({{"wp", T::Wp, true}, {"at", T::Point}, {"yaw", T::Angle, D::of_number(0.0)}})},
  };
  return specs;
}

// ------------------------------------------------------------- reader ----

Expected<PropertyReader> PropertyReader::world_item(const Component& c) {
  const ComponentSpec* spec = find_component(world_schema(), c.kind);
  if (!spec) return Error{ErrorCode::NotFound, fmt::format("unknown world item kind '{}'", c.kind), to_location(c.range)};
  return PropertyReader(c, *spec);
}

Expected<std::pair<const PropertySpec*, const Value*>> PropertyReader::lookup(std::string_view key) const {
  const PropertySpec* spec = spec_.find(key);
  if (!spec)
    return Error{ErrorCode::Internal, fmt::format("'{}' is not a property of {} in the schema (wpca/wplang/schema.hpp)", key, spec_.kind)};
  const Property* p = component_.find(std::string(key));
  return std::pair{spec, p ? &p->value : nullptr};
}

Expected<PropertyDefault> PropertyReader::default_of(const PropertySpec& spec, PropertyDefault::Kind kind) const {
  if (!spec.fallback)
    return Error{ErrorCode::Invalid, fmt::format("{} '{}' needs the property '{}' ({})", component_.kind, component_.name, spec.key, describe(spec.type)),
                 to_location(component_.range)};
  if (spec.fallback->kind != kind)
    return Error{ErrorCode::Internal, fmt::format("the schema's default of {}.{} has the wrong kind", spec_.kind, spec.key)};
  return *spec.fallback;
}

Error PropertyReader::wrong(const PropertySpec& spec, const Value& got, const char* must) const {
  std::string text = print(got);
  if (text.size() > 60) text = text.substr(0, 60) + "...";
  return Error{ErrorCode::Invalid, fmt::format("{} '{}': {} must be {}, got {}", component_.kind, component_.name, spec.key, must, text),
               to_location(got.range)};
}

Expected<const Value*> PropertyReader::find(std::string_view key) const {
  auto found = lookup(key);
  if (!found) return found.error();
  return found->second;
}

Expected<const Value*> PropertyReader::required(std::string_view key) const {
  auto found = lookup(key);
  if (!found) return found.error();
  if (found->second) return found->second;
  if (!found->first->fallback) return default_of(*found->first, PropertyDefault::Kind::Number).error();  // "needs the property"
  return Error{ErrorCode::Internal, fmt::format("{}.{} has a default but is read as a required value", spec_.kind, key)};
}

Expected<double> PropertyReader::scalar(std::string_view key, bool (*unit_ok)(Unit), const char* must) const {
  auto found = lookup(key);
  if (!found) return found.error();
  if (!found->second) {
    auto d = default_of(*found->first, PropertyDefault::Kind::Number);
    if (!d) return d.error();
    return d->number;
  }
  const Value& v = *found->second;
  if (v.kind != Value::Kind::Number || !unit_ok(v.unit)) return wrong(*found->first, v, must);
  return v.number * units::si_scale(v.unit);
}

Expected<double> PropertyReader::length(std::string_view key) const { return scalar(key, units::is_length, "a length (m, cm, mm)"); }

Expected<double> PropertyReader::angle(std::string_view key) const { return scalar(key, units::is_angle, "an angle (deg, rad)"); }

Expected<double> PropertyReader::number(std::string_view key) const {
  return scalar(key, [](Unit u) { return u == Unit::None; }, "a number");
}

Expected<std::array<double, 3>> PropertyReader::colour(std::string_view key) const {
  auto found = lookup(key);
  if (!found) return found.error();
  if (!found->second) {
    auto d = default_of(*found->first, PropertyDefault::Kind::Colour);
    if (!d) return d.error();
    return d->colour;
  }
  const Value& v = *found->second;
  bool ok = v.kind == Value::Kind::Tuple && v.items.size() == 3;
  std::array<double, 3> out{};
  for (std::size_t i = 0; ok && i < 3; ++i) {
    ok = v.items[i].kind == Value::Kind::Number && v.items[i].unit == Unit::None;
    out[i] = v.items[i].number;
  }
  if (!ok) return wrong(*found->first, v, "a colour (r, g, b)");
  return out;
}

Expected<std::string> PropertyReader::text(std::string_view key) const {
  auto found = lookup(key);
  if (!found) return found.error();
  if (!found->second) {
    auto d = default_of(*found->first, PropertyDefault::Kind::Text);
    if (!d) return d.error();
    return std::string(d->text);
  }
  if (found->second->kind != Value::Kind::String) return wrong(*found->first, *found->second, "a string");
  return found->second->text;
}

Expected<bool> PropertyReader::flag(std::string_view key) const {
  auto found = lookup(key);
  if (!found) return found.error();
  if (!found->second) {
    auto d = default_of(*found->first, PropertyDefault::Kind::Flag);
    if (!d) return d.error();
    return d->flag;
  }
  if (found->second->kind != Value::Kind::Bool) return wrong(*found->first, *found->second, "true or false");
  return found->second->flag;
}

}  // namespace wpca::lang
