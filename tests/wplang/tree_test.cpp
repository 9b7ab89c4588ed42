// WP trees (§2.3) and the Table 2.2 values.
#include "test_util.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::lang {
namespace {

using test::parse_wp;

TEST(Tree, SquareRootIsZ4WithFourCopiesOfTheSide) {
  const WpTree tree = WpTree::build(parse_wp("e wr Z2 wr R wr Z4"));
  ASSERT_EQ(tree.levels.size(), 4u);
  EXPECT_EQ(print(tree.levels[0].group), "Z4");
  EXPECT_EQ(tree.levels[0].order, (GroupOrder{GroupOrder::Kind::Finite, 4}));
  EXPECT_EQ(tree.levels[1].nodes, 4u);  // four copies of the fiber e wr Z2 wr R
  EXPECT_EQ(tree.levels[1].order.kind, GroupOrder::Kind::Infinite);  // R: one symbolic child, multiplicity inf
  EXPECT_FALSE(tree.levels[2].nodes.has_value());
}

TEST(Tree, MultiplicitiesOfFiniteTrees) {
  // e wr Z2 wr Z3: root Z3 with 3 children Z2, each with 2 children e.
  const WpTree tree = WpTree::build(parse_wp("e wr Z2 wr Z3"));
  EXPECT_EQ(tree.levels[0].nodes, 1u);
  EXPECT_EQ(tree.levels[1].nodes, 3u);
  EXPECT_EQ(tree.levels[2].nodes, 6u);
  EXPECT_EQ(group_order(parse_wp("[Z2 x Z3]").groups[0]), (GroupOrder{GroupOrder::Kind::Finite, 6}));
  EXPECT_EQ(group_order(parse_wp("[Z2 x R]").groups[0]).kind, GroupOrder::Kind::Infinite);
  EXPECT_EQ(group_order(parse_wp("T{count: 7}").groups[0]), (GroupOrder{GroupOrder::Kind::Finite, 7}));
  EXPECT_EQ(group_order(parse_wp("O").groups[0]).kind, GroupOrder::Kind::Infinite);
  EXPECT_EQ(group_order(parse_wp("e").groups[0]), (GroupOrder{GroupOrder::Kind::Finite, 1}));
}

TEST(Tree, NodeCountsSaturateInsteadOfOverflowing) {
  const WpTree tree = WpTree::build(parse_wp("e wr Z1000000 wr Z1000000 wr Z1000000 wr Z1000000"));
  ASSERT_TRUE(tree.levels.back().nodes.has_value());
  EXPECT_GT(*tree.levels.back().nodes, 1'000'000'000'000'000u);
}

TEST(Tree, Table22ValueOfTheSquare) {
  // v(W) := (prod_{|C|} F) x| C, applied from the innermost group out.
  EXPECT_EQ(WpTree::build(parse_wp("e wr Z2 wr R wr Z4")).value_string(), "(((e)^2 x| Z2)^inf x| R)^4 x| Z4");
  EXPECT_EQ(WpTree::build(parse_wp("e wr R2")).value_string(true), "(e)^∞ ⋊ ℜ²");
}

TEST(Tree, StringAndTreeConvertBothWays) {
  for (const char* text : {"O", "e wr Z2 wr R wr Z4", "e wr Z2 wr R2 wr Z2 wr Z3", "e wr [R x Z2] wr Z3"}) {
    const WpExpr wp = parse_wp(text);
    EXPECT_EQ(WpTree::build(wp).to_wp(), wp) << text;
  }
}

}  // namespace
}  // namespace wpca::lang
