#pragma once
// The skill manifest: names and signatures of the skills the executor
// registers (DESIGN.md §4.2). Plans are checked against it at compile time.

#include <string>
#include <vector>

#include "wpca/wplang/expected.hpp"

namespace wpca::lang {

struct SkillParam {
  std::string name;
  std::string type;  // number length angle bool string vector belief wp plane line point pose any
};

struct Skill {
  std::string name;
  std::vector<SkillParam> params;
  std::string returns;  // action bool number length angle plane line point pose wp
  std::string doc;
};

class SkillManifest {
 public:
  // JSON: {"skills": [{"name": "...", "params": [{"name": "...", "type": "..."}], "returns": "...", "doc": "..."}]}
  static Expected<SkillManifest> from_json(const std::string& text, const std::string& origin);
  static Expected<SkillManifest> load(const std::string& path);
  // The manifest shipped with wplang (wplang/skills.json).
  static Expected<SkillManifest> load_default();
  static const std::string& default_path();

  [[nodiscard]] const Skill* find(const std::string& name) const;
  // The known name closest to `name` (for "did you mean"), or empty.
  [[nodiscard]] std::string closest(const std::string& name) const;
  [[nodiscard]] const std::vector<Skill>& skills() const { return skills_; }

 private:
  std::vector<Skill> skills_;
};

[[nodiscard]] std::string signature(const Skill& skill);

}  // namespace wpca::lang
