// Scanner and parser: spellings, associativity, locations, recovery.
#include "test_util.hpp"
#include "wpca/wplang/printer.hpp"

namespace wpca::lang {
namespace {

using test::check;
using test::parse_wp;

TEST(Frontend, EverySpellingOfTheSquareIsTheSameWp) {
  const WpExpr ascii = parse_wp("e wr Z2 wr R wr Z4");
  for (const char* spelling : {"e ≀ Z₂ ≀ ℜ ≀ Z₄", "e \\ Z_2 \\ R \\ Z_4", "e≀Z2≀R≀Z4", "e wr Z_2 wr ℜ wr Z4"})
    EXPECT_EQ(parse_wp(spelling), ascii) << spelling;
  ASSERT_EQ(ascii.groups.size(), 4u);
  EXPECT_EQ(ascii.groups[3].kind, GroupKind::Cyclic);
  EXPECT_EQ(ascii.groups[3].digits, "4");
}

TEST(Frontend, EverySpellingOfR2AndO) {
  const WpExpr plane = parse_wp("e wr R2");
  for (const char* spelling : {"e ≀ ℜ²", "e wr R^2", "e wr [RxR]", "e wr [R x R]", "e wr [R×R]", "e ≀ [ℜ×ℜ]", "e wr R²"})
    EXPECT_EQ(parse_wp(spelling), plane) << spelling;
  const WpExpr circle = parse_wp("O");
  EXPECT_EQ(parse_wp("O(2)"), circle);
  EXPECT_EQ(parse_wp("O2"), circle);
  EXPECT_EQ(circle.groups[0].kind, GroupKind::Rotation);
}

TEST(Frontend, BracketedDirectProductKeepsItsFactors) {
  const WpExpr wp = parse_wp("e wr [Z2 x Z3] wr [RxZ2]");
  ASSERT_EQ(wp.groups.size(), 3u);
  ASSERT_EQ(wp.groups[1].kind, GroupKind::Product);
  ASSERT_EQ(wp.groups[1].factors.size(), 2u);
  EXPECT_EQ(wp.groups[1].factors[1].digits, "3");
  ASSERT_EQ(wp.groups[2].factors.size(), 2u);
  EXPECT_EQ(wp.groups[2].factors[0].kind, GroupKind::Translation);
  EXPECT_EQ(wp.groups[2].factors[1].digits, "2");
}

TEST(Frontend, WreathIsLeftAssociativeAndTheRightmostGroupIsTheRoot) {
  // (A wr B) wr C: the flat list keeps the order, the tree's root is C.
  const WpExpr wp = parse_wp("e wr Z2 wr Z3");
  EXPECT_EQ(print(wp), "e wr Z2 wr Z3");
  EXPECT_EQ(wp.groups.back().digits, "3");
}

TEST(Frontend, AnnotationsWithUnitsAndTags) {
  const WpExpr wp = parse_wp("e{at:(1, 2) m, frame: world} wr Z2:Ref{normal:(0,0,1)} wr O{radius: 50 cm}");
  const Annotation* at = wp.groups[0].find("at");
  ASSERT_NE(at, nullptr);
  EXPECT_EQ(at->value.kind, Value::Kind::Tuple);
  EXPECT_EQ(at->value.unit, Unit::Metre);
  EXPECT_EQ(wp.groups[1].tag, "Ref");
  const Annotation* radius = wp.groups[2].find("radius");
  ASSERT_NE(radius, nullptr);
  EXPECT_EQ(radius->value.unit, Unit::Centimetre);
  EXPECT_DOUBLE_EQ(*number_si(radius->value), 0.5);
}

TEST(Frontend, ColumnsCountCodePointsNotBytes) {
  // "≀" is three bytes; the stray '$' is the 7th code point on the line.
  auto c = check("shape s = e ≀ R $;\n");
  ASSERT_TRUE(c.sink.has_errors());
  const auto& d = c.sink.diagnostics().front();
  EXPECT_EQ(d.range.begin.line, 1);
  EXPECT_EQ(d.range.begin.column, 17);
  EXPECT_NE(c.rendered().find("test.wp:1:17: error: unexpected character '$'"), std::string::npos) << c.rendered();
}

TEST(Frontend, InvalidUtf8IsReportedWithItsLocation) {
  auto c = check("shape s = e;\nshape t = \xff R;\n");
  ASSERT_TRUE(c.sink.has_errors());
  EXPECT_NE(c.rendered().find("test.wp:2:11: error: invalid UTF-8 byte 0xFF"), std::string::npos) << c.rendered();
}

TEST(Frontend, ParserRecoversAndReportsSeveralErrors) {
  auto c = check("shape a = e wr ;\nshape b = e wr R;\nshape c = wr R;\nshape d = O;\n");
  EXPECT_GE(c.sink.error_count(), 2);
  ASSERT_TRUE(c.program.has_value());
  // The good declarations between the bad ones survive.
  std::vector<std::string> names;
  for (const auto& d : c.program->decls) names.push_back(d.name);
  EXPECT_EQ(names, (std::vector<std::string>{"b", "d"}));
}

TEST(Frontend, UnterminatedBlockIsAnError) {
  auto c = check("robot r {\n  base b : differential { axle: 0.2 m; }\n");
  EXPECT_TRUE(c.sink.has_errors());
  EXPECT_NE(c.rendered().find("unexpected end of file"), std::string::npos) << c.rendered();
}

TEST(Frontend, TokensCarryTheirText) {
  DiagnosticSink sink;
  SourceFile file{"t.wp", "Z₄ wr 1.5 m"};
  const auto tokens = tokenize(file, sink);
  ASSERT_EQ(tokens.size(), 5u);  // Zn wr number m end
  EXPECT_EQ(tokens[0].kind, "Zn");
  EXPECT_EQ(tokens[0].text, "Z₄");
  EXPECT_EQ(tokens[0].range.end.column, 3);
  EXPECT_EQ(tokens[2].kind, "number");
  EXPECT_EQ(tokens[4].kind, "end of file");
}

TEST(Frontend, Utf8ByteOrderMarkIsSkipped) {
  // A file saved with a BOM parses as without one, and columns start after it.
  auto c = check("\xEF\xBB\xBFshape s = e wr R;");
  EXPECT_FALSE(c.sink.has_errors()) << c.rendered();
  ASSERT_TRUE(c.program);
  ASSERT_EQ(c.program->decls.size(), 1u);
  EXPECT_EQ(c.program->decls[0].name_range.begin.column, 7);
  EXPECT_EQ(parse_wp("\xEF\xBB\xBF" "e wr Z4"), parse_wp("e wr Z4"));
  auto bad = check("\xEF\xBB\xBFshape $ = e;");
  EXPECT_NE(bad.rendered().find("test.wp:1:7: error: unexpected character '$'"), std::string::npos) << bad.rendered();
  EXPECT_NE(bad.rendered().find("\nshape $ = e;\n      ^\n"), std::string::npos) << bad.rendered();
}

TEST(Frontend, RotationSpellingsAllowSpaces) {
  const WpExpr circle = parse_wp("O");
  for (const char* spelling : {"O ( 2 )", "O(2 )", "O\t(2)", "O (2)"}) EXPECT_EQ(parse_wp(spelling), circle) << spelling;
}

TEST(Frontend, NumbersWithExponents) {
  const WpExpr wp = parse_wp("O{radius: 1e3 m, step: 2.5E-1 deg}");
  ASSERT_EQ(wp.groups[0].annotations.size(), 2u);
  EXPECT_EQ(wp.groups[0].annotations[0].value.number, 1000.0);
  EXPECT_EQ(wp.groups[0].annotations[0].value.unit, Unit::Metre);
  EXPECT_EQ(wp.groups[0].annotations[1].value.number, 0.25);
  EXPECT_EQ(parse_wp("T{count: 1e+2}").groups[0].annotations[0].value.number, 100.0);
}

TEST(Frontend, BadNumbersAndUnitsSayWhatIsWrong) {
  auto has = [](const std::string& text, const std::string& message) {
    auto c = check(text);
    EXPECT_NE(c.rendered().find(message), std::string::npos) << text << "\n" << c.rendered();
  };
  has("shape s = O{radius: 2 kg};", "test.wp:1:23: error: unknown unit 'kg' (lengths: m, cm, mm; angles: deg, rad)");
  has("shape s = O{radius: 0x10 m};", "hexadecimal numbers like '0x10' are not supported: write 16 in decimal");
  has("shape s = O{radius: 0b101 m};", "binary numbers like '0b101' are not supported: write 5 in decimal");
  has("shape s = O{radius: 1e400 m};", "number '1e400' is out of range");
  has("shape s = O{radius: 1e-400 m};", "number '1e-400' is out of range");
  has("shape s = O{radius: 1e m};", "malformed number '1e'");
  has("shape s = O{radius: 1e1000 m};", "the exponent has at most 3 digits");
  has("robot r { sensor k : depth { size: 512x424; } }", "write a size with spaces around 'x', like '512 x 424'");
  has("robot r { sensor k : depth { size: 512 x; } }", "a size needs two positive numbers, like '512 x 424'");
}

}  // namespace
}  // namespace wpca::lang
