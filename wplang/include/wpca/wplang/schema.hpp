#pragma once
// The robot and world schemas (docs/language.md §3): which component kinds
// exist, their properties, each property's type, whether it is required, and
// the documented default of an optional one (SI units: metres, radians).
// ONE definition: the checker (sema) checks declarations against it and the
// simulator (robot/sim) reads values through PropertyReader, which returns a
// default only when the schema declares one.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/wplang/ast.hpp"

namespace wpca::lang {

// The value types of properties, annotations and belief values.
enum class PropertyType {
  Number,       // plain number
  Integer,      // whole number >= 0
  Count,        // whole number >= 1
  PositiveLength,
  Probability,  // number in [0, 1]
  Length,
  Angle,
  LengthOrAngle,
  Direction,    // tuple of 2-3 plain numbers
  Point,        // tuple of 2-3 lengths
  Lengths,      // tuple of lengths (any count)
  Numbers,      // tuple of plain numbers (any count)
  Probabilities2,
  Range,        // [a, b] of lengths or angles
  LengthRange,  // [a, b] of lengths
  Points,       // list of points
  Colour,       // (r, g, b) in [0, 1]
  Colours,      // list of colours
  Size,         // a x b
  Pose,         // identity, a transform chain or a reference to one
  Name,
  Axis,         // x | y | z | direction
  Text,
  Texts,
  Bool,
  Wp,
  Uncertainty,  // number >= 0, inf, or a tuple of those
  Any,
};

// "a length (m, cm, mm)": for diagnostics.
[[nodiscard]] const char* describe(PropertyType type);

// The documented default of an optional property: a number in SI units
// (lengths in metres, angles in radians), a colour, a text or a flag.
struct PropertyDefault {
  enum class Kind { Number, Colour, Text, Flag };
  Kind kind = Kind::Number;
  double number = 0.0;
  std::array<double, 3> colour{};
  const char* text = "";
  bool flag = false;

  static PropertyDefault of_number(double si) { return {Kind::Number, si, {}, "", false}; }
  static PropertyDefault of_colour(double r, double g, double b) { return {Kind::Colour, 0.0, {r, g, b}, "", false}; }
  static PropertyDefault of_text(const char* t) { return {Kind::Text, 0.0, {}, t, false}; }
  static PropertyDefault of_flag(bool f) { return {Kind::Flag, 0.0, {}, "", f}; }
};

struct PropertySpec {
  PropertySpec(const char* k, PropertyType t, bool is_required = false) : key(k), type(t), required(is_required) {}
  // An optional property with its documented default.
  PropertySpec(const char* k, PropertyType t, PropertyDefault d) : key(k), type(t), fallback(d) {}

  const char* key;
  PropertyType type;
  bool required = false;
  std::optional<PropertyDefault> fallback;  // only for optional properties
};

struct ComponentSpec {
  const char* kind;                // "wall", "sensor", ...
  std::vector<std::string> types;  // robot components: the allowed ': type's; world items: empty
  std::vector<PropertySpec> properties;

  [[nodiscard]] const PropertySpec* find(std::string_view key) const;
};

// robot NAME { base b : differential { ... } sensor ... }
[[nodiscard]] const std::vector<ComponentSpec>& robot_schema();
// world NAME { room r { ... } wall w { ... } ... }
[[nodiscard]] const std::vector<ComponentSpec>& world_schema();
[[nodiscard]] const ComponentSpec* find_component(const std::vector<ComponentSpec>& schema, std::string_view kind);

// Typed reads of one component's properties, as its schema declares them.
// Asking for a key the schema does not declare is a bug (ErrorCode::Internal);
// an absent property gives its documented default, or, when it has none, an
// ErrorCode::Invalid error naming the component and the property. Values are
// in SI units. The checker has enforced the types of checked programs; an
// unchecked program gets an Invalid error, never a silent fallback.
class PropertyReader {
 public:
  PropertyReader(const Component& component, const ComponentSpec& spec) : component_(component), spec_(spec) {}
  // For a world item; NotFound when the schema has no such kind.
  [[nodiscard]] static Expected<PropertyReader> world_item(const Component& component);

  [[nodiscard]] const Component& component() const { return component_; }
  [[nodiscard]] bool declares(std::string_view key) const { return spec_.find(key) != nullptr; }
  // The written value, or nullptr when it is absent (any declared key).
  [[nodiscard]] Expected<const Value*> find(std::string_view key) const;
  // The written value; absent and required: an error (lists, points, WPs have no defaults).
  [[nodiscard]] Expected<const Value*> required(std::string_view key) const;
  [[nodiscard]] Expected<double> length(std::string_view key) const;  // metres
  [[nodiscard]] Expected<double> angle(std::string_view key) const;   // radians
  [[nodiscard]] Expected<double> number(std::string_view key) const;
  [[nodiscard]] Expected<std::array<double, 3>> colour(std::string_view key) const;  // components unchecked for range
  [[nodiscard]] Expected<std::string> text(std::string_view key) const;
  [[nodiscard]] Expected<bool> flag(std::string_view key) const;

 private:
  // The spec of `key` (Internal error when undeclared) and the written value or nullptr.
  [[nodiscard]] Expected<std::pair<const PropertySpec*, const Value*>> lookup(std::string_view key) const;
  [[nodiscard]] Expected<PropertyDefault> default_of(const PropertySpec& spec, PropertyDefault::Kind kind) const;
  [[nodiscard]] Error wrong(const PropertySpec& spec, const Value& got, const char* must) const;
  // A number whose unit passes `unit_ok`, in SI; the schema's default when absent.
  [[nodiscard]] Expected<double> scalar(std::string_view key, bool (*unit_ok)(Unit), const char* must) const;

  const Component& component_;
  const ComponentSpec& spec_;
};

}  // namespace wpca::lang
