// WP front end vs nlohmann::json on the same content (issue 2, §5).
//   (a) a generated plan file of >= 10 MB: lex + parse + check + WP trees
//   (b) 1,000,000 short WP strings: lex + parse + check + tree, one by one
// The baseline parses a JSON document holding the same declarations (the
// AST written as JSON), and the same strings as 1,000,000 small JSON texts.
// Run: build/bin/wplang_bench   (prints MB/s, strings/s and the ratios)
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <map>
#include <random>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/skills.hpp"
#include "wpca/wplang/tree.hpp"

namespace {

using namespace wpca::lang;

constexpr std::size_t kFileBytes = 10 * 1024 * 1024;
constexpr std::size_t kStrings = 1'000'000;

// ---- inputs -------------------------------------------------------------

std::string make_plan_file() {
  std::mt19937 rng(42);  // seeded: the same file every run
  auto num = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  std::string out;
  for (int i = 0; out.size() < kFileBytes; ++i) {
    out += fmt::format("shape square_{0} = e{{at:({1}, {2}) m}} wr Z2{{range:[0, {3} m]}} wr R{{dir:(0,1)}} wr Z{4};\n", i, num(0, 9),
                       num(0, 9), num(1, 5), num(3, 8));
    out += fmt::format("shape cube_{0} = e wr Z2 wr R2 wr Z2 wr Z3{{p: 0.05}};\n", i);
    out += fmt::format("belief gravity_{0} : VECTOR = (0, 0, -1) uncertainty (inf, inf, inf);\n", i);
    out += fmt::format("query walls_{0} = [R x R] wr Z2 where normal perp gravity_{0} and distance < {1} m;\n", i, num(1, 9));
    out += fmt::format(
        "plan explore_{0} {{\n  priority {1};\n  when not localized();\n  start: take_data -> s1;\n"
        "  s1: if corner_visible() -> done else rotate({2} deg), translate({3} m) -> s2;\n  s2: take_data -> s1;\n}}\n",
        i, num(1, 3), num(10, 90), num(1, 3));
    out += fmt::format(
        "robot bot_{0} {{\n  base create : differential {{ axle: 0.258 m; translate_gain: 0.9706; }}\n"
        "  sensor kinect : depth {{ size: 512 x 424; fx: 362.3099; fy: 362.5217; mount: rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m); }}\n}}\n",
        i);
    out += fmt::format("goal explore_{0}_goal priority 1 achieve explore_{0};\n", i);
  }
  return out;
}

std::vector<std::string> make_strings() {
  static const char* templates[] = {"e wr Z2 wr R wr Z{}", "e ≀ Z₂ ≀ ℜ² ≀ Z₂ ≀ Z{}", "O{{radius: {} cm}}",
                                    "e{{at:(1, {}) m}} wr Z2{{range:[0, 1 m]}} wr R{{dir:(0,1)}}", "e wr [R x R] wr Z{}", "e wr R2 wr Z{}"};
  std::vector<std::string> out;
  out.reserve(kStrings);
  for (std::size_t i = 0; i < kStrings; ++i) out.push_back(fmt::format(fmt::runtime(templates[i % 6]), 2 + i % 97));
  return out;
}

// The same content as JSON: the AST, one object per node.
nlohmann::json to_json(const Value& v);
nlohmann::json to_json(const WpExpr& w) {
  nlohmann::json groups = nlohmann::json::array();
  for (const auto& g : w.groups) {
    nlohmann::json j{{"group", group_symbol(g)}};
    if (!g.tag.empty()) j["tag"] = g.tag;
    for (const auto& a : g.annotations) j["annotations"][a.key] = to_json(a.value);
    groups.push_back(std::move(j));
  }
  return groups;
}
nlohmann::json to_json(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Number: return v.unit == Unit::None ? nlohmann::json(v.number) : nlohmann::json{{"value", v.number}, {"unit", wpca::units::symbol(v.unit)}};
    case Value::Kind::Bool: return v.flag;
    case Value::Kind::Inf: return "inf";
    case Value::Kind::String:
    case Value::Kind::Name: return v.text;
    case Value::Kind::Wp: return to_json(v.wp.front());
    default: {
      nlohmann::json items = nlohmann::json::array();
      for (const auto& i : v.items) items.push_back(to_json(i));
      if (v.kind == Value::Kind::Call) return nlohmann::json{{"call", v.text}, {"args", std::move(items)}};
      return items;
    }
  }
}
nlohmann::json to_json(const Expr& e) {
  if (e.kind == Expr::Kind::Value) return to_json(e.value());
  if (e.kind == Expr::Kind::Compare) return {{"op", e.op}, {"lhs", to_json(e.lhs())}, {"rhs", to_json(e.rhs())}};
  nlohmann::json args = nlohmann::json::array();
  for (const auto& a : e.args) args.push_back(to_json(a));
  return {{"op", e.kind == Expr::Kind::Not ? "not" : e.kind == Expr::Kind::And ? "and" : "or"}, {"args", std::move(args)}};
}
nlohmann::json to_json(const Program& p) {
  nlohmann::json decls = nlohmann::json::array();
  for (const auto& d : p.decls) {
    nlohmann::json j{{"kind", d.keyword()}, {"name", d.name}};
    std::visit(
        [&](const auto& b) {
          using T = std::decay_t<decltype(b)>;
          if constexpr (std::is_same_v<T, ShapeDecl>) j["wp"] = to_json(b.wp);
          if constexpr (std::is_same_v<T, QueryDecl>) j["wp"] = to_json(b.wp), j["where"] = to_json(b.where);
          if constexpr (std::is_same_v<T, BeliefDecl>) j["type"] = b.type, j["value"] = to_json(b.value);
          if constexpr (std::is_same_v<T, GoalDecl>) j["plan"] = b.plan;
          if constexpr (std::is_same_v<T, RobotDecl>)
            for (const auto& c : b.components)
              for (const auto& prop : c.properties) j["components"][c.name][prop.key] = to_json(prop.value);
          if constexpr (std::is_same_v<T, PlanDecl>)
            for (const auto& s : b.states) {
              nlohmann::json state;
              for (const auto& g : s.guards) state["if"].push_back({{"cond", to_json(g.condition)}, {"next", g.branch.target}});
              for (const auto& a : s.otherwise.actions) state["actions"].push_back(a.kind == Action::Kind::Call ? to_json(a.call) : to_json(a.wp.front()));
              state["next"] = s.otherwise.target;
              j["states"][s.name] = std::move(state);
            }
        },
        d.body);
    decls.push_back(std::move(j));
  }
  return {{"declarations", std::move(decls)}};
}

