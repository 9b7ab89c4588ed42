// Reading skill manifests: malformed files are errors naming the file and the
// field (never an exception), and the default manifest is found beside the
// binaries or through $WPCA_SKILLS, not at a source-tree path.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/skills.hpp"

namespace wpca::lang {
namespace {

// The error from_json gives for `skills` (the body of the "skills" array).
std::string error_for(const std::string& skills) {
  auto m = SkillManifest::from_json(R"({"skills": [)" + skills + "]}", "bad.json");
  if (m) return "(no error)";
  return m.error().message;
}

TEST(SkillManifestErrors, ReturnsNotAString) {
  // This aborted wpc (exit 134) when nlohmann's value() threw type_error.
  EXPECT_EQ(error_for(R"({"name": "take_data", "returns": 5})"),
            "bad.json: skills[0].returns (take_data): must be a string, not a number (5)");
}

TEST(SkillManifestErrors, DocNotAString) {
  EXPECT_EQ(error_for(R"({"name": "nothing"}, {"name": "rotate", "doc": 3})"),
            "bad.json: skills[1].doc (rotate): must be a string, not a number (3)");
}

TEST(SkillManifestErrors, NameMissingOrNotAString) {
  EXPECT_EQ(error_for(R"({"returns": "bool"})"), "bad.json: skills[0]: missing \"name\" (a string)");
  EXPECT_EQ(error_for(R"({"name": ["rotate"]})"), "bad.json: skills[0].name: must be a string, not an array");
  EXPECT_EQ(error_for(R"({"name": ""})"), "bad.json: skills[0].name: must not be empty");
}

TEST(SkillManifestErrors, SkillNotAnObject) {
  EXPECT_EQ(error_for(R"("rotate")"),
            "bad.json: skills[0]: must be an object {\"name\": ..., \"params\": [...], \"returns\": ..., \"doc\": ...}, "
            "not a string (\"rotate\")");
}

TEST(SkillManifestErrors, ParamsNotAnArray) {
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": {"name": "angle", "type": "angle"}})"),
            "bad.json: skills[0].params (rotate): must be an array, not an object");
}

TEST(SkillManifestErrors, ParamNotAnObject) {
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": ["angle"]})"),
            "bad.json: skills[0].params[0] (rotate): must be an object {\"name\": ..., \"type\": ...}, not a string (\"angle\")");
}

TEST(SkillManifestErrors, ParamFieldsMissingOrNotStrings) {
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": [{"name": "angle"}]})"),
            "bad.json: skills[0].params[0] (rotate): missing \"type\" (a string)");
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": [{"name": "a", "type": "angle"}, {"name": 1, "type": "angle"}]})"),
            "bad.json: skills[0].params[1].name (rotate): must be a string, not a number (1)");
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": [{"name": "angle", "type": null}]})"),
            "bad.json: skills[0].params[0].type (rotate): must be a string, not null");
}

TEST(SkillManifestErrors, UnknownKindsAndFields) {
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": [{"name": "angle", "type": "degrees"}]})"),
            "bad.json: skills[0].params[0].type (rotate): unknown parameter type 'degrees' (known: number, bool, string, "
            "length, angle, vector, belief, wp, plane, line, point, pose, target, query, any)");
  EXPECT_EQ(error_for(R"({"name": "rotate", "returns": "string"})"),
            "bad.json: skills[0].returns (rotate): unknown return type 'string' (known: number, bool, length, angle, belief, "
            "wp, plane, line, point, pose, action)");
  // A misspelt key would otherwise silently default ("returns" to action).
  EXPECT_EQ(error_for(R"({"name": "localized", "retuns": "bool"})"),
            "bad.json: skills[0] (localized): unknown field \"retuns\" (known: name, params, returns, doc)");
  EXPECT_EQ(error_for(R"({"name": "rotate", "params": [{"name": "angle", "type": "angle", "unit": "deg"}]})"),
            "bad.json: skills[0].params[0] (rotate): unknown field \"unit\" (known: name, type)");
}

TEST(SkillManifestErrors, DuplicatesAreErrors) {
  EXPECT_EQ(error_for(R"({"name": "a"}, {"name": "a"})"), "bad.json: skills[1].name: skill 'a' is listed twice");
  EXPECT_EQ(error_for(R"({"name": "a", "params": [{"name": "x", "type": "number"}, {"name": "x", "type": "bool"}]})"),
            "bad.json: skills[0].params[1].name (a): parameter 'x' is listed twice");
}

