#pragma once
// The C++ types of the skill manifest's parameter and result kinds, the traits
// that name them, and typed skill declarations (skill::Def). The standard
// declarations are in standard_skills.hpp; the registry that binds
// implementations to them is in skill_registry.hpp.

#include <algorithm>
#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <variant>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/wplang/skills.hpp"

namespace wpca::lang::skill {

// number -> double, bool -> bool, string -> std::string; the other kinds are
// small value types, so that a length cannot be bound where an angle is declared.
struct Length {
  double metres = 0.0;
  friend bool operator==(const Length&, const Length&) = default;
};
struct Angle {
  double radians = 0.0;
  friend bool operator==(const Angle&, const Angle&) = default;
};
struct Vector {  // a tuple such as (0, 1, 0)
  std::vector<double> values;
  friend bool operator==(const Vector&, const Vector&) = default;
};
// What the belief base holds, by the name the plan uses.
struct BeliefRef {
  std::string name;
  friend bool operator==(const BeliefRef&, const BeliefRef&) = default;
};
struct WpRef {  // a shape's name, or a WP expression in canonical text
  std::string text;
  friend bool operator==(const WpRef&, const WpRef&) = default;
};
struct PlaneRef {
  std::string name;
  friend bool operator==(const PlaneRef&, const PlaneRef&) = default;
};
struct LineRef {
  std::string name;
  friend bool operator==(const LineRef&, const LineRef&) = default;
};
struct PointRef {
  std::string name;
  friend bool operator==(const PointRef&, const PointRef&) = default;
};
struct PoseRef {
  std::string name;
  friend bool operator==(const PoseRef&, const PoseRef&) = default;
};
// Issue 21 §2: what rotate_to, translate_to, distance_to and go_to drive
// towards: a plane in view ("percept:<i>", from largest_plane()) or a belief
// (a plane, cylinder, point or corner) by name or as "#<id>" (from nearest()).
struct TargetRef {
  std::string name;
  friend bool operator==(const TargetRef&, const TargetRef&) = default;
};
// A query over the belief store: a declared query's WP pattern and `where`
// (or an inline pattern), as canonical text the store's query() accepts.
struct QueryRef {
  std::string text;
  friend bool operator==(const QueryRef&, const QueryRef&) = default;
};
// What an action skill reports for one executor cycle (STYLE.md §8).
enum class Status { Running, Success, Failure };
struct Action {
  Status status = Status::Success;
  friend bool operator==(const Action&, const Action&) = default;
};

// A typed argument or result as an executor passes it to SkillRegistry::invoke.
// A parameter of kind `any` is declared with this type itself.
using Value = std::variant<double, bool, std::string, Length, Angle, Vector, BeliefRef, WpRef, PlaneRef, LineRef, PointRef,
                           PoseRef, TargetRef, QueryRef, Action>;

// ---- Traits: C++ type -> kind name ------------------------------------------
template <typename T>
struct Kind {
  static constexpr bool param = false, result = false;
};
template <typename T, bool Param, bool Result>
struct KindOf {
  static constexpr bool param = Param, result = Result;
};
// clang-format off
template <> struct Kind<double>      : KindOf<double, true, true>       { static constexpr std::string_view name = "number"; };
template <> struct Kind<Length>      : KindOf<Length, true, true>       { static constexpr std::string_view name = "length"; };
template <> struct Kind<Angle>       : KindOf<Angle, true, true>        { static constexpr std::string_view name = "angle"; };
template <> struct Kind<bool>        : KindOf<bool, true, true>         { static constexpr std::string_view name = "bool"; };
template <> struct Kind<std::string> : KindOf<std::string, true, false> { static constexpr std::string_view name = "string"; };
template <> struct Kind<Vector>      : KindOf<Vector, true, false>      { static constexpr std::string_view name = "vector"; };
template <> struct Kind<BeliefRef>   : KindOf<BeliefRef, true, true>    { static constexpr std::string_view name = "belief"; };
template <> struct Kind<WpRef>       : KindOf<WpRef, true, true>        { static constexpr std::string_view name = "wp"; };
template <> struct Kind<PlaneRef>    : KindOf<PlaneRef, true, true>     { static constexpr std::string_view name = "plane"; };
template <> struct Kind<LineRef>     : KindOf<LineRef, true, true>      { static constexpr std::string_view name = "line"; };
template <> struct Kind<PointRef>    : KindOf<PointRef, true, true>     { static constexpr std::string_view name = "point"; };
template <> struct Kind<PoseRef>     : KindOf<PoseRef, true, true>      { static constexpr std::string_view name = "pose"; };
template <> struct Kind<TargetRef>   : KindOf<TargetRef, true, false>   { static constexpr std::string_view name = "target"; };
template <> struct Kind<QueryRef>    : KindOf<QueryRef, true, false>    { static constexpr std::string_view name = "query"; };
template <> struct Kind<Value>       : KindOf<Value, true, false>       { static constexpr std::string_view name = "any"; };
template <> struct Kind<Action>      : KindOf<Action, false, true>      { static constexpr std::string_view name = "action"; };
// clang-format on

// A skill returns its result, or Expected<result> when it can fail.
template <typename T>
struct Unwrap {
  using type = T;
};
template <typename T>
struct Unwrap<Expected<T>> {
  using type = T;
};

// A parameter is a kind, taken by value or by const reference.
template <typename T>
concept ParamType = Kind<std::remove_cvref_t<T>>::param &&
                    (!std::is_reference_v<T> || std::is_const_v<std::remove_reference_t<T>>);
template <typename T>
concept ResultType = Kind<typename Unwrap<T>::type>::result;

template <ParamType T>
constexpr std::string_view param_kind() {
  return Kind<std::remove_cvref_t<T>>::name;
}
template <ResultType T>
constexpr std::string_view result_kind() {
  return Kind<typename Unwrap<T>::type>::name;
}

// Every kind name, from the traits: the manifest's vocabulary.
[[nodiscard]] const std::vector<std::string>& param_kinds();
[[nodiscard]] const std::vector<std::string>& result_kinds();
// The kind of a value: "number", "length", ...
[[nodiscard]] std::string_view kind_of(const Value& value);

// ---- Typed declarations -----------------------------------------------------
// Def<Action(Angle)>{"rotate", {"angle"}, "rotate in place"}
template <typename Signature>
struct Def;
template <typename R, typename... P>
struct Def<R(P...)> {
  static_assert(Kind<R>::result,
                "a skill's result is a result kind: Action, bool, double, Length, Angle, BeliefRef, PlaneRef, LineRef, PointRef, PoseRef, WpRef");
  static_assert((Kind<P>::param && ...),
                "a skill's parameters are parameter kinds: double, Length, Angle, bool, std::string, Vector, BeliefRef, WpRef, "
                "PlaneRef, LineRef, PointRef, PoseRef, TargetRef, QueryRef, Value (any)");
  using Signature = R(P...);
  std::string_view name;
  std::array<std::string_view, sizeof...(P)> params;
  std::string_view doc;

