// libFuzzer target for the whole WP front end: scanning, parsing, checking
// and every back end, on program files and on single expressions. Also
// asserts the round-trip property on every input that compiles.
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"

namespace {
const wpca::lang::SkillManifest& skills() {
  static const wpca::lang::SkillManifest manifest = [] {
    auto m = wpca::lang::SkillManifest::load_default();
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      std::abort();
    }
    return *m;
  }();
  return manifest;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace wpca::lang;
  const SourceFile file{"fuzz.wp", std::string(reinterpret_cast<const char*>(data), size)};
  CompileOptions options;
  options.skills = &skills();
  options.points.max_points = 2000;
  options.points.step_m = 0.25;
  options.evidence = "1=true";
  for (Emit emit : {Emit::Tokens, Emit::Ast, Emit::Canonical, Emit::Tree, Emit::Points, Emit::Plan, Emit::Query, Emit::Bn, Emit::Summary}) {
    options.emit = emit;
    (void)compile(file, options, false);
    (void)compile(file, options, true);
  }
  // Round trip: whatever parses cleanly prints to text that parses to the same AST.
  DiagnosticSink sink;
  auto program = parse_program(file, sink);
  if (program && !sink.has_errors()) {
    for (Spelling s : {Spelling::Ascii, Spelling::Unicode}) {
      const SourceFile printed{"printed.wp", print(*program, s)};
      DiagnosticSink again_sink;
      auto again = parse_program(printed, again_sink);
      if (!again || again_sink.has_errors() || !(*again == *program)) {
        std::fprintf(stderr, "round trip failed:\n%s\n%s\n", printed.text.c_str(), again_sink.render(printed.text).c_str());
        std::abort();
      }
    }
  }
  return 0;
}
