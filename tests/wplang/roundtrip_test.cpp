// parse(print(x)) == x: over seeded random programs, every golden input and
// every example, in both spellings.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "test_util.hpp"
#include "wpca/wplang/printer.hpp"

namespace wpca::lang {
namespace {

class RandomProgram {
 public:
  explicit RandomProgram(std::uint32_t seed) : rng_(seed) {}

  Program program() {
    Program p;
    const int n = pick(1, 6);
    for (int i = 0; i < n; ++i) p.decls.push_back(decl(i));
    return p;
  }

 private:
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin() { return pick(0, 1) == 1; }
  std::string name() {
    static const char* names[] = {"a", "wall", "corner_1", "floor_plane", "k9", "symmbot", "xy", "Table_2"};
    return names[pick(0, 7)];
  }

  Value number(bool allow_unit = true) {
    Value v;
    v.kind = Value::Kind::Number;
    v.number = pick(-100000, 100000) / 1000.0;
    if (allow_unit && coin()) v.unit = static_cast<Unit>(pick(1, 5));
    return v;
  }

  Value simple(int depth) {
    Value v;
    switch (pick(0, depth > 2 ? 3 : 9)) {
      case 0: return number();
      case 1: v.kind = Value::Kind::Bool; v.flag = coin(); return v;
      case 2: v.kind = Value::Kind::Inf; return v;
      case 3: v.kind = Value::Kind::String; v.text = coin() ? "plain" : "q\"uo\\te\nd"; return v;
      case 4: v.kind = Value::Kind::Name; v.text = coin() ? name() : name() + "." + name(); return v;
      case 5:
      case 6:
        v.kind = coin() ? Value::Kind::Tuple : Value::Kind::List;
        for (int i = pick(v.kind == Value::Kind::Tuple ? 1 : 0, 3); i > 0; --i) v.items.push_back(value(depth + 1, false));
        if (coin()) v.unit = static_cast<Unit>(pick(1, 5));
        return v;
      default:
        v.kind = Value::Kind::Call;
        v.text = name();
        for (int i = pick(0, 2); i > 0; --i) v.items.push_back(value(depth + 1, false));
        return v;
    }
  }

  // `a op b` as the parser builds it (left to right, * / tighter than + -):
  // a right operand is never a sum, nor a product under * or /.
  Value arith(int depth, bool additive) {
    Value v;
    v.kind = Value::Kind::Arith;
    v.text = additive ? (coin() ? "+" : "-") : (coin() ? "*" : "/");
    Value left = coin() && depth < 3 ? arith(depth + 1, additive ? coin() : false) : simple(depth + 1);
    Value right = additive && coin() && depth < 3 ? arith(depth + 1, false) : simple(depth + 1);
    v.items = {std::move(left), std::move(right)};
    return v;
  }

  Value value(int depth, bool top) {
    Value v;
    const int k = pick(0, 9);
    if (top && k == 0) {
      v.kind = Value::Kind::Size;
      v.items = {number(false), number(false)};
      v.items[1].number = std::abs(v.items[1].number);  // `5 x -3` is arithmetic, not a size
      return v;
    }
    if (k == 2 && depth < 3) return arith(depth + 1, pick(0, 1) == 0);
    if (top && k == 1) {
      v.kind = Value::Kind::Chain;
      for (int i = pick(2, 3); i > 0; --i) v.items.push_back(simple(depth + 1));
      return v;
    }
    if (k == 2 && depth < 2) {
      v.kind = Value::Kind::Wp;
      v.wp.push_back(wp(depth + 1));
      return v;
    }
    return simple(depth);
  }

  WpGroup group(int depth) {
    WpGroup g;
    const int k = pick(0, depth > 1 ? 5 : 6);
    g.kind = static_cast<GroupKind>(k);
    if (g.kind == GroupKind::Cyclic) g.digits = std::to_string(pick(1, 12));
    if (g.kind == GroupKind::Product) {
      for (int i = pick(2, 3); i > 0; --i) g.factors.push_back(group(depth + 1));
      // [R x R] is R2 by definition; keep the product a product.
      if (g.factors.size() == 2 && g.factors[0].kind == GroupKind::Translation && g.factors[1].kind == GroupKind::Translation)
        g.factors[1].kind = GroupKind::Identity;
    }
    if (g.kind == GroupKind::Cyclic && pick(0, 3) == 0) g.tag = coin() ? "Ref" : "Rot";
    for (int i = pick(0, 2) - (depth > 1); i > 0; --i) g.annotations.push_back({name(), value(depth + 1, false), {}});
    return g;
  }