struct Inputs {
  std::string plan_file = make_plan_file();
  std::string plan_json;
  std::vector<std::string> strings = make_strings();
  std::vector<std::string> string_json;
  SkillManifest skills = *SkillManifest::load_default();

  Inputs() {
    DiagnosticSink sink;
    SourceFile file{"bench.wp", plan_file};
    plan_json = to_json(*parse_program(file, sink)).dump();
    string_json.reserve(strings.size());
    for (const auto& s : strings) {
      SourceFile f{"s", s};
      string_json.push_back(to_json(*parse_expression(f, sink)->wp).dump());
    }
    if (sink.has_errors()) throw std::runtime_error("benchmark input does not compile:\n" + sink.render(plan_file));
  }
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

// ---- benchmarks ---------------------------------------------------------

void BM_WpPlanFile(benchmark::State& state) {
  const Inputs& in = inputs();
  const SourceFile file{"bench.wp", in.plan_file};
  for (auto _ : state) {
    DiagnosticSink sink;
    auto program = parse_program(file, sink);
    check_program(*program, in.skills, sink);
    std::size_t levels = 0;
    for (const auto& d : program->decls)
      if (const auto* s = std::get_if<ShapeDecl>(&d.body)) levels += WpTree::build(s->wp).levels.size();
    if (sink.has_errors()) state.SkipWithError("diagnostics in the benchmark file");
    benchmark::DoNotOptimize(levels);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * in.plan_file.size()));
  state.counters["input_MB"] = static_cast<double>(in.plan_file.size()) / 1e6;
}

void BM_JsonPlanFile(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(nlohmann::json::parse(in.plan_json));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * in.plan_json.size()));
  state.counters["input_MB"] = static_cast<double>(in.plan_json.size()) / 1e6;
}

void BM_WpStrings(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) {
    std::size_t levels = 0;
    for (const auto& s : in.strings) {
      DiagnosticSink sink;
      const SourceFile file{"s", s};
      auto unit = parse_expression(file, sink);
      check_wp(*unit->wp, sink);
      levels += WpTree::build(*unit->wp).levels.size();
    }
    benchmark::DoNotOptimize(levels);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * in.strings.size()));
}

void BM_JsonStrings(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state)
    for (const auto& s : in.string_json) benchmark::DoNotOptimize(nlohmann::json::parse(s));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * in.string_json.size()));
}

BENCHMARK(BM_WpPlanFile)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_JsonPlanFile)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_WpStrings)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_JsonStrings)->Unit(benchmark::kMillisecond)->Iterations(3);

// Keeps each run's time per iteration so main can print the ratios.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) seconds[r.benchmark_name()] = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> seconds;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const Inputs& in = inputs();
  fmt::print("plan file: {:.2f} MB of WP, {:.2f} MB as JSON; {} short strings\n", in.plan_file.size() / 1e6, in.plan_json.size() / 1e6,
             in.strings.size());
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  auto ratio = [&](const char* ours, const char* baseline, const char* what) {
    const auto a = reporter.seconds.find(ours), b = reporter.seconds.find(baseline);
    if (a == reporter.seconds.end() || b == reporter.seconds.end()) return;
    fmt::print("{}: WP front end {:.3f} s, nlohmann::json {:.3f} s on the same content -> WP is {:.2f}x the speed of JSON\n", what,
               a->second, b->second, b->second / a->second);
  };
  ratio("BM_WpPlanFile/min_time:2.000", "BM_JsonPlanFile/min_time:2.000", "plan file");
  ratio("BM_WpStrings/iterations:3", "BM_JsonStrings/iterations:3", "1M strings");
  benchmark::Shutdown();
  return 0;
}
