// Bayesian WP trees: the §2.3 cube numbers, exactly.
#include "test_util.hpp"
#include "wpca/wplang/bayes.hpp"

namespace wpca::lang {
namespace {

using test::parse_wp;

TEST(Bayes, CubeNetworkHasThePlanarFacesAsLeaves) {
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R2 wr Z2 wr Z3"));
  ASSERT_TRUE(net);
  ASSERT_EQ(net->nodes().size(), 10u);  // Z3, 3 x Z2, 6 faces
  EXPECT_EQ(net->nodes()[0].group, "Z3");
  EXPECT_DOUBLE_EQ(net->nodes()[0].prior, 0.05);
  EXPECT_EQ(net->nodes()[net->find("1.2.1")].group, "R2");
}

TEST(Bayes, FaceProbabilityWithNoEvidence) {
  // P(Z2) = 0.05*0.8 + 0.95*0.3 = 0.325; P(face) = 0.325*0.95 + 0.675*0.7 = 0.78125.
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R2 wr Z2 wr Z3"));
  auto post = net->posteriors({});
  ASSERT_TRUE(post);
  EXPECT_NEAR((*post)[net->find("1.1")], 0.325, 1e-12);
  EXPECT_NEAR((*post)[net->find("1.3.2")], 0.78125, 1e-12);
}

TEST(Bayes, UnseenFaceWithThreeFacesSeenAndZ3Asserted) {
  // P(Z2 | Z3, face) = 0.76 / 0.90; P(unseen face) = 0.8444*0.95 + 0.1556*0.7 = 0.9111 (§2.3: 91 %).
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R2 wr Z2 wr Z3"));
  auto post = net->posteriors({{"1", true}, {"1.1.1", true}, {"1.2.1", true}, {"1.3.1", true}});
  ASSERT_TRUE(post);
  const double z2 = 0.76 / 0.90;
  EXPECT_NEAR((*post)[net->find("1.2")], z2, 1e-12);
  EXPECT_NEAR((*post)[net->find("1.2.2")], z2 * 0.95 + (1 - z2) * 0.7, 1e-12);
  EXPECT_NEAR((*post)[net->find("1.2.2")], 0.9111, 1e-4);
}

TEST(Bayes, EvidenceFlowsUpToTheRoot) {
  // Seeing faces raises P(Z3) above its 5 % prior; compare with brute-force enumeration.
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R2 wr Z2 wr Z3"));
  const std::map<std::string, bool> evidence{{"1.1.1", true}, {"1.1.2", true}, {"1.2.1", true}};
  auto post = net->posteriors(evidence);
  ASSERT_TRUE(post);
  const auto& nodes = net->nodes();
  double joint_true = 0, joint_all = 0;
  for (unsigned mask = 0; mask < (1u << nodes.size()); ++mask) {
    double p = 1;
    bool consistent = true;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const bool x = mask >> i & 1u;
      const auto it = evidence.find(nodes[i].id);
      if (it != evidence.end() && it->second != x) consistent = false;
      const double pt = nodes[i].parent < 0 ? nodes[i].prior
                        : (mask >> nodes[i].parent & 1u) ? nodes[i].p_if_parent : nodes[i].p_if_not_parent;
      p *= x ? pt : 1 - pt;
    }
    if (!consistent) continue;
    joint_all += p;
    if (mask & 1u) joint_true += p;
  }
  EXPECT_NEAR((*post)[0], joint_true / joint_all, 1e-12);
  EXPECT_GT((*post)[0], 0.05);
}

TEST(Bayes, AnnotationsOverrideTheDefaultCpts) {
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R{cpt:(0.5, 0.25)} wr Z4{p: 0.5}"));
  ASSERT_TRUE(net);
  ASSERT_EQ(net->nodes().size(), 5u);
  auto post = net->posteriors({});
  EXPECT_NEAR((*post)[net->find("1.4")], 0.5 * 0.5 + 0.5 * 0.25, 1e-12);
}

TEST(Bayes, BadEvidenceIsAnError) {
  auto net = BayesNetwork::from_wp(parse_wp("e wr Z2 wr R wr Z4"));
  EXPECT_FALSE(net->posteriors({{"9.9", true}}));
  EXPECT_FALSE(parse_evidence("1=maybe"));
  EXPECT_FALSE(parse_evidence("1"));
  auto ok = parse_evidence("1=true, 1.2=0");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->size(), 2u);
}


