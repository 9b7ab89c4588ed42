#pragma once
// The skill manifest: names and signatures of the skills the executor
// registers (DESIGN.md §4.2). Plans are checked against it at compile time.
// wplang/skills.json is generated from the skill registry (standard_skills.hpp,
// tools/skills_manifest.cpp); a test fails when it is out of date.

#include <string>
#include <vector>

#include "wpca/core/expected.hpp"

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
  SkillManifest() = default;

  // JSON: {"skills": [{"name": "...", "params": [{"name": "...", "type": "..."}], "returns": "...", "doc": "..."}]}
  // ("params" defaults to [], "returns" to "action", "doc" to ""). Errors
  // name `origin` and the field, e.g. "f.json: skills[2].returns (rotate): ...".
  static Expected<SkillManifest> from_json(const std::string& text, const std::string& origin);
  // The same checks (kinds, duplicates) for declarations made in code.
  static Expected<SkillManifest> from_skills(std::vector<Skill> skills, const std::string& origin);
  static Expected<SkillManifest> load(const std::string& path);
  // The manifest shipped with wplang: $WPCA_SKILLS if set, else the nearest
  // share/wpca/skills.json above the running executable's folder
  // (<prefix>/bin/wpc -> <prefix>/share/wpca/skills.json, installed or in the
  // build tree; test binaries deeper in the build tree find the same file).
  static Expected<SkillManifest> load_default();
  [[nodiscard]] static std::string default_path();
  // How default_path() is found, for --help.
  [[nodiscard]] static const char* default_description();

  // The manifest as JSON, one skill a line (the format of wplang/skills.json).
  [[nodiscard]] std::string to_json() const;

  [[nodiscard]] const Skill* find(const std::string& name) const;
  // The known name closest to `name` (for "did you mean"), or empty.
  [[nodiscard]] std::string closest(const std::string& name) const;
  [[nodiscard]] const std::vector<Skill>& skills() const { return skills_; }

 private:
  std::vector<Skill> skills_;
};

[[nodiscard]] std::string signature(const Skill& skill);

}  // namespace wpca::lang
