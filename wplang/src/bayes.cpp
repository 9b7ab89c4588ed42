#include "wpca/wplang/bayes.hpp"

#include <array>
#include <sstream>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::lang {

namespace {
std::optional<std::pair<double, double>> cpt_annotation(const WpGroup& g) {
  const Annotation* a = g.find("cpt");
  if (!a || a->value.kind != Value::Kind::Tuple || a->value.items.size() != 2) return std::nullopt;
  return std::make_pair(a->value.items[0].number, a->value.items[1].number);
}
}  // namespace

Expected<BayesNetwork> BayesNetwork::from_wp(const WpExpr& wp) {
  const WpTree tree = WpTree::build(wp);
  BayesNetwork net;
  if (tree.levels.empty()) return Error{ErrorCode::Invalid, "an empty WP has no Bayesian network", to_location(wp.range)};
  std::vector<int> frontier;
  for (std::size_t level = 0; level < tree.levels.size(); ++level) {
    const WpTree::Level& l = tree.levels[level];
    const bool is_root = level == 0;
    const bool finite = l.order.finite();
    double present = finite ? kDefaultFinitePresent : kDefaultLeafPresent;
    double absent = finite ? kDefaultFiniteAbsent : kDefaultLeafAbsent;
    if (auto c = cpt_annotation(l.group)) std::tie(present, absent) = *c;
    // The deepest expanded level is the first continuous one, or the last.
    const bool last = !finite || level + 1 == tree.levels.size();
    if (last && finite && !is_root) std::tie(present, absent) = cpt_annotation(l.group).value_or(std::make_pair(kDefaultLeafPresent, kDefaultLeafAbsent));
    std::vector<int> next;
    auto add = [&](int parent, std::string id) {
      BayesNode node;
      node.id = std::move(id);
      node.group = group_symbol(l.group);
      node.parent = parent;
      if (is_root) {
        const Annotation* p = l.group.find("p");
        node.prior = p && p->value.kind == Value::Kind::Number ? p->value.number : kDefaultRootPrior;
      } else {
        node.p_if_parent = present;
        node.p_if_not_parent = absent;
      }
      net.nodes_.push_back(std::move(node));
      const int index = static_cast<int>(net.nodes_.size()) - 1;
      if (parent >= 0) net.nodes_[static_cast<std::size_t>(parent)].children.push_back(index);
      next.push_back(index);
    };
    if (is_root) {
      add(-1, "1");
    } else {
      const GroupOrder& parent_order = tree.levels[level - 1].order;
      if (!parent_order.finite())
        break;
      if (static_cast<double>(frontier.size()) * static_cast<double>(parent_order.value) + static_cast<double>(net.nodes_.size()) >
          static_cast<double>(kMaxNetworkNodes))
        return Error{ErrorCode::Unsupported, fmt::format("the Bayesian network of this WP would have more than {} nodes", kMaxNetworkNodes), to_location(wp.range)};
      for (int parent : frontier)
        for (std::uint64_t k = 1; k <= parent_order.value; ++k)
          add(parent, fmt::format("{}.{}", net.nodes_[static_cast<std::size_t>(parent)].id, k));
    }
    frontier = std::move(next);
    if (!finite) break;  // its children are infinitely many: stop here
  }
  return net;
}

int BayesNetwork::find(const std::string& id) const {
  for (std::size_t i = 0; i < nodes_.size(); ++i)
    if (nodes_[i].id == id) return static_cast<int>(i);
  return -1;
}

