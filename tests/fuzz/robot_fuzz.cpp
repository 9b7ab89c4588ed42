// libFuzzer target for robot files through pose evaluation: every property
// of every robot component and every belief's value is evaluated as a pose,
// on the unchecked program and (when the checker passes) the checked one.
// Cycles and deep nesting must give an Error, never unbounded recursion.
#include <cstdint>
#include <string>

#include "wpca/robot/pose_value.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/skills.hpp"

namespace {
const wpca::lang::SkillManifest& skills() {
  static const wpca::lang::SkillManifest manifest = [] {
    auto m = wpca::lang::SkillManifest::load_default();
    return m ? *m : wpca::lang::SkillManifest{};
  }();
  return manifest;
}

void evaluate_all(const wpca::lang::Program& program) {
  for (const auto& d : program.decls) {
    if (const auto* r = std::get_if<wpca::lang::RobotDecl>(&d.body))
      for (const auto& c : r->components)
        for (const auto& p : c.properties) (void)wpca::robot::evaluate_pose(p.value, program);
    if (const auto* b = std::get_if<wpca::lang::BeliefDecl>(&d.body)) (void)wpca::robot::evaluate_pose(b->value, program);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace wpca;
  const lang::SourceFile file{"fuzz.wp", std::string(reinterpret_cast<const char*>(data), size)};
  lang::DiagnosticSink sink;
  auto program = lang::parse_program(file, sink);
  if (!program || sink.has_errors()) return 0;
  evaluate_all(*program);
  lang::check_program(*program, skills(), sink);
  if (!sink.has_errors()) evaluate_all(*program);
  return 0;
}
