#pragma once
// The skill registry: the declared skills (standard_skills.hpp by default)
// and the implementations an executor binds to them, as BT.CPP registers
// node types by ID with typed ports.
//
//   SkillRegistry registry;
//   // Checked at compile time against the standard declaration:
//   auto ok = registry.bind<"rotate">([](skill::Angle a) { return skill::Action{}; });
//   // Checked when loaded: a mismatch is an Error naming both signatures.
//   auto r = registry.bind("rotate", some_function);
//   auto v = registry.invoke("rotate", {skill::Angle{0.5}});

#include <functional>
#include <initializer_list>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/wplang/skill_types.hpp"
#include "wpca/wplang/skills.hpp"
#include "wpca/wplang/standard_skills.hpp"

namespace wpca::lang {

class SkillRegistry {
 public:
  using Result = Expected<std::monostate>;

  // The standard skills, none bound.
  SkillRegistry();
  // Other declarations (e.g. a manifest loaded from a file), none bound.
  explicit SkillRegistry(SkillManifest declarations);

  // Binds `fn` to the standard skill `Name`: a function whose signature does
  // not match the declaration does not compile.
  template <skill::Name N, typename F>
  Result bind(F fn) {
    constexpr std::size_t index = skill::standard_index(N.view());
    static_assert(index < skill::kStandardSkillCount, "bind<Name>: no standard skill of this name (standard_skills.hpp)");
    if constexpr (index < skill::kStandardSkillCount) {
      using Declared = typename std::remove_cvref_t<decltype(std::get<index>(skill::kStandardSkills))>::Signature;
      static_assert(skill::Implements<F, Declared>,
                    "bind<Name>: the function's signature does not match the skill's declared signature "
                    "(standard_skills.hpp); parameters may be taken by value or const&, the result may be Expected<R>");
      if constexpr (skill::Implements<F, Declared>) return bind(N.view(), std::move(fn));
    }
    return Error{ErrorCode::Internal, "unreachable"};
  }

  // Binds `fn` to the declared skill `name`. A function whose parameter or
  // result kinds differ from the declaration gives an Error naming the skill,
  // the declared signature and the given one; so do an undeclared name and a
  // second binding. Types without a skill kind do not compile.
  template <typename F>
  Result bind(std::string_view name, F fn) {
    static_assert(skill::FixedSignature<F>,
                  "bind: the function needs one fixed signature (not a generic lambda or an overload set)");
    if constexpr (skill::FixedSignature<F>) {
      static_assert(skill::SkillFunction<F>,
                    "bind: every parameter and the result need a skill kind; parameters double, Length, Angle, bool, "
                    "std::string, Vector, BeliefRef, WpRef, PlaneRef, LineRef, PointRef, PoseRef, Value (any), by value "
                    "or const&; results Action, bool, double, Length, Angle, PlaneRef, LineRef, PointRef, PoseRef, WpRef "
                    "or Expected of one");
      if constexpr (skill::SkillFunction<F>)
        return attach(name, skill::param_kinds_of<F>(), skill::result_kind_of<F>(), wrap(std::move(fn)));
    }
    return Error{ErrorCode::Internal, "unreachable"};
  }

  [[nodiscard]] const SkillManifest& declarations() const { return declarations_; }
  [[nodiscard]] bool is_bound(std::string_view name) const { return bound_.find(name) != bound_.end(); }
  // The declared skills that have no implementation yet, in declaration order.
  [[nodiscard]] std::vector<std::string> unbound() const;

  // Calls the skill bound to `name`. The arguments must match the declared
  // parameters in number and kind (`any` takes every kind).
  [[nodiscard]] Expected<skill::Value> invoke(std::string_view name, std::span<const skill::Value> args) const;
  [[nodiscard]] Expected<skill::Value> invoke(std::string_view name, std::initializer_list<skill::Value> args) const {
    return invoke(name, std::span<const skill::Value>(args.begin(), args.size()));
  }

 private:
  using Impl = std::function<Expected<skill::Value>(std::span<const skill::Value>)>;

  Result attach(std::string_view name, const std::vector<std::string>& param_kinds, const std::string& result_kind, Impl impl);

  template <typename T>
  static const T& argument(const skill::Value& v) {
    if constexpr (std::is_same_v<T, skill::Value>)
      return v;
    else
      return std::get<T>(v);  // invoke has checked the kind
  }

  template <typename F>
  static Impl wrap(F fn) {
    using C = skill::Callable<std::decay_t<F>>;
    using Params = typename C::params;
    return [fn = std::move(fn)](std::span<const skill::Value> args) mutable -> Expected<skill::Value> {
      return [&]<std::size_t... I>(std::index_sequence<I...>) -> Expected<skill::Value> {
        using R = typename C::result;
        using V = typename skill::Unwrap<R>::type;
        if constexpr (std::is_same_v<R, V>) {
          return skill::Value{std::in_place_type<V>, fn(argument<std::remove_cvref_t<std::tuple_element_t<I, Params>>>(args[I])...)};
        } else {
          R r = fn(argument<std::remove_cvref_t<std::tuple_element_t<I, Params>>>(args[I])...);
          if (!r) return r.error();
          return skill::Value{std::in_place_type<V>, std::move(*r)};
        }
      }(std::make_index_sequence<std::tuple_size_v<Params>>{});
    };
  }

  SkillManifest declarations_;
  std::map<std::string, Impl, std::less<>> bound_;
};

}  // namespace wpca::lang
