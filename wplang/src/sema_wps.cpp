// WP groups (Table 2.2 orders, tags) and their annotations.
#include "sema_internal.hpp"

#include <set>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang::sema_detail {

// ----------------------------------------------------------------- WPs ----

void Checker::wp(const WpExpr& w) {
  for (const auto& g : w.groups) group(g);
}

void Checker::group(const WpGroup& g) {
  if (g.kind == GroupKind::Cyclic) {
    const std::string& d = g.digits;
    if (d.size() > 1 && d[0] == '0')
      sink_.error(g.range, fmt::format("'Z{}': the order of a cyclic group is written without leading zeros", d));
    else if (d == "0")
      sink_.error(g.range, "'Z0': the order of a cyclic group must be at least 1");
    else if (!cyclic_order(d))
      sink_.error(g.range, fmt::format("'Z{}': the order of a cyclic group must be at most {}", d, kMaxCyclicOrder));
  }
  if (!g.tag.empty()) {
    if (g.kind != GroupKind::Cyclic)
      sink_.error(g.range, fmt::format("the tag ':{}' applies only to cyclic groups (Z2:Ref, Zn:Rot)", g.tag));
    else if (g.tag != "Ref" && g.tag != "Rot")
      sink_.error(g.range, fmt::format("unknown tag ':{}': use ':Ref' (reflection) or ':Rot' (rotation)", g.tag));
    else if (g.tag == "Ref" && g.digits != "2")
      sink_.error(g.range, fmt::format("':Ref' (a reflection) needs Z2, not Z{}", g.digits));
  }
  if (g.kind == GroupKind::Product)
    for (const auto& f : g.factors) group(f);
  annotations(g);
}

struct AnnotationSpec {
  const char* key;
  PropertyType type;
};

std::vector<AnnotationSpec> annotation_specs(const WpGroup& g) {
  std::vector<AnnotationSpec> specs{{"p", PropertyType::Probability}, {"cpt", PropertyType::Probabilities2}};
  auto add = [&](std::initializer_list<AnnotationSpec> more) { specs.insert(specs.end(), more); };
  switch (g.kind) {
    case GroupKind::Identity: add({{"at", PropertyType::Point}, {"frame", PropertyType::Name}}); break;
    case GroupKind::Translation:
      add({{"dir", PropertyType::Direction}, {"to", PropertyType::Point}, {"step", PropertyType::PositiveLength}, {"range", PropertyType::LengthRange}});
      break;
    case GroupKind::Translation2:
      add({{"u", PropertyType::Direction}, {"v", PropertyType::Direction}, {"step", PropertyType::PositiveLength}, {"range", PropertyType::LengthRange}});
      break;
    case GroupKind::FiniteTranslation:
      add({{"dir", PropertyType::Direction}, {"step", PropertyType::PositiveLength}, {"count", PropertyType::Count}});
      break;
    case GroupKind::Rotation:
      add({{"center", PropertyType::Point}, {"radius", PropertyType::PositiveLength}, {"axis", PropertyType::Axis}, {"step", PropertyType::Angle}});
      break;
    case GroupKind::Cyclic:
      add({{"center", PropertyType::Point}, {"axis", PropertyType::Axis}});
      if (g.digits == "2") add({{"range", PropertyType::Range}, {"normal", PropertyType::Direction}});  // Z2 only
      break;
    case GroupKind::Product: break;
  }
  return specs;
}

void Checker::annotations(const WpGroup& g) {
  const auto specs = annotation_specs(g);
  std::set<std::string> seen;
  for (const auto& a : g.annotations) {
    if (!seen.insert(a.key).second) {
      sink_.error(a.range, fmt::format("annotation '{}' is given twice", a.key));
      continue;
    }
    const AnnotationSpec* spec = nullptr;
    for (const auto& s : specs)
      if (a.key == s.key) spec = &s;
    if (!spec) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + std::string(s.key);
      sink_.error(a.range, fmt::format("unknown annotation '{}' for {} (known: {})", a.key, group_symbol(g), known));
      continue;
    }
    value(a.value, spec->type, fmt::format("annotation '{}' of {}", a.key, group_symbol(g)));
  }
  if (g.find("dir") && g.find("to"))
    sink_.error(g.find("to")->range, "give R either 'dir' or 'to', not both ('to' sets the direction)");
}


}  // namespace wpca::lang::sema_detail
