// libFuzzer target for the whole WP front end: scanning, parsing, checking
// and every back end, on program files and on single expressions. Also
// asserts the round-trip property on every program that parses cleanly.
//
// Speed matters more than breadth per input (thousands of inputs/s): each
// input is parsed once for the round trip and compiled once, through ONE back
// end. The whole input is the WP text (so the seeds and the dictionary stay
// plain WP); which back end, program or expression, and which spelling are
// picked from the last byte mixed with the size, so over the corpus (and
// under mutation) every back end is reached. Imports are off: an input never
// reads the machine's files.
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"

namespace {
using wpca::lang::Emit;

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

// Every (back end, input kind) pair that does something: plan and query need
// a program file.
struct Target {
  Emit emit;
  bool expression;
};
constexpr std::array<Target, 18> kTargets{{
    {Emit::Summary, false}, {Emit::Check, false}, {Emit::Tokens, false}, {Emit::Ast, false},    {Emit::Tree, false},
    {Emit::Canonical, false}, {Emit::Points, false}, {Emit::Plan, false},  {Emit::Query, false}, {Emit::Bn, false},
    {Emit::Summary, true},  {Emit::Tokens, true},  {Emit::Ast, true},     {Emit::Tree, true},   {Emit::Canonical, true},
    {Emit::Points, true},   {Emit::Bn, true},      {Emit::Check, true},
}};

void round_trip(const wpca::lang::Program& program, wpca::lang::Spelling spelling) {
  using namespace wpca::lang;
  const SourceFile printed{"printed.wp", print(program, spelling)};
  DiagnosticSink again_sink;
  auto again = parse_program(printed, again_sink);
  if (!again || again_sink.has_errors() || !(*again == program)) {
    std::fprintf(stderr, "round trip failed:\n%s\n%s\n", printed.text.c_str(), again_sink.render(printed.text).c_str());
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace wpca::lang;
  const SourceFile file{"fuzz.wp", std::string(reinterpret_cast<const char*>(data), size)};
  // The selector: the last byte, mixed with the size so that seeds that all
  // end in '\n' still spread over the targets.
  const std::size_t selector = (size ? data[size - 1] : 0u) * 131u + size;
  const Target target = kTargets[selector % kTargets.size()];
  const Spelling spelling = (selector / kTargets.size()) % 2 ? Spelling::Unicode : Spelling::Ascii;

  // Round trip: whatever parses cleanly prints to text that parses to the same AST.
  if (!target.expression) {
    DiagnosticSink sink;
    auto program = parse_program(file, sink);
    if (program && !sink.has_errors()) round_trip(*program, spelling);
  }

  CompileOptions options;
  options.emit = target.emit;
  options.spelling = spelling;
  options.skills = &skills();
  options.allow_imports = false;
  options.points.max_points = 300;  // small sets: the generator's limits are what is tested
  options.points.step_m = 0.25;
  options.evidence = "1=true";
  (void)compile(file, options, target.expression);
  return 0;
}
