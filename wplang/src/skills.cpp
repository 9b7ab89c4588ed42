#include "wpca/wplang/skills.hpp"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace wpca::lang {

namespace {
const std::set<std::string>& param_types() {
  static const std::set<std::string> types{"number", "length", "angle", "bool",  "string", "vector", "belief",
                                           "wp",     "plane",  "line",  "point", "pose",   "any"};
  return types;
}
const std::set<std::string>& return_types() {
  static const std::set<std::string> types{"action", "bool",  "number", "length", "angle",
                                           "plane",  "line",  "point",  "pose",   "wp"};
  return types;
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
}  // namespace

Expected<SkillManifest> SkillManifest::from_json(const std::string& text, const std::string& origin) {
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Error{fmt::format("{}: the skill manifest is not valid JSON", origin), {}};
  if (!doc.is_object() || !doc.contains("skills") || !doc["skills"].is_array())
    return Error{fmt::format("{}: the skill manifest needs a \"skills\" array", origin), {}};
  SkillManifest manifest;
  std::size_t index = 0;
  for (const auto& entry : doc["skills"]) {
    const std::string where = fmt::format("{}: skills[{}]", origin, index++);
    if (!entry.is_object() || !entry.contains("name") || !entry["name"].is_string())
      return Error{where + ": every skill needs a \"name\" string", {}};
    Skill skill;
    skill.name = entry["name"].get<std::string>();
    skill.returns = entry.value("returns", std::string("action"));
    skill.doc = entry.value("doc", std::string());
    if (!return_types().count(skill.returns))
      return Error{fmt::format("{} ({}): unknown return type '{}'", where, skill.name, skill.returns), {}};
    if (entry.contains("params")) {
      if (!entry["params"].is_array()) return Error{where + ": \"params\" must be an array", {}};
      for (const auto& p : entry["params"]) {
        if (!p.is_object() || !p.contains("name") || !p.contains("type") || !p["name"].is_string() ||
            !p["type"].is_string())
          return Error{fmt::format("{} ({}): every parameter needs \"name\" and \"type\" strings", where, skill.name), {}};
        SkillParam param{p["name"].get<std::string>(), p["type"].get<std::string>()};
        if (!param_types().count(param.type))
          return Error{fmt::format("{} ({}): unknown parameter type '{}'", where, skill.name, param.type), {}};
        skill.params.push_back(std::move(param));
      }
    }
    if (manifest.find(skill.name)) return Error{fmt::format("{}: skill '{}' is listed twice", where, skill.name), {}};
    manifest.skills_.push_back(std::move(skill));
  }
  return manifest;
}

Expected<SkillManifest> SkillManifest::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{fmt::format("cannot read the skill manifest '{}'", path), {}};
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_json(buffer.str(), path);
}

const std::string& SkillManifest::default_path() {
  static const std::string path = WPCA_DEFAULT_SKILLS;
  return path;
}

Expected<SkillManifest> SkillManifest::load_default() { return load(default_path()); }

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
