#include "wpca/wplang/tree.hpp"

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

std::string GroupOrder::to_string() const {
  switch (kind) {
    case Kind::Finite: return std::to_string(value);
    case Kind::Infinite: return "inf";
    case Kind::Unknown: return "n";
  }
  return "?";
}

namespace {
constexpr std::uint64_t kSaturated = std::uint64_t{1} << 62;

std::uint64_t saturating_multiply(std::uint64_t a, std::uint64_t b) {
  if (a == 0 || b == 0) return 0;
  if (a > kSaturated / b) return kSaturated;
  return a * b;
}
}  // namespace

GroupOrder group_order(const WpGroup& g) {
  switch (g.kind) {
    case GroupKind::Identity: return {GroupOrder::Kind::Finite, 1};
    case GroupKind::Translation:
    case GroupKind::Translation2:
    case GroupKind::Rotation: return {GroupOrder::Kind::Infinite, 0};
    case GroupKind::Cyclic: {
      const auto n = cyclic_order(g.digits);
      return n ? GroupOrder{GroupOrder::Kind::Finite, *n} : GroupOrder{GroupOrder::Kind::Unknown, 0};
    }
    case GroupKind::FiniteTranslation: {
      const Annotation* count = g.find("count");
      if (count && count->value.kind == Value::Kind::Number && count->value.number >= 1)
        return {GroupOrder::Kind::Finite, static_cast<std::uint64_t>(count->value.number)};
      return {GroupOrder::Kind::Unknown, 0};
    }
    case GroupKind::Product: {
      GroupOrder total{GroupOrder::Kind::Finite, 1};
      for (const auto& f : g.factors) {
        const GroupOrder o = group_order(f);
        if (o.kind == GroupOrder::Kind::Infinite) return o;
        if (o.kind == GroupOrder::Kind::Unknown) total.kind = GroupOrder::Kind::Unknown;
        total.value = saturating_multiply(total.value, o.value);
      }
      return total;
    }
  }
  return {};
}

WpTree WpTree::build(const WpExpr& wp) {
  WpTree tree;
  std::optional<std::uint64_t> nodes = 1;
  for (auto it = wp.groups.rbegin(); it != wp.groups.rend(); ++it) {
    Level level{*it, group_order(*it), nodes};
    if (nodes && level.order.finite())
      nodes = saturating_multiply(*nodes, level.order.value);
    else
      nodes.reset();
    tree.levels.push_back(std::move(level));
  }
  return tree;
}

namespace {
std::string order_symbol(const GroupOrder& o, bool unicode) {
  if (o.kind == GroupOrder::Kind::Infinite) return unicode ? "∞" : "inf";
  return o.to_string();
}
}  // namespace

std::string WpTree::value_string(bool unicode) const {
  const Spelling s = unicode ? Spelling::Unicode : Spelling::Ascii;
  if (levels.empty()) return "";
  // Innermost group first: v = sym(g0); then v = (v)^|g_k| ⋊ g_k. Built left
  // to right (all the opening parentheses first) so it stays linear in size.
  std::string v(levels.size() - 1, '(');
  v += group_symbol(levels.back().group, s);
  for (std::size_t k = levels.size() - 1; k-- > 0;) {
    const Level& l = levels[k];
    v += fmt::format(")^{} {} {}", order_symbol(l.order, unicode), unicode ? "⋊" : "x|", group_symbol(l.group, s));
  }
  return v;
}

std::string WpTree::render(bool unicode) const {
  const Spelling s = unicode ? Spelling::Unicode : Spelling::Ascii;
  std::string out;
  std::string copies;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const Level& l = levels[k];
    const std::string nodes = l.nodes ? (*l.nodes >= kSaturated ? std::string("more than 4.6e18 nodes")
                                                                 : fmt::format("{} node{}", *l.nodes, *l.nodes == 1 ? "" : "s"))
                                      : std::string(unicode ? "∞ nodes" : "inf nodes");
    // Indentation stops growing after kMaxIndent levels (the output stays
    // linear in the number of groups); deeper levels are numbered instead.
    constexpr std::size_t kMaxIndent = 16;
    const std::string indent = k == 0          ? ""
                               : k <= kMaxIndent ? std::string(4 * (k - 1), ' ') + "`-- "
                                                 : std::string(4 * (kMaxIndent - 1), ' ') + fmt::format("`-- [level {}] ", k);
    out += fmt::format("{}{}{}  |G|={}  ({})\n", indent, copies, print(l.group, s), order_symbol(l.order, unicode), nodes);
    copies = fmt::format("{} x ", order_symbol(l.order, unicode));
  }
  return out;
}

WpExpr WpTree::to_wp() const {
  WpExpr wp;
  for (auto it = levels.rbegin(); it != levels.rend(); ++it) wp.groups.push_back(it->group);
  return wp;
}

}  // namespace wpca::lang
