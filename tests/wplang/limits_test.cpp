// Inputs that used to crash or hang the compiler (stack overflow, quadratic
// time or output): each is handled, linearly, or refused with a diagnostic.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "test_util.hpp"
#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/loader.hpp"
#include "wpca/wplang/plan_ir.hpp"
#include "wpca/wplang/printer.hpp"

namespace wpca::lang {
namespace {

std::string repeat(const std::string& item, const std::string& separator, int n) {
  std::string out;
  out.reserve((item.size() + separator.size()) * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out += (i ? separator : "") + item;
  return out;
}

CompileResult run(const std::string& text, Emit emit = Emit::Check, bool expression = false) {
  CompileOptions o;
  o.emit = emit;
  o.skills = &test::skills();
  return compile(SourceFile{"limits.wp", text}, o, expression);
}

TEST(Limits, ThirtyThousandNotsAreADiagnosticNotACrash) {
  const auto r = run("plan p { when " + repeat("not", " ", 30000) + " localized(); start: -> done; }");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.diagnostics.find("condition nested more than 200 deep"), std::string::npos) << r.diagnostics.substr(0, 500);
  // Reported once, not once per level.
  EXPECT_EQ(r.diagnostics.find("nested more than", r.diagnostics.find("nested more than") + 1), std::string::npos);
}

TEST(Limits, ModerateNotNestingIsFine) {
  const auto r = run("plan p { when " + repeat("not", " ", 100) + " localized(); start: -> done; }");
  EXPECT_EQ(r.exit_code, 0) << r.diagnostics;
}

TEST(Limits, LongAndOrChainsAreFlat) {
  constexpr int kTerms = 30000;
  const std::string ands = repeat("localized()", " and ", kTerms);
  const std::string ors = repeat("floor_found()", " or ", kTerms);
  const std::string areas = repeat("area > 1", " and ", kTerms);
  const std::string text = "plan p { when " + ands + "; start: if " + ors + " -> done else -> done; }\n" +
                           "goal g priority 1 achieve p when " + ors + ";\n" + "query q = e wr R2 where " + areas + ";\n";
  auto c = test::check(text);
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered().substr(0, 500);
  const auto& plan = std::get<PlanDecl>(c.program->decls[0].body);
  ASSERT_TRUE(plan.when);
  EXPECT_EQ(plan.when->kind, Expr::Kind::And);
  EXPECT_EQ(plan.when->args.size(), static_cast<std::size_t>(kTerms));
  EXPECT_EQ(plan.when->depth, 2u);
  // Every back end that walks conditions copes: the printer, the plan IR, the query IR.
  const std::string printed = print(*c.program);
  DiagnosticSink sink;
  SourceFile again{"again.wp", printed};
  auto reparsed = parse_program(again, sink);
  ASSERT_TRUE(reparsed);
  EXPECT_EQ(*reparsed, *c.program);
  const PlanProgram ir = lower_plans(*c.program, test::skills(), {}, sink);
  EXPECT_EQ(ir.plans.at(0).when->operands.size(), static_cast<std::size_t>(kTerms));
  EXPECT_EQ(ir.goals.at(0).when->operands.size(), static_cast<std::size_t>(kTerms));
  EXPECT_EQ(query_ir(*c.program)["queries"][0]["constraints"].size(), static_cast<std::size_t>(kTerms));
  EXPECT_FALSE(to_json(ir).dump().empty());
}

TEST(Limits, ElseIfChainsKeepTheirOrder) {
  constexpr int kBranches = 30000;
  std::string text = "plan p { start: ";
  for (int i = 0; i < kBranches; ++i) text += "if localized() -> s" + std::to_string(i) + " else ";
  text += "-> done;\n";
  for (int i = 0; i < kBranches; ++i) text += " s" + std::to_string(i) + ": -> done;\n";
  text += "}\n";
  auto c = test::check(text);
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered().substr(0, 500);
  const auto& start = std::get<PlanDecl>(c.program->decls[0].body).states.at(0);
  ASSERT_EQ(start.guards.size(), static_cast<std::size_t>(kBranches));
  EXPECT_EQ(start.guards.front().branch.target, "s0");
  EXPECT_EQ(start.guards.back().branch.target, "s" + std::to_string(kBranches - 1));
}

TEST(Limits, DeepWpTreesPrintLinearly) {
  constexpr int kGroups = 8000;
  const auto r = run("e" + repeat(" wr Z2", "", kGroups), Emit::Tree, true);
  ASSERT_EQ(r.exit_code, 0) << r.diagnostics;
  // Each level is one line of bounded width (it was 128 MB when indentation grew with depth).
  EXPECT_LT(r.output.size(), static_cast<std::size_t>(kGroups) * 200);
  EXPECT_NE(r.output.find("[level 7999]"), std::string::npos);
}

TEST(Limits, InputOverSixteenMebibytesIsRefused) {
  const std::string big(kMaxSourceBytes + 1, ' ');
  for (bool expression : {false, true}) {
    const auto r = run(big, Emit::Check, expression);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.diagnostics.find("limited to 16 MiB"), std::string::npos) << r.diagnostics;
  }
}

TEST(Limits, ReadSourceRefusesDirectories) {
  const auto text = read_source(WPCA_SOURCE_DIR);
  ASSERT_FALSE(text);
  EXPECT_NE(text.error().message.find("is a directory"), std::string::npos) << text.error().message;
}

TEST(Limits, DiagnosticsOnALongLineShowAWindowOfIt) {
  // 50,000 unknown skills on one 900 kB line: the 50 shown diagnostics used to
  // print the whole line each (45 MB, seconds); now a window around the caret.
  const auto r = run("plan p { start: " + repeat("if a -> done else", " ", 50000) + " -> done; }");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_LT(r.diagnostics.size(), std::size_t{40000}) << r.diagnostics.substr(0, 500);
  // The first error is near the start: shown from column 1, clipped after.
  const std::string first = "limits.wp:1:20: error: unknown skill 'a' (not in the skill manifest)\n"
                            "plan p { start: if a -> done else if a";
  ASSERT_EQ(r.diagnostics.substr(0, first.size()), first) << r.diagnostics.substr(0, 500);
  const std::size_t line_end = r.diagnostics.find('\n', first.size());
  const std::string shown = r.diagnostics.substr(first.size() - 38, line_end - (first.size() - 38));
  EXPECT_EQ(shown.substr(shown.size() - 3), "...");
  const std::size_t marker_end = r.diagnostics.find('\n', line_end + 1);
  EXPECT_EQ(r.diagnostics.substr(line_end + 1, marker_end - line_end - 1), std::string(19, ' ') + "^");
  // A later error is shown with the columns before it elided, its caret under it.
  const std::size_t later = r.diagnostics.find("limits.wp:1:" + std::to_string(20 + 18 * 10) + ":");
  ASSERT_NE(later, std::string::npos) << r.diagnostics.substr(0, 2000);
  const std::size_t text_begin = r.diagnostics.find('\n', later) + 1;
  const std::size_t text_end = r.diagnostics.find('\n', text_begin);
  const std::string text = r.diagnostics.substr(text_begin, text_end - text_begin);
  const std::string caret = r.diagnostics.substr(text_end + 1, r.diagnostics.find('\n', text_end + 1) - text_end - 1);
  EXPECT_EQ(text.substr(0, 3), "...");
  ASSERT_EQ(caret.size(), 3u + 80u + 1u) << caret;
  EXPECT_EQ(text.substr(caret.size() - 1, 1), "a") << text;
  // Short lines are shown whole, as before.
  const auto s = run("plan p { start: if a -> done else -> done; }");
  EXPECT_NE(s.diagnostics.find("\nplan p { start: if a -> done else -> done; }\n                   ^\n"), std::string::npos) << s.diagnostics;
}

TEST(Limits, ReadSourceOfAnEndlessDeviceEnds) {
  // /dev/zero has no size and never ends: reading stops one byte past the limit.
  const auto text = read_source("/dev/zero");
  ASSERT_FALSE(text);
  EXPECT_NE(text.error().message.find("larger than 16 MiB"), std::string::npos) << text.error().message;
}

TEST(Limits, ReadSourceReadsAFileWhole) {
  // Larger than one read chunk, not a multiple of it.
  const std::string path = ::testing::TempDir() + "wpca_limits_read_source.wp";
  std::string text;
  for (int i = 0; i < 20000; ++i) text += "shape s" + std::to_string(i) + " = e;\n";
  std::ofstream(path, std::ios::binary) << text;
  const auto read = read_source(path);
  std::remove(path.c_str());
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(*read, text);
}

}  // namespace
}  // namespace wpca::lang