TEST(Bayes, AWideNodeIsLinearAndItsChildrenAgree) {
  // A fuzz-found hang (e wr Z99999): each child's message used to take the
  // product over all its siblings. Now prefix and suffix products. With the
  // first two children of the wide node seen present and its last child seen
  // absent, the parent R and every other child C follow in closed form
  // (unobserved siblings sum out): with prior pi and CPT a = P(C | R),
  // b = P(C | not R),
  //   P(R | e) = pi a^2 (1 - a) / (pi a^2 (1 - a) + (1 - pi) b^2 (1 - b)),
  //   P(C | e) = P(R | e) a + (1 - P(R | e)) b,
  // whatever the number of siblings: a child of a four-child node with the
  // same evidence has the same posterior.
  auto wide = BayesNetwork::from_wp(parse_wp("e wr Z2 wr Z20000"));
  ASSERT_TRUE(wide) << wide.error().message;
  auto small = BayesNetwork::from_wp(parse_wp("e wr Z2 wr Z4"));
  ASSERT_TRUE(small) << small.error().message;

  struct Want {
    double parent, sibling;
  };
  auto closed_form = [](const BayesNode& parent, const BayesNode& child) {
    const double pi = parent.prior, a = child.p_if_parent, b = child.p_if_not_parent;
    const double r = pi * a * a * (1 - a) / (pi * a * a * (1 - a) + (1 - pi) * b * b * (1 - b));
    return Want{r, r * a + (1 - r) * b};
  };
  // The wide node's children: the first two seen present, the last seen
  // absent, and three unobserved ones (the third, the middle, the second to last).
  const auto& nodes = wide->nodes();
  ASSERT_EQ(nodes[0].children.size(), 20000u);
  const auto& children = nodes[0].children;
  const auto child = [&](std::size_t k) -> const BayesNode& { return nodes[static_cast<std::size_t>(children[k])]; };
  auto post = wide->posteriors({{child(0).id, true}, {child(1).id, true}, {child(19999).id, false}});
  ASSERT_TRUE(post) << post.error().message;
  const Want want = closed_form(nodes[0], child(2));
  EXPECT_NEAR((*post)[0], want.parent, 1e-12);
  for (const std::size_t k : {std::size_t{2}, std::size_t{10000}, std::size_t{19998}}) {
    EXPECT_EQ(child(k).p_if_parent, child(2).p_if_parent);
    EXPECT_EQ(child(k).p_if_not_parent, child(2).p_if_not_parent);
    EXPECT_NEAR((*post)[static_cast<std::size_t>(children[k])], want.sibling, 1e-12) << "child " << child(k).id;
  }
  EXPECT_EQ((*post)[static_cast<std::size_t>(children[0])], 1.0);
  EXPECT_EQ((*post)[static_cast<std::size_t>(children[1])], 1.0);
  EXPECT_EQ((*post)[static_cast<std::size_t>(children[19999])], 0.0);
  // The evidence moved them: not the prior's values.
  auto prior = wide->posteriors({});
  ASSERT_TRUE(prior);
  EXPECT_GT(std::abs((*prior)[static_cast<std::size_t>(children[10000])] - want.sibling), 0.01);

  // The four-child node: 1.1 and 1.2 present, 1.4 absent; 1.3 as the wide node's middle child.
  auto few = small->posteriors({{"1.1", true}, {"1.2", true}, {"1.4", false}});
  ASSERT_TRUE(few) << few.error().message;
  const auto& small_nodes = small->nodes();
  const auto third = static_cast<std::size_t>(small->find("1.3"));
  const Want small_want = closed_form(small_nodes[0], small_nodes[third]);
  EXPECT_NEAR((*few)[0], small_want.parent, 1e-12);
  EXPECT_NEAR((*few)[third], small_want.sibling, 1e-12);
  EXPECT_NEAR((*few)[third], (*post)[static_cast<std::size_t>(children[10000])], 1e-12);
}

}  // namespace
}  // namespace wpca::lang
