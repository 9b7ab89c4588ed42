// Robots and worlds, checked against the one schema (wpca/wplang/schema.hpp).
#include "sema_internal.hpp"

#include <set>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang::sema_detail {

void Checker::components(const std::string& owner, const std::vector<Component>& list, bool robot) {
  const auto& specs = robot ? robot_schema() : world_schema();
  std::set<std::string> names;
  for (const auto& c : list) {
    if (!names.insert(c.name).second)
      sink_.error(c.range, fmt::format("'{}' already has a {} named '{}'", owner, robot ? "component" : "item", c.name));
    const ComponentSpec* spec = nullptr;
    for (const auto& s : specs)
      if (c.kind == s.kind) spec = &s;
    if (!spec) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + std::string(s.kind);
      sink_.error(c.range, fmt::format("unknown {} kind '{}' (known: {})", robot ? "component" : "world item", c.kind, known));
      continue;
    }
    if (robot) {
      bool type_ok = false;
      for (const auto& t : spec->types) type_ok = type_ok || t == c.type;
      if (!type_ok) {
        std::string known;
        for (const auto& t : spec->types) known += (known.empty() ? "" : ", ") + t;
        sink_.error(c.range, c.type.empty() ? fmt::format("{} '{}' needs a type: '{} {} : {}'", c.kind, c.name, c.kind, c.name, spec->types.front())
                                            : fmt::format("unknown {} type '{}' (known: {})", c.kind, c.type, known));
      }
    } else if (!c.type.empty()) {
      sink_.error(c.range, fmt::format("world item '{}' takes no type (': {}')", c.name, c.type));
    }
    std::set<std::string> seen;
    for (const auto& p : c.properties) {
      if (!seen.insert(p.key).second) {
        sink_.error(p.range, fmt::format("property '{}' is given twice", p.key));
        continue;
      }
      const PropertySpec* ps = nullptr;
      for (const auto& s : spec->properties)
        if (p.key == s.key) ps = &s;
      if (!ps) {
        std::string known;
        for (const auto& s : spec->properties) known += (known.empty() ? "" : ", ") + std::string(s.key);
        sink_.error(p.range, fmt::format("unknown property '{}' for {} (known: {})", p.key, c.kind, known));
        continue;
      }
      value(p.value, ps->type, fmt::format("property '{}' of {} '{}'", p.key, c.kind, c.name));
    }
    for (const auto& s : spec->properties)
      if (s.required && !seen.count(s.key))
        sink_.error(c.range, fmt::format("{} '{}' needs the property '{}' ({})", c.kind, c.name, s.key, describe(s.type)));
  }
}


}  // namespace wpca::lang::sema_detail
