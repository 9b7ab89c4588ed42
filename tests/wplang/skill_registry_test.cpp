// The skill registry: typed declarations, binding checked at compile time and
// at load time, unbound skills, invoking a bound skill, the generated manifest.
// The functions bound here are test-local; the product ships no skills.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "wpca/wplang/skill_registry.hpp"

namespace wpca::lang {
namespace {

using skill::Action;
using skill::Angle;
using skill::Length;
using skill::PlaneRef;
using skill::TargetRef;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

SkillManifest manifest(const std::string& json) {
  auto m = SkillManifest::from_json(json, "test.json");
  if (!m) throw std::runtime_error(m.error().message);
  return *m;
}

// ---- compile time: which functions implement which declarations -----------
Action rotate_fn(Angle) { return {}; }
Action translate_fn(Length) { return {}; }
Expected<Action> may_fail(const Angle&) { return Action{}; }
bool by_mutable_ref(Angle&) { return true; }

static_assert(skill::Implements<decltype(&rotate_fn), Action(Angle)>);
static_assert(!skill::Implements<decltype(&translate_fn), Action(Angle)>, "a length is not an angle");
static_assert(skill::Implements<decltype(&may_fail), Action(Angle)>, "const& and Expected<R> are accepted");
static_assert(!skill::Implements<decltype(&rotate_fn), bool(Angle)>, "the result kind must match");
static_assert(!skill::Implements<decltype(&rotate_fn), Action(Angle, Angle)>, "the arity must match");
static_assert(!skill::Implements<decltype(&rotate_fn), Action()>, "the arity must match");
static_assert(!skill::SkillFunction<decltype(&by_mutable_ref)>, "parameters are inputs: by value or const&");
static_assert(!skill::SkillFunction<int (*)(Angle)>, "int is not a result kind");
static_assert(!skill::SkillFunction<Action (*)(float)>, "float is not a parameter kind");
static_assert(skill::standard_index("rotate") < skill::kStandardSkillCount);
static_assert(skill::standard_index("no_such_skill") == skill::kStandardSkillCount);
static_assert(std::is_same_v<std::remove_cvref_t<decltype(skill::standard<"distance_to">())>::Signature, Length(TargetRef)>);

TEST(SkillTypes, KindNamesComeFromTheTraits) {
  EXPECT_EQ(skill::param_kind<const Length&>(), "length");
  EXPECT_EQ(skill::param_kind<double>(), "number");
  EXPECT_EQ(skill::param_kind<skill::Value>(), "any");
  EXPECT_EQ(skill::result_kind<Expected<PlaneRef>>(), "plane");
  EXPECT_EQ(skill::kind_of(skill::Value{Angle{1.0}}), "angle");
  EXPECT_EQ(skill::kind_of(skill::Value{true}), "bool");
  // The manifest's vocabulary, as docs/language.md lists it.
  const std::vector<std::string> params{"number", "bool", "string", "length", "angle",  "vector", "belief", "wp",
                                        "plane",  "line", "point",  "pose",   "target", "query",  "any"};
  const std::vector<std::string> results{"number", "bool", "length", "angle", "belief", "wp", "plane", "line", "point", "pose", "action"};
  EXPECT_EQ(skill::param_kinds(), params);
  EXPECT_EQ(skill::result_kinds(), results);
}

TEST(SkillTypes, TypedDeclarationBecomesAManifestEntry) {
  constexpr skill::Def<Length(PlaneRef, Angle)> def{"gap", {"target", "tilt"}, "gap to a tilted plane"};
  const Skill s = def.declaration();
  EXPECT_EQ(s.name, "gap");
  ASSERT_EQ(s.params.size(), 2u);
  EXPECT_EQ(s.params[0].name, "target");
  EXPECT_EQ(s.params[0].type, "plane");
  EXPECT_EQ(s.params[1].name, "tilt");
  EXPECT_EQ(s.params[1].type, "angle");
  EXPECT_EQ(s.returns, "length");
  EXPECT_EQ(s.doc, "gap to a tilted plane");
  EXPECT_EQ(signature(s), "gap(target: plane, tilt: angle) -> length");
}

TEST(SkillRegistry, StandardDeclarationsAreTheCommittedManifest) {
  // Parsed, not byte-compared (skills/manifest_up_to_date does that): every
  // committed skill is declared in C++ with the same signature and doc.
  auto committed = SkillManifest::load(WPCA_SOURCE_DIR "/wplang/skills.json");
  ASSERT_TRUE(committed) << committed.error().message;
  const SkillRegistry registry;
  const auto& declared = registry.declarations().skills();
  ASSERT_EQ(declared.size(), committed->skills().size());
  for (std::size_t i = 0; i < declared.size(); ++i) {
    EXPECT_EQ(signature(declared[i]), signature(committed->skills()[i]));
    EXPECT_EQ(declared[i].doc, committed->skills()[i].doc);
  }
  // One the thesis names, spelled out (§3.6.8.1).
  ASSERT_NE(registry.declarations().find("rotate"), nullptr);
  EXPECT_EQ(signature(*registry.declarations().find("rotate")), "rotate(angle: angle) -> action");
}

// ---- load time --------------------------------------------------------------
TEST(SkillRegistry, BindsAMatchingFunction) {
  SkillRegistry registry;
  EXPECT_FALSE(registry.is_bound("rotate"));
  auto r = registry.bind<"rotate">(&rotate_fn);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(registry.is_bound("rotate"));
  auto s = registry.bind("jump_edge_ahead", [](const Length& threshold) { return threshold.metres > 0.1; });
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(registry.is_bound("jump_edge_ahead"));
}

TEST(SkillRegistry, ParameterKindMismatchNamesSkillAndBothSignatures) {
  SkillRegistry registry;
  auto r = registry.bind("rotate", &translate_fn);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message,
            "cannot bind skill 'rotate': it is declared rotate(angle: angle) -> action, but the function is (length) -> action");
  EXPECT_FALSE(registry.is_bound("rotate"));
}

TEST(SkillRegistry, NumberIsNotALength) {
  SkillRegistry registry;
  auto r = registry.bind("translate", [](double) { return Action{}; });
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("translate(distance: length) -> action"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("(number) -> action"), std::string::npos) << r.error().message;
}

TEST(SkillRegistry, ResultKindAndArityMismatchesAreErrors) {
  SkillRegistry registry;
  auto result = registry.bind("corner_visible", [] { return Action{}; });
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("corner_visible() -> bool"), std::string::npos) << result.error().message;
  EXPECT_NE(result.error().message.find("() -> action"), std::string::npos) << result.error().message;
  auto arity = registry.bind("distance_to", [] { return Length{}; });
  ASSERT_FALSE(arity);
  EXPECT_NE(arity.error().message.find("distance_to(target: target) -> length"), std::string::npos) << arity.error().message;
  EXPECT_FALSE(registry.is_bound("corner_visible"));
  EXPECT_FALSE(registry.is_bound("distance_to"));
}