Expected<std::vector<double>> BayesNetwork::posteriors(const std::map<std::string, bool>& evidence) const {
  const std::size_t n = nodes_.size();
  // Evidence likelihood per node: (P(e | x = false), P(e | x = true)).
  std::vector<std::array<double, 2>> observed(n, {1.0, 1.0});
  for (const auto& [id, value] : evidence) {
    const int i = find(id);
    if (i < 0) return Error{ErrorCode::NotFound, fmt::format("evidence names node '{}', which this network does not have", id)};
    observed[static_cast<std::size_t>(i)] = value ? std::array<double, 2>{0.0, 1.0} : std::array<double, 2>{1.0, 0.0};
  }
  auto cpt = [&](std::size_t child, int parent_value, int child_value) {
    const double p = parent_value ? nodes_[child].p_if_parent : nodes_[child].p_if_not_parent;
    return child_value ? p : 1.0 - p;
  };
  // Nodes are stored parents before children, so one backward sweep computes
  // the upward messages and one forward sweep the downward ones.
  std::vector<std::array<double, 2>> lambda(n), to_parent(n), pi(n);
  for (std::size_t k = n; k-- > 0;) {
    lambda[k] = observed[k];
    for (int c : nodes_[k].children)
      for (int x = 0; x < 2; ++x) lambda[k][static_cast<std::size_t>(x)] *= to_parent[static_cast<std::size_t>(c)][static_cast<std::size_t>(x)];
    if (nodes_[k].parent >= 0)
      for (int x = 0; x < 2; ++x)
        to_parent[k][static_cast<std::size_t>(x)] = cpt(k, x, 0) * lambda[k][0] + cpt(k, x, 1) * lambda[k][1];
  }
  // The product of a parent's other children's messages, from prefix and
  // suffix products over its children: linear in the children (a Z99999
  // node has 99,999 of them; the product over siblings per child was quadratic).
  std::vector<std::array<double, 2>> others(n, {1.0, 1.0});
  for (std::size_t p = 0; p < n; ++p) {
    const auto& children = nodes_[p].children;
    std::array<double, 2> prefix{1.0, 1.0};
    for (int c : children) {
      others[static_cast<std::size_t>(c)] = prefix;
      for (std::size_t x = 0; x < 2; ++x) prefix[x] *= to_parent[static_cast<std::size_t>(c)][x];
    }
    std::array<double, 2> suffix{1.0, 1.0};
    for (auto it = children.rbegin(); it != children.rend(); ++it) {
      for (std::size_t x = 0; x < 2; ++x) others[static_cast<std::size_t>(*it)][x] *= suffix[x];
      for (std::size_t x = 0; x < 2; ++x) suffix[x] *= to_parent[static_cast<std::size_t>(*it)][x];
    }
  }
  std::vector<double> result(n);
  for (std::size_t k = 0; k < n; ++k) {
    const int parent = nodes_[k].parent;
    if (parent < 0) {
      pi[k] = {1.0 - nodes_[k].prior, nodes_[k].prior};
    } else {
      const auto p = static_cast<std::size_t>(parent);
      // The parent's belief without this child's own message.
      std::array<double, 2> rest{};
      for (std::size_t xs = 0; xs < 2; ++xs) rest[xs] = pi[p][xs] * observed[p][xs] * others[k][xs];
      for (int y = 0; y < 2; ++y) pi[k][static_cast<std::size_t>(y)] = cpt(k, 0, y) * rest[0] + cpt(k, 1, y) * rest[1];
    }
    const double f = pi[k][0] * lambda[k][0], t = pi[k][1] * lambda[k][1];
    if (f + t <= 0.0) return Error{ErrorCode::Invalid, "the evidence is impossible under this network's CPTs"};
    result[k] = t / (f + t);
  }
  return result;
}

std::string BayesNetwork::render(const std::map<std::string, bool>& evidence) const {
  std::string out = fmt::format("bayesian network: {} node{}\n", nodes_.size(), nodes_.size() == 1 ? "" : "s");
  out += "node        group  parent      CPT\n";
  for (const auto& node : nodes_) {
    const std::string cpt = node.parent < 0 ? fmt::format("P(true) = {:.4f}", node.prior)
                                            : fmt::format("P(true | parent) = {:.4f}, P(true | not parent) = {:.4f}", node.p_if_parent,
                                                          node.p_if_not_parent);
    out += fmt::format("{:<11} {:<6} {:<11} {}\n", node.id, node.group,
                       node.parent < 0 ? "-" : nodes_[static_cast<std::size_t>(node.parent)].id, cpt);
  }
  std::string given;
  for (const auto& [id, value] : evidence) given += fmt::format("{}{}={}", given.empty() ? "" : ", ", id, value ? "true" : "false");
  out += fmt::format("posteriors ({}):\n", given.empty() ? "no evidence" : "evidence " + given);
  const auto post = posteriors(evidence);
  if (!post) return out + "  " + post.error().message + "\n";
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto it = evidence.find(nodes_[i].id);
    out += fmt::format("{:<11} {:<6} P(true) = {:.4f}{}\n", nodes_[i].id, nodes_[i].group, (*post)[i], it != evidence.end() ? "  (observed)" : "");
  }
  return out;
}

Expected<std::map<std::string, bool>> parse_evidence(const std::string& text) {
  std::map<std::string, bool> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t"));
      s.erase(s.find_last_not_of(" \t") + 1);
      return s;
    };
    item = trim(item);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) return Error{ErrorCode::Parse, fmt::format("evidence item '{}' needs the form NODE=true or NODE=false", item)};
    const std::string id = trim(item.substr(0, eq));
    const std::string value = trim(item.substr(eq + 1));
    if (out.count(id)) return Error{ErrorCode::Invalid, fmt::format("evidence names node '{}' twice", id)};
    if (value == "true" || value == "1") out[id] = true;
    else if (value == "false" || value == "0") out[id] = false;
    else return Error{ErrorCode::Invalid, fmt::format("evidence item '{}': the value must be true or false", item)};
  }
  return out;
}

}  // namespace wpca::lang
