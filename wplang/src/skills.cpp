#include "wpca/wplang/skills.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "wpca/core/paths.hpp"
#include "wpca/wplang/skill_types.hpp"

namespace wpca::lang {

namespace {

std::set<std::string> as_set(const std::vector<std::string>& names) { return {names.begin(), names.end()}; }
const std::set<std::string>& param_types() {
  static const std::set<std::string> types = as_set(skill::param_kinds());
  return types;
}
const std::set<std::string>& return_types() {
  static const std::set<std::string> types = as_set(skill::result_kinds());
  return types;
}
std::string listing(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "a number (5)", "an array", ...: what was found where a field was expected.
std::string found(const nlohmann::json& j) {
  const std::string type = j.type_name();
  const std::string article = type == "array" || type == "object" ? "an " : type == "null" ? "" : "a ";
  if (j.is_primitive() && !j.is_null()) return article + type + " (" + j.dump() + ")";
  return article + type;
}

// `skill` (the skill's name, once known) is named after the field.
Expected<std::string> string_field(const nlohmann::json& object, const char* key, const std::string& at,
                                   const std::string& skill, const std::string& fallback, bool required) {
  const std::string of = skill.empty() ? "" : " (" + skill + ")";
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) return Error{ErrorCode::Invalid, fmt::format("{}{}: missing \"{}\" (a string)", at, of, key)};
    return fallback;
  }
  if (!it->is_string()) return Error{ErrorCode::Invalid, fmt::format("{}.{}{}: must be a string, not {}", at, key, of, found(*it))};
  return it->get<std::string>();
}

// Kinds, duplicates and names: the checks shared by files and code.
Expected<std::monostate> check_skill(const Skill& skill, const std::string& where) {
  if (skill.name.empty()) return Error{ErrorCode::Invalid, fmt::format("{}.name: must not be empty", where)};
  if (!return_types().count(skill.returns))
    return Error{ErrorCode::Invalid, fmt::format("{}.returns ({}): unknown return type '{}' (known: {})", where, skill.name, skill.returns,
                             listing(skill::result_kinds()))};
  std::set<std::string> names;
  for (std::size_t i = 0; i < skill.params.size(); ++i) {
    const SkillParam& p = skill.params[i];
    const std::string at = fmt::format("{}.params[{}]", where, i);
    if (p.name.empty()) return Error{ErrorCode::Invalid, fmt::format("{}.name ({}): must not be empty", at, skill.name)};
    if (!param_types().count(p.type))
      return Error{ErrorCode::Invalid, fmt::format("{}.type ({}): unknown parameter type '{}' (known: {})", at, skill.name, p.type,
                               listing(skill::param_kinds()))};
    if (!names.insert(p.name).second)
      return Error{ErrorCode::Invalid, fmt::format("{}.name ({}): parameter '{}' is listed twice", at, skill.name, p.name)};
  }
  return std::monostate{};
}

}  // namespace

Expected<SkillManifest> SkillManifest::from_skills(std::vector<Skill> skills, const std::string& origin) {
  SkillManifest manifest;
  for (std::size_t i = 0; i < skills.size(); ++i) {
    const std::string where = fmt::format("{}: skills[{}]", origin, i);
    if (auto ok = check_skill(skills[i], where); !ok) return ok.error();
    if (manifest.find(skills[i].name))
      return Error{ErrorCode::Invalid, fmt::format("{}.name: skill '{}' is listed twice", where, skills[i].name)};
    manifest.skills_.push_back(std::move(skills[i]));
  }
  return manifest;
}

