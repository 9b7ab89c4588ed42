// Compiled by ctest, not built: binding a function whose signature does not
// match the declaration is a compile-time error (skills/bind_mismatch_*).
// With -DWPCA_BIND_MATCHING the same code binds a matching function and must
// compile, so the negative test fails for the right reason only.
#include "wpca/wplang/skill_registry.hpp"

using namespace wpca::lang;

int main() {
  SkillRegistry registry;
#ifdef WPCA_BIND_MATCHING
  auto bound = registry.bind<"rotate">([](skill::Angle) { return skill::Action{}; });
#else
  // rotate is declared rotate(angle: angle) -> action; a length is not an angle.
  auto bound = registry.bind<"rotate">([](skill::Length) { return skill::Action{}; });
#endif
  return bound ? 0 : 1;
}
