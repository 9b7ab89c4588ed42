#pragma once
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/skills.hpp"

namespace wpca::lang::test {

inline const SkillManifest& skills() {
  static const SkillManifest manifest = [] {
    auto m = SkillManifest::load_default();
    if (!m) throw std::runtime_error(m.error().message);
    return *m;
  }();
  return manifest;
}

inline WpExpr parse_wp(const std::string& text) {
  DiagnosticSink sink;
  SourceFile file{"<test>", text};
  auto unit = parse_expression(file, sink);
  EXPECT_FALSE(sink.has_errors()) << sink.render(text);
  if (!unit || !unit->wp) {
    ADD_FAILURE() << "not a WP: " << text;
    return {};
  }
  return *unit->wp;
}

struct Checked {
  std::shared_ptr<SourceFile> file;  // diagnostics point at its name
  std::optional<Program> program;
  DiagnosticSink sink;
  std::string text;
  [[nodiscard]] std::string rendered() const { return sink.render(text); }
};

inline Checked check(const std::string& text) {
  Checked c;
  c.text = text;
  c.file = std::make_shared<SourceFile>(SourceFile{"test.wp", text});
  c.program = parse_program(*c.file, c.sink);
  if (c.program && !c.sink.has_errors()) check_program(*c.program, skills(), c.sink);
  return c;
}

}  // namespace wpca::lang::test
