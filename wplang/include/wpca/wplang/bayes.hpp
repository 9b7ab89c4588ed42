#pragma once
// The Bayesian network of a WP tree (§2.3): one binary node per tree node
// ("this symmetry / element is present"), each child conditioned on its
// parent. The tree is expanded down to the first continuous level (whose
// fibers are infinite: the thesis stops the cube at its planar faces).
// Default CPTs are the §2.3 cube statistics; annotations override them:
// `p` (the root's prior) and `cpt: (P(x | parent), P(x | not parent))`.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "wpca/wplang/ast.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::lang {

// §2.3: P(Z3) = 0.05; P(Z2 | Z3) = 0.8, P(Z2 | not Z3) = 0.3; P(face | Z2) = 0.95, P(face | not Z2) = 0.7.
inline constexpr double kDefaultRootPrior = 0.05;
inline constexpr double kDefaultFinitePresent = 0.8;
inline constexpr double kDefaultFiniteAbsent = 0.3;
inline constexpr double kDefaultLeafPresent = 0.95;
inline constexpr double kDefaultLeafAbsent = 0.7;
inline constexpr std::size_t kMaxNetworkNodes = 100'000;

struct BayesNode {
  std::string id;      // "1", "1.2", "1.2.1": child indices from the root
  std::string group;   // the group's symbol
  int parent = -1;     // index, -1 for the root
  std::vector<int> children;
  double prior = 0.0;            // root only
  double p_if_parent = 0.0;      // P(node | parent present)
  double p_if_not_parent = 0.0;  // P(node | parent absent)
};

class BayesNetwork {
 public:
  static Expected<BayesNetwork> from_wp(const WpExpr& wp);

  // Exact posteriors P(node = true | evidence) for every node (message passing
  // on the tree). Evidence maps node ids to observed values.
  [[nodiscard]] Expected<std::vector<double>> posteriors(const std::map<std::string, bool>& evidence) const;

  [[nodiscard]] const std::vector<BayesNode>& nodes() const { return nodes_; }
  [[nodiscard]] int find(const std::string& id) const;

  // The network, its CPTs and the posteriors as text.
  [[nodiscard]] std::string render(const std::map<std::string, bool>& evidence) const;

 private:
  std::vector<BayesNode> nodes_;
};

// "1=true,1.1.1=1,1.2=false" -> map; errors name the bad item.
[[nodiscard]] Expected<std::map<std::string, bool>> parse_evidence(const std::string& text);

}  // namespace wpca::lang