  WpExpr wp(int depth = 0) {
    WpExpr w;
    for (int i = pick(1, 5); i > 0; --i) w.groups.push_back(group(depth));
    return w;
  }

  Expr condition(int depth) {
    Expr e;
    const int k = pick(0, depth > 2 ? 1 : 4);
    if (k == 0) {
      e.kind = Expr::Kind::Value;
      Value call;
      call.kind = Value::Kind::Call;
      call.text = name();
      for (int i = pick(0, 1); i > 0; --i) call.items.push_back(simple(2));
      e.operands.push_back(std::move(call));
    } else if (k == 1) {
      e.kind = Expr::Kind::Compare;
      Value lhs;
      lhs.kind = Value::Kind::Name;
      lhs.text = coin() ? name() : "uncertainty";
      static const char* ops[] = {"<", "<=", ">", ">=", "==", "!=", "perp", "parallel"};
      e.op = ops[pick(0, 7)];
      if (coin()) {
        // A call's arithmetic compared with arithmetic (issue 21 §1): `f(x) - 1 m < 2 * y`.
        Value call;
        call.kind = Value::Kind::Call;
        call.text = name();
        lhs = Value{};
        lhs.kind = Value::Kind::Arith;
        lhs.text = coin() ? "-" : "*";
        lhs.items = {std::move(call), simple(2)};
      }
      e.operands.push_back(std::move(lhs));
      Value rhs = simple(2);
      if (e.operands[0].kind == Value::Kind::Arith && coin()) {
        Value sum;
        sum.kind = Value::Kind::Arith;
        sum.text = "+";
        sum.items = {std::move(rhs), simple(2)};
        rhs = std::move(sum);
      }
      e.operands.push_back(std::move(rhs));
    } else if (k == 2) {
      e.kind = Expr::Kind::Not;
      e.args.push_back(condition(depth + 1));
    } else {
      // And/Or are n-ary and flat: a first operand of the same kind is spliced
      // in (as the parser does); later ones stay nested (printed in parentheses).
      e.kind = k == 3 ? Expr::Kind::And : Expr::Kind::Or;
      for (int i = pick(2, 3); i > 0; --i) {
        Expr operand = condition(depth + 1);
        if (e.args.empty() && operand.kind == e.kind) e.args = std::move(operand.args);
        else e.args.push_back(std::move(operand));
      }
    }
    return e;
  }

  Branch branch() {
    Branch b;
    for (int i = pick(0, 2); i > 0; --i) {
      Action a;
      if (pick(0, 3) == 0) {
        a.kind = Action::Kind::Trace;
        a.wp.push_back(wp());
        a.actuator = coin() ? "base" : "camera";
      } else {
        a.call.kind = Value::Kind::Call;
        a.call.text = name();
        for (int j = pick(0, 2); j > 0; --j) a.call.items.push_back(simple(1));
      }
      b.actions.push_back(std::move(a));
    }
    b.target = coin() ? "done" : name();
    return b;
  }

  std::vector<Component> components() {
    std::vector<Component> out;
    for (int i = pick(0, 3); i > 0; --i) {
      Component c;
      c.kind = pick(0, 4) == 0 ? "shape" : name();
      c.name = name();
      if (coin()) c.type = name();
      for (int j = pick(0, 3); j > 0; --j) c.properties.push_back({name(), value(0, true), {}});
      out.push_back(std::move(c));
    }
    return out;
  }