TEST(SkillRegistry, UndeclaredNameAndSecondBindingAreErrors) {
  SkillRegistry registry;
  auto unknown = registry.bind("rotat", &rotate_fn);
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message,
            "cannot bind skill 'rotat' (angle) -> action: no skill of that name is declared; did you mean 'rotate'?");
  ASSERT_TRUE(registry.bind("rotate", &rotate_fn));
  auto twice = registry.bind("rotate", &rotate_fn);
  ASSERT_FALSE(twice);
  EXPECT_EQ(twice.error().message, "cannot bind skill 'rotate': it is bound already");
}

TEST(SkillRegistry, ListsUnboundSkillsInDeclarationOrder) {
  SkillRegistry registry(manifest(R"({"skills": [
      {"name": "a", "returns": "action"},
      {"name": "b", "params": [{"name": "x", "type": "number"}], "returns": "bool"},
      {"name": "c", "returns": "length"}]})"));
  EXPECT_EQ(registry.unbound(), (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_TRUE(registry.bind("b", [](double x) { return x > 0; }));
  EXPECT_EQ(registry.unbound(), (std::vector<std::string>{"a", "c"}));
  ASSERT_TRUE(registry.bind("c", [] { return Length{1.0}; }));
  ASSERT_TRUE(registry.bind("a", [] { return Action{}; }));
  EXPECT_TRUE(registry.unbound().empty());
}

TEST(SkillRegistry, NothingIsBoundByTheProduct) {
  // The implementations come with the executor; a fresh registry binds none.
  const SkillRegistry registry;
  EXPECT_EQ(registry.unbound().size(), registry.declarations().skills().size());
  EXPECT_FALSE(registry.unbound().empty());
}

// ---- invoke -----------------------------------------------------------------
TEST(SkillRegistry, InvokesTheBoundFunctionWithTypedArguments) {
  SkillRegistry registry;
  std::vector<double> turned;
  ASSERT_TRUE(registry.bind<"rotate">([&](Angle a) {
    turned.push_back(a.radians);
    return Action{skill::Status::Running};
  }));
  auto v = registry.invoke("rotate", {Angle{0.25}});
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_EQ(std::get<Action>(*v), Action{skill::Status::Running});
  EXPECT_EQ(turned, std::vector<double>{0.25});

  ASSERT_TRUE(registry.bind<"distance_to">([](const TargetRef& p) { return Length{p.name == "wall" ? 1.5 : 0.0}; }));
  auto d = registry.invoke("distance_to", {TargetRef{"wall"}});
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(std::get<Length>(*d), Length{1.5});
}

TEST(SkillRegistry, InvokeChecksArgumentsBeforeCalling) {
  SkillRegistry registry;
  int calls = 0;
  ASSERT_TRUE(registry.bind<"rotate">([&](Angle) {
    ++calls;
    return Action{};
  }));
  auto kind = registry.invoke("rotate", {Length{0.25}});
  ASSERT_FALSE(kind);
  EXPECT_EQ(kind.error().message, "argument 1 ('angle') of skill 'rotate' must be an angle, got length");
  auto count = registry.invoke("rotate", {Angle{1}, Angle{2}});
  ASSERT_FALSE(count);
  EXPECT_EQ(count.error().message, "skill 'rotate' takes 1 argument, 2 given: rotate(angle: angle) -> action");
  EXPECT_EQ(calls, 0);
  auto unbound = registry.invoke("translate", {Length{1}});
  ASSERT_FALSE(unbound);
  EXPECT_EQ(unbound.error().message, "skill 'translate' is declared but has no implementation bound");
  auto unknown = registry.invoke("fly", {});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message, "unknown skill 'fly'");
}

