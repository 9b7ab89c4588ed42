#include "wpca/wplang/skill_registry.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace wpca::lang {

namespace skill {

namespace {
template <typename... T>
std::vector<std::string> names_of(bool param, std::variant<T...>*) {
  std::vector<std::string> out;
  auto add = [&](bool has, std::string_view name) {
    if (has) out.emplace_back(name);
  };
  (add(param ? Kind<T>::param : Kind<T>::result, Kind<T>::name), ...);
  return out;
}
}  // namespace

const std::vector<std::string>& param_kinds() {
  static const std::vector<std::string> kinds = [] {
    auto k = names_of(true, static_cast<Value*>(nullptr));
    k.emplace_back(Kind<Value>::name);  // any: the variant itself
    return k;
  }();
  return kinds;
}

const std::vector<std::string>& result_kinds() {
  static const std::vector<std::string> kinds = names_of(false, static_cast<Value*>(nullptr));
  return kinds;
}

std::string_view kind_of(const Value& value) {
  return std::visit([](const auto& v) { return Kind<std::decay_t<decltype(v)>>::name; }, value);
}

std::vector<Skill> standard_skills() {
  return std::apply([](const auto&... def) { return std::vector<Skill>{def.declaration()...}; }, kStandardSkills);
}

}  // namespace skill

namespace {
std::string kinds_signature(const std::vector<std::string>& params, const std::string& result) {
  std::string out = "(";
  for (std::size_t i = 0; i < params.size(); ++i) out += (i ? ", " : "") + params[i];
  return out + ") -> " + result;
}

SkillManifest standard_manifest() {
  auto manifest = SkillManifest::from_skills(skill::standard_skills(), "standard_skills.hpp");
  // The kinds come from the traits and the names are checked at compile time,
  // so this holds by construction.
  if (!manifest) throw std::logic_error(manifest.error().message);
  return std::move(*manifest);
}
}  // namespace

SkillRegistry::SkillRegistry() : declarations_(standard_manifest()) {}

SkillRegistry::SkillRegistry(SkillManifest declarations) : declarations_(std::move(declarations)) {}

std::vector<std::string> SkillRegistry::unbound() const {
  std::vector<std::string> out;
  for (const auto& s : declarations_.skills())
    if (!is_bound(s.name)) out.push_back(s.name);
  return out;
}

SkillRegistry::Result SkillRegistry::attach(std::string_view name, const std::vector<std::string>& param_kinds,
                                            const std::string& result_kind, Impl impl) {
  const std::string given = kinds_signature(param_kinds, result_kind);
  const Skill* skill = declarations_.find(std::string(name));
  if (!skill) {
    const std::string guess = declarations_.closest(std::string(name));
    return Error{ErrorCode::NotFound, fmt::format("cannot bind skill '{}' {}: no skill of that name is declared{}", name, given,
                             guess.empty() ? "" : fmt::format("; did you mean '{}'?", guess))};
  }
  std::vector<std::string> declared;
  for (const auto& p : skill->params) declared.push_back(p.type);
  if (declared != param_kinds || skill->returns != result_kind)
    return Error{ErrorCode::Invalid, fmt::format("cannot bind skill '{}': it is declared {}, but the function is {}", skill->name, signature(*skill),
                             given)};
  if (is_bound(name)) return Error{ErrorCode::Invalid, fmt::format("cannot bind skill '{}': it is bound already", skill->name)};
  bound_.emplace(std::string(name), std::move(impl));
  return std::monostate{};
}

Expected<skill::Value> SkillRegistry::invoke(std::string_view name, std::span<const skill::Value> args) const {
  const Skill* skill = declarations_.find(std::string(name));
  if (!skill) return Error{ErrorCode::NotFound, fmt::format("unknown skill '{}'", name)};
  const auto it = bound_.find(name);
  if (it == bound_.end()) return Error{ErrorCode::Unsupported, fmt::format("skill '{}' is declared but has no implementation bound", skill->name)};
  if (args.size() != skill->params.size())
    return Error{ErrorCode::Invalid, fmt::format("skill '{}' takes {} argument{}, {} given: {}", skill->name, skill->params.size(),
                             skill->params.size() == 1 ? "" : "s", args.size(), signature(*skill))};
  for (std::size_t i = 0; i < args.size(); ++i) {
    const SkillParam& p = skill->params[i];
    const std::string_view given = skill::kind_of(args[i]);
    if (p.type != "any" && p.type != given)
      return Error{ErrorCode::Invalid, fmt::format("argument {} ('{}') of skill '{}' must be {} {}, got {}", i + 1, p.name, skill->name,
                               p.type == "angle" || p.type == "action" ? "an" : "a", p.type, given)};
  }
  return it->second(args);
}

}  // namespace wpca::lang
