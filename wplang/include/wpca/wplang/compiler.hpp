#pragma once
// One compilation: scan, parse, check, and emit one back end. `wpc`, the
// fuzzer and the tests all go through this.

#include <string>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/points.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/skills.hpp"

namespace wpca::lang {

enum class Emit { Summary, Check, Tokens, Ast, Tree, Canonical, Points, Plan, Query, Bn };

[[nodiscard]] const std::vector<std::pair<std::string, Emit>>& emit_names();

struct CompileOptions {
  Emit emit = Emit::Summary;
  Spelling spelling = Spelling::Ascii;
  const SkillManifest* skills = nullptr;  // required for program files
  PointOptions points;
  std::string evidence;  // --emit=bn: "1=true,1.1.1=true"
  std::string only;      // restrict tree/points/bn to one shape
  // `import "path";` reads files relative to the input; off, each import is
  // an error ("imports are not allowed here"), and no file is read (the fuzzer).
  bool allow_imports = true;
};

struct CompileResult {
  std::string output;       // the emitted text
  std::string diagnostics;  // rendered diagnostics
  int exit_code = 0;        // 0 ok, 1 diagnostics, 2 usage
};

// `expression`: the text is one WP expression or WPCS string (wpc -e).
[[nodiscard]] CompileResult compile(const SourceFile& file, const CompileOptions& options, bool expression = false);

// Reads, parses and checks a .wp file (default skill manifest). On any
// error, the rendered diagnostics are the Error's message. The program's
// source ranges are not to be rendered afterwards (the file text is gone).
[[nodiscard]] Expected<Program> load_program(const std::string& path);

}  // namespace wpca::lang