  [[nodiscard]] Skill declaration() const {
    Skill s{std::string(name), {}, std::string(Kind<R>::name), std::string(doc)};
    const std::array<std::string_view, sizeof...(P)> kinds{Kind<P>::name...};
    for (std::size_t i = 0; i < sizeof...(P); ++i) s.params.push_back({std::string(params[i]), std::string(kinds[i])});
    return s;
  }
};

// A string usable as a template argument: registry.bind<"rotate">(fn).
template <std::size_t N>
struct Name {
  char text[N]{};
  constexpr Name(const char (&s)[N]) { std::copy_n(s, N, text); }  // NOLINT: implicit from a literal
  [[nodiscard]] constexpr std::string_view view() const { return {text, N - 1}; }
};

// ---- The signature of a callable --------------------------------------------
template <typename F>
struct Callable {};  // no fixed signature
template <typename F>
  requires requires { &F::operator(); }
struct Callable<F> : Callable<decltype(&F::operator())> {};
template <typename R, typename... A>
struct Callable<R (*)(A...)> {
  using result = R;
  using params = std::tuple<A...>;
};
template <typename R, typename... A>
struct Callable<R (*)(A...) noexcept> : Callable<R (*)(A...)> {};
template <typename C, typename R, typename... A>
struct Callable<R (C::*)(A...)> : Callable<R (*)(A...)> {};
template <typename C, typename R, typename... A>
struct Callable<R (C::*)(A...) const> : Callable<R (*)(A...)> {};
template <typename C, typename R, typename... A>
struct Callable<R (C::*)(A...) noexcept> : Callable<R (*)(A...)> {};
template <typename C, typename R, typename... A>
struct Callable<R (C::*)(A...) const noexcept> : Callable<R (*)(A...)> {};

// A function, function pointer or lambda with one fixed signature (not a
// generic lambda or an overload set).
template <typename F>
concept FixedSignature = requires { typename Callable<std::decay_t<F>>::result; };

template <typename Tuple>
struct AllParams;
template <typename... A>
struct AllParams<std::tuple<A...>> : std::bool_constant<(ParamType<A> && ...)> {};

// Every parameter and the result of F have a skill kind.
template <typename F>
concept SkillFunction = FixedSignature<F> && ResultType<typename Callable<std::decay_t<F>>::result> &&
                        AllParams<typename Callable<std::decay_t<F>>::params>::value;

template <typename F, typename Signature>
struct Matches : std::false_type {};
template <typename F, typename R, typename... P>
  requires SkillFunction<F>
struct Matches<F, R(P...)> {
  template <typename... A>
  static constexpr bool same(std::tuple<A...>*) {
    if constexpr (sizeof...(A) != sizeof...(P))
      return false;
    else
      return (std::is_same_v<std::remove_cvref_t<A>, P> && ...);
  }
  using C = Callable<std::decay_t<F>>;
  static constexpr bool value =
      std::is_same_v<typename Unwrap<typename C::result>::type, R> && same(static_cast<typename C::params*>(nullptr));
};
// F implements a skill declared with Signature, e.g. Implements<F, Action(Angle)>.
template <typename F, typename Signature>
concept Implements = Matches<F, Signature>::value;

// The kinds of F's parameters and result.
template <SkillFunction F>
std::vector<std::string> param_kinds_of() {
  using P = typename Callable<std::decay_t<F>>::params;
  return []<std::size_t... I>(std::index_sequence<I...>) {
    return std::vector<std::string>{std::string(param_kind<std::tuple_element_t<I, P>>())...};
  }(std::make_index_sequence<std::tuple_size_v<P>>{});
}
template <SkillFunction F>
std::string result_kind_of() {
  return std::string(result_kind<typename Callable<std::decay_t<F>>::result>());
}

}  // namespace wpca::lang::skill