TEST(SkillManifestErrors, DocumentShape) {
  auto text = [](const std::string& json) {
    auto m = SkillManifest::from_json(json, "bad.json");
    return m ? std::string("(no error)") : m.error().message;
  };
  EXPECT_EQ(text("{\"skills\":\n [}"),
            "bad.json: the skill manifest is not valid JSON: parse error at line 2, column 3: syntax error while parsing "
            "value - unexpected '}'; expected '[', '{', or a literal");
  EXPECT_EQ(text("[]"), "bad.json: the skill manifest must be an object {\"skills\": [...]}, not an array");
  EXPECT_EQ(text("{}"), "bad.json: the skill manifest needs a \"skills\" array");
  EXPECT_EQ(text(R"({"skills": "all"})"), "bad.json: skills: must be an array, not a string (\"all\")");
}

TEST(SkillManifestErrors, DefaultsForOptionalFields) {
  auto m = SkillManifest::from_json(R"({"skills": [{"name": "wait"}]})", "ok.json");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(signature(m->skills()[0]), "wait() -> action");
  EXPECT_EQ(m->skills()[0].doc, "");
}

// ---- where the default manifest is -----------------------------------------
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::optional<std::string>& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      setenv(name, value->c_str(), 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

TEST(SkillManifestDefault, FoundBesideTheBinariesNotInTheSourceTree) {
  const ScopedEnv env("WPCA_SKILLS", std::nullopt);
  const std::filesystem::path path = SkillManifest::default_path();
  EXPECT_EQ(path.filename(), "skills.json");
  EXPECT_EQ(path.parent_path().filename(), "wpca");
  EXPECT_EQ(path.parent_path().parent_path().filename(), "share");
  EXPECT_NE(path, std::filesystem::path(WPCA_SOURCE_DIR "/wplang/skills.json"));
  // The build copies the committed manifest there.
  ASSERT_TRUE(std::filesystem::is_regular_file(path)) << path;
  EXPECT_EQ(read_file(path), read_file(WPCA_SOURCE_DIR "/wplang/skills.json"));
  // It sits under an ancestor of this test binary's folder.
  const auto exe = std::filesystem::read_symlink("/proc/self/exe");
  const auto prefix = path.parent_path().parent_path().parent_path();
  EXPECT_EQ(exe.string().rfind(prefix.string() + "/", 0), 0u) << exe << " is not under " << prefix;
  // --help describes the rule, not this checkout's path.
  EXPECT_EQ(std::string(SkillManifest::default_description()).find(WPCA_SOURCE_DIR), std::string::npos);
}

TEST(SkillManifestDefault, EnvironmentOverrides) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "wpca_skill_manifest_test_env.json";
  {
    std::ofstream out(file, std::ios::binary);
    out << R"({"skills": [{"name": "only_this", "returns": "bool"}]})";
  }
  {
    const ScopedEnv env("WPCA_SKILLS", file.string());
    EXPECT_EQ(SkillManifest::default_path(), file.string());
    auto m = SkillManifest::load_default();
    ASSERT_TRUE(m) << m.error().message;
    ASSERT_EQ(m->skills().size(), 1u);
    EXPECT_EQ(m->skills()[0].name, "only_this");
  }
  std::filesystem::remove(file);
}

TEST(SkillManifestDefault, LoadProgramFailsWhenTheManifestIsMissing) {
  // It used to carry on with an empty manifest.
  const std::string missing = (std::filesystem::temp_directory_path() / "wpca_no_such_manifest.json").string();
  const ScopedEnv env("WPCA_SKILLS", missing);
  auto program = load_program(WPCA_SOURCE_DIR "/examples/plans/drive_square.wp");
  ASSERT_FALSE(program);
  EXPECT_NE(program.error().message.find("cannot read the skill manifest '" + missing + "'"), std::string::npos)
      << program.error().message;
  EXPECT_NE(program.error().message.find("drive_square.wp"), std::string::npos) << program.error().message;
}

TEST(SkillManifestDefault, LoadProgramReportsAMalformedManifest) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "wpca_skill_manifest_test_bad.json";
  {
    std::ofstream out(file, std::ios::binary);
    out << R"({"skills": [{"name": "take_data", "returns": 5}]})";
  }
  {
    const ScopedEnv env("WPCA_SKILLS", file.string());
    auto program = load_program(WPCA_SOURCE_DIR "/examples/plans/drive_square.wp");
    ASSERT_FALSE(program);
    EXPECT_NE(program.error().message.find(file.string() + ": skills[0].returns (take_data): must be a string"),
              std::string::npos)
        << program.error().message;
  }
  std::filesystem::remove(file);
}

TEST(SkillManifestDefault, LoadProgramUsesTheDefaultManifest) {
  const ScopedEnv env("WPCA_SKILLS", std::nullopt);
  auto program = load_program(WPCA_SOURCE_DIR "/examples/plans/drive_square.wp");
  EXPECT_TRUE(program) << program.error().message;
}

}  // namespace
}  // namespace wpca::lang
