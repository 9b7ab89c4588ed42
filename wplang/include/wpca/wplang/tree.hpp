#pragma once
// The WP tree of §2.3: the rightmost group is the root; its children are the
// |C| copies of the fiber (one symbolic child of multiplicity ∞ for R, R2, O).
// All copies of a fiber have the same structure, so the tree is stored folded:
// one level per group, root first, each with its order (= the number of
// children of every node on that level).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wpca/wplang/ast.hpp"

namespace wpca::lang {

struct GroupOrder {
  enum class Kind { Finite, Infinite, Unknown };  // Unknown: T without a count
  Kind kind = Kind::Finite;
  std::uint64_t value = 1;
  [[nodiscard]] bool finite() const { return kind == Kind::Finite; }
  [[nodiscard]] std::string to_string() const;
  bool operator==(const GroupOrder&) const = default;
};

// |G| of one group (Table 2.2: v(C) is the specific group; Zn has order n).
[[nodiscard]] GroupOrder group_order(const WpGroup& group);

struct WpTree {
  struct Level {
    WpGroup group;
    GroupOrder order;
    std::optional<std::uint64_t> nodes;  // nodes on this level; empty when infinite
  };
  std::vector<Level> levels;  // root first

  static WpTree build(const WpExpr& wp);
  // Table 2.2 value of the whole WP: v(W) = (prod_{|C|} v(F)) ⋊ C.
  [[nodiscard]] std::string value_string(bool unicode = false) const;
  // A text picture of the folded tree, with multiplicities.
  [[nodiscard]] std::string render(bool unicode = false) const;
  // Rebuild the WP from the tree: the string and tree forms convert both ways.
  [[nodiscard]] WpExpr to_wp() const;
};

}  // namespace wpca::lang