TEST(SkillRegistry, AnyParameterTakesEveryKindAndErrorsPropagate) {
  SkillRegistry registry(manifest(R"({"skills": [
      {"name": "describe", "params": [{"name": "x", "type": "any"}], "returns": "bool"},
      {"name": "measure", "params": [{"name": "p", "type": "plane"}], "returns": "length"}]})"));
  std::vector<std::string> seen;
  ASSERT_TRUE(registry.bind("describe", [&](const skill::Value& x) {
    seen.emplace_back(skill::kind_of(x));
    return true;
  }));
  ASSERT_TRUE(registry.bind("measure", [](const PlaneRef& p) -> Expected<Length> {
    if (p.name.empty()) return Error{ErrorCode::NotFound, "no plane in view"};
    return Length{2.0};
  }));
  ASSERT_TRUE(registry.invoke("describe", {std::string("hello")}));
  ASSERT_TRUE(registry.invoke("describe", {skill::BeliefRef{"wall"}}));
  EXPECT_EQ(seen, (std::vector<std::string>{"string", "belief"}));
  auto failed = registry.invoke("measure", {PlaneRef{""}});
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().message, "no plane in view");
  auto ok = registry.invoke("measure", {PlaneRef{"floor"}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(std::get<Length>(*ok), Length{2.0});
}

// ---- the generated manifest -------------------------------------------------
TEST(SkillManifestJson, CommittedFileIsInTheGeneratedFormat) {
  // to_json writes what from_json read, byte for byte.
  const std::string path = WPCA_SOURCE_DIR "/wplang/skills.json";
  auto committed = SkillManifest::load(path);
  ASSERT_TRUE(committed) << committed.error().message;
  EXPECT_EQ(committed->to_json(), read_file(path));
}

TEST(SkillManifestJson, RoundTripsQuotesAndUnicode) {
  auto m = SkillManifest::from_skills(
      {Skill{"say", {{"text", "string"}}, "action", "says \"hi\" \\ back, ±dθ\n"}, Skill{"idle", {}, "bool", ""}}, "code");
  ASSERT_TRUE(m) << m.error().message;
  const std::string json = m->to_json();
  EXPECT_NE(json.find(R"("doc": "says \"hi\" \\ back, ±dθ\n")"), std::string::npos) << json;
  auto back = SkillManifest::from_json(json, "generated");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->skills().size(), 2u);
  EXPECT_EQ(back->skills()[0].doc, "says \"hi\" \\ back, ±dθ\n");
  EXPECT_EQ(signature(back->skills()[0]), "say(text: string) -> action");
  EXPECT_EQ(signature(back->skills()[1]), "idle() -> bool");
}

TEST(SkillManifestJson, DeclarationsMadeInCodeAreChecked) {
  auto duplicate = SkillManifest::from_skills({Skill{"a", {}, "action", ""}, Skill{"a", {}, "bool", ""}}, "code");
  ASSERT_FALSE(duplicate);
  EXPECT_EQ(duplicate.error().message, "code: skills[1].name: skill 'a' is listed twice");
  auto kind = SkillManifest::from_skills({Skill{"a", {{"x", "metres"}}, "action", ""}}, "code");
  ASSERT_FALSE(kind);
  EXPECT_NE(kind.error().message.find("code: skills[0].params[0].type (a): unknown parameter type 'metres'"), std::string::npos)
      << kind.error().message;
}

}  // namespace
}  // namespace wpca::lang