  Decl decl(int index) {
    Decl d;
    d.name = name() + std::to_string(index);
    switch (pick(0, 7)) {
      case 0: d.body = ShapeDecl{wp()}; break;
      case 1: d.body = WpcsDecl{"R;R;Z2R;", {}}; break;
      case 2: d.body = QueryDecl{wp(), condition(0)}; break;
      case 3: {
        BeliefDecl b{"POSE", {}, value(0, true), std::nullopt};
        if (coin()) b.uncertainty = simple(1);
        d.body = std::move(b);
        break;
      }
      case 4: d.body = RobotDecl{components()}; break;
      case 5: {
        PlanDecl p;
        if (coin()) p.priority = number(false);
        if (coin()) p.when = condition(0);
        for (int i = pick(1, 4); i > 0; --i) {
          State s;
          s.name = i == 1 ? "start" : name();
          for (int j = pick(0, 2); j > 0; --j) s.guards.push_back({condition(1), branch()});
          s.otherwise = branch();
          p.states.push_back(std::move(s));
        }
        d.body = std::move(p);
        break;
      }
      case 6: {
        GoalDecl g{number(false), name(), {}, std::nullopt};
        if (coin()) g.when = condition(0);
        d.body = std::move(g);
        break;
      }
      default: d.body = WorldDecl{components()}; break;
    }
    return d;
  }

  std::mt19937 rng_;
};

void expect_round_trip(const Program& program, const std::string& origin) {
  for (Spelling s : {Spelling::Ascii, Spelling::Unicode}) {
    const std::string text = print(program, s);
    DiagnosticSink sink;
    SourceFile file{origin, text};
    auto again = parse_program(file, sink);
    ASSERT_FALSE(sink.has_errors()) << origin << "\n" << sink.render(text) << "\n" << text;
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(*again, program) << origin << "\n" << text << "\nreprinted:\n" << print(*again, s);
    EXPECT_EQ(print(*again, s), text) << origin;  // printing is canonical: a fixed point
  }
}

TEST(RoundTrip, SeededRandomPrograms) {
  constexpr std::uint32_t kSeed = 20161213;
  constexpr int kPrograms = 500;
  for (int i = 0; i < kPrograms; ++i) {
    RandomProgram generator(kSeed + static_cast<std::uint32_t>(i));
    expect_round_trip(generator.program(), "random #" + std::to_string(i));
    if (HasFatalFailure()) return;
  }
}

TEST(RoundTrip, EveryGoldenInputAndExample) {
  namespace fs = std::filesystem;
  int files = 0;
  for (const char* folder : {"/tests/wplang/golden", "/examples"}) {
    const fs::path root = fs::path(WPCA_SOURCE_DIR) / (folder + 1);
    ASSERT_TRUE(fs::exists(root)) << root;
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      if (entry.path().extension() != ".wp") continue;
      std::ifstream in(entry.path(), std::ios::binary);
      std::stringstream text;
      text << in.rdbuf();
      DiagnosticSink sink;
      SourceFile file{entry.path().string(), text.str()};
      auto program = parse_program(file, sink);
      if (!program || sink.has_errors()) continue;  // negative cases
      ++files;
      expect_round_trip(*program, entry.path().string());
    }
  }
  EXPECT_GE(files, 8);
}

TEST(RoundTrip, NumbersPrintAsTheShortestTextThatReadsBack) {
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(-12.25), "-12.25");
  EXPECT_EQ(format_number(123456789012345678.0), "123456789012345680");
  EXPECT_EQ(format_number(1e18), "1e18");
  EXPECT_EQ(format_number(1.5e300), "1.5e300");
  EXPECT_EQ(format_number(1e-20), "1e-20");
  EXPECT_EQ(format_number(0.0001), "0.0001");
  // Everything the printer prints, the scanner reads back to the same double.
  std::mt19937_64 rng(20161213);
  std::uniform_real_distribution<double> exponent(-300, 300);
  for (int i = 0; i < 2000; ++i) {
    const double x = std::pow(10.0, exponent(rng)) * (i % 2 ? 1 : 3.7);
    const std::string text = "shape s = T{count: " + format_number(x) + "};";
    DiagnosticSink sink;
    auto program = parse_program(SourceFile{"<number>", text}, sink);
    ASSERT_FALSE(sink.has_errors()) << text << "\n" << sink.render(text);
    const auto& g = std::get<ShapeDecl>(program->decls[0].body).wp.groups[0];
    EXPECT_EQ(g.annotations[0].value.number, x) << text;
  }
}