Expected<SkillManifest> SkillManifest::from_json(const std::string& text, const std::string& origin) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 9: ..."
    const std::string what = e.what();
    const auto detail = what.find("] ");
    return Error{ErrorCode::Parse, fmt::format("{}: the skill manifest is not valid JSON: {}", origin,
                             detail == std::string::npos ? what : what.substr(detail + 2))};
  }
  if (!doc.is_object()) return Error{ErrorCode::Invalid, fmt::format("{}: the skill manifest must be an object {{\"skills\": [...]}}, not {}", origin, found(doc))};
  const auto list = doc.find("skills");
  if (list == doc.end()) return Error{ErrorCode::Invalid, fmt::format("{}: the skill manifest needs a \"skills\" array", origin)};
  if (!list->is_array()) return Error{ErrorCode::Invalid, fmt::format("{}: skills: must be an array, not {}", origin, found(*list))};
  std::vector<Skill> skills;
  std::size_t index = 0;
  for (const auto& entry : *list) {
    const std::string at = fmt::format("{}: skills[{}]", origin, index++);
    if (!entry.is_object())
      return Error{ErrorCode::Invalid, fmt::format("{}: must be an object {{\"name\": ..., \"params\": [...], \"returns\": ..., \"doc\": ...}}, not {}",
                               at, found(entry))};
    auto name = string_field(entry, "name", at, "", "", true);
    if (!name) return name.error();
    Skill skill;
    skill.name = *name;
    for (const auto& [key, _] : entry.items())
      if (key != "name" && key != "params" && key != "returns" && key != "doc")
        return Error{ErrorCode::Invalid, fmt::format("{} ({}): unknown field \"{}\" (known: name, params, returns, doc)", at, skill.name, key)};
    auto returns = string_field(entry, "returns", at, skill.name, "action", false);
    if (!returns) return returns.error();
    auto doc_text = string_field(entry, "doc", at, skill.name, "", false);
    if (!doc_text) return doc_text.error();
    skill.returns = *returns;
    skill.doc = *doc_text;
    if (const auto params = entry.find("params"); params != entry.end()) {
      if (!params->is_array())
        return Error{ErrorCode::Invalid, fmt::format("{}.params ({}): must be an array, not {}", at, skill.name, found(*params))};
      std::size_t i = 0;
      for (const auto& p : *params) {
        const std::string pat = fmt::format("{}.params[{}]", at, i++);
        if (!p.is_object())
          return Error{ErrorCode::Invalid, fmt::format("{} ({}): must be an object {{\"name\": ..., \"type\": ...}}, not {}", pat, skill.name, found(p))};
        for (const auto& [key, _] : p.items())
          if (key != "name" && key != "type")
            return Error{ErrorCode::Invalid, fmt::format("{} ({}): unknown field \"{}\" (known: name, type)", pat, skill.name, key)};
        auto pname = string_field(p, "name", pat, skill.name, "", true);
        if (!pname) return pname.error();
        auto ptype = string_field(p, "type", pat, skill.name, "", true);
        if (!ptype) return ptype.error();
        skill.params.push_back({*pname, *ptype});
      }
    }
    skills.push_back(std::move(skill));
  }
  return from_skills(std::move(skills), origin);
}

Expected<SkillManifest> SkillManifest::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::Io, fmt::format("cannot read the skill manifest '{}'", path)};
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_json(buffer.str(), path);
}

namespace {
constexpr const char* kManifestBesideBinaries = "share/wpca/skills.json";
}  // namespace

std::string SkillManifest::default_path() {
  if (const char* env = std::getenv("WPCA_SKILLS"); env && *env) return env;
  return find_beside_binaries(kManifestBesideBinaries);
}

const char* SkillManifest::default_description() {
  return "$WPCA_SKILLS, else <executable's folder>/../share/wpca/skills.json";
}

Expected<SkillManifest> SkillManifest::load_default() {
  const std::string path = default_path();
  auto manifest = load(path);
  const char* env = std::getenv("WPCA_SKILLS");
  if (!manifest && !(env && *env))
    return Error{manifest.error().code, manifest.error().message + " (the default skill manifest; set WPCA_SKILLS=FILE to read another)"};
  return manifest;
}

std::string SkillManifest::to_json() const {
  auto quote = [](const std::string& s) { return nlohmann::json(s).dump(); };
  std::string out = "{\n  \"skills\": [\n";
  for (std::size_t i = 0; i < skills_.size(); ++i) {
    const Skill& s = skills_[i];
    std::string params;
    for (const auto& p : s.params)
      params += fmt::format("{}{{\"name\": {}, \"type\": {}}}", params.empty() ? "" : ", ", quote(p.name), quote(p.type));
    out += fmt::format("    {{\"name\": {}, \"params\": [{}], \"returns\": {}, \"doc\": {}}}{}\n", quote(s.name), params,
                       quote(s.returns), quote(s.doc), i + 1 < skills_.size() ? "," : "");
  }
  return out + "  ]\n}\n";
}

const Skill* SkillManifest::find(const std::string& name) const {
  for (const auto& s : skills_)
    if (s.name == name) return &s;
  return nullptr;
}

std::string SkillManifest::closest(const std::string& name) const {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const auto& s : skills_) {
    const std::size_t d = edit_distance(name, s.name);
    if (d < best_distance) {
      best_distance = d;
      best = s.name;
    }
  }
  return best;
}

std::string signature(const Skill& skill) {
  std::string out = skill.name + "(";
  for (std::size_t i = 0; i < skill.params.size(); ++i) {
    if (i) out += ", ";
    out += skill.params[i].name + ": " + skill.params[i].type;
  }
  return out + ") -> " + skill.returns;
}

}  // namespace wpca::lang