TEST(RoundTrip, LargeCountReadsBackExactly) {
  // 999999999999999999 is the double 1e18: printed as 1e18, not as a 19-digit
  // number the scanner refuses.
  DiagnosticSink sink;
  const std::string text = "shape s = e wr T{count: 999999999999999999};";
  auto program = parse_program(SourceFile{"<count>", text}, sink);
  ASSERT_TRUE(program && !sink.has_errors());
  EXPECT_EQ(print(*program), "shape s = e wr T{count: 1e18};\n");
  expect_round_trip(*program, "large count");
}

std::string canonical_text(const std::string& text) {
  DiagnosticSink sink;
  auto program = parse_program(SourceFile{"<canonical>", text}, sink);
  EXPECT_TRUE(program && !sink.has_errors()) << text << "\n" << sink.render(text);
  return program ? print(canonicalize(*program)) : "";
}

TEST(Canonical, OneTextForTheSameMeaning) {
  const std::string cube = canonical_text("shape s = e wr [R x R x R];");
  EXPECT_EQ(cube, "shape s = e wr [R x R x R];\n");
  EXPECT_EQ(canonical_text("shape s = e wr [R x [R x R]];"), cube);
  EXPECT_EQ(canonical_text("shape s = e wr [[R x R] x R];"), cube);
  EXPECT_EQ(canonical_text("shape s = e wr [R2 x R];"), cube);
  EXPECT_EQ(canonical_text("shape s = e wr [[Z2 x Z3] x R{dir: (0, 1)}];"), "shape s = e wr [Z2 x Z3 x R{dir: (0, 1)}];\n");
  // An annotated or tagged inner product is kept.
  EXPECT_EQ(canonical_text("shape s = e wr [R x [Z2 x Z3]{p: 0.5}];"), "shape s = e wr [R x [Z2 x Z3]{p: 0.5}];\n");
  const std::string half = canonical_text("shape s = O{radius: 0.5 m};");
  EXPECT_EQ(half, "shape s = O{radius: 0.5 m};\n");
  EXPECT_EQ(canonical_text("shape s = O{radius: 50 cm};"), half);
  EXPECT_EQ(canonical_text("shape s = O{radius: 500 mm};"), half);
  EXPECT_EQ(canonical_text("shape s = O{step: 0.5 rad};"), "shape s = O{step: 28.64788975654116 deg};\n");
  EXPECT_EQ(canonical_text("shape s = e{at: (10, 20) cm};"), "shape s = e{at: (0.1, 0.2) m};\n");
  EXPECT_EQ(canonical_text("shape s = e{at: (1, 20 cm, 82 cm)};"), "shape s = e{at: (0.01, 0.2 m, 0.82 m)};\n");
  EXPECT_EQ(canonical_text("world w { room r { corners: [(0, 0), (500, 0), (500, 400)] cm; height: 250 cm; } }"),
            "world w {\n  room r {\n    corners: [(0, 0), (5, 0), (5, 4)] m;\n    height: 2.5 m;\n  }\n}\n");
  EXPECT_EQ(canonical_text("belief b : POSE = rot_x(1, 2 rad) then translate(1, 2 cm, 3 cm);"),
            "belief b : POSE = rot_x(57.29577951308232, 114.59155902616465 deg) then translate(0.01, 0.02 m, 0.03 m);\n");
  // A skill's plain argument stays plain.
  EXPECT_EQ(canonical_text("plan p { start: wait(1, 2 cm) -> done; }"), "plan p {\n  start: wait(1, 0.02 m) -> done;\n}\n");
}

TEST(Canonical, IsIdempotentAndReadsBack) {
  constexpr std::uint32_t kSeed = 20161213;
  for (int i = 0; i < 300; ++i) {
    RandomProgram generator(kSeed + static_cast<std::uint32_t>(i));
    const Program canonical = canonicalize(generator.program());
    EXPECT_EQ(canonicalize(canonical), canonical) << "random #" << i;
    expect_round_trip(canonical, "canonical random #" + std::to_string(i));
    if (HasFatalFailure()) return;
  }
}

}  // namespace
}  // namespace wpca::lang
