// wpc — the WP language compiler (docs/language.md).
//   wpc FILE...              summary of what each file declares
//   wpc --emit=plan FILE     JSON plan IR;  see --help for every back end
//   wpc -e 'e wr Z2 wr R wr Z4' --emit=points
// Exit status: 0 ok, 1 diagnostics, 2 usage.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "wpca/wplang/bayes.hpp"
#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/loader.hpp"

namespace {

// CLI11's PositiveNumber lets NaN through (and prints its range with 309
// digits): a step must be a positive, finite number.
const CLI::Validator kPositiveFinite(
    [](std::string& text) -> std::string {
      double value = 0;
      std::size_t used = 0;
      try {
        value = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) return fmt::format("'{}' is not a number", text);
      if (!std::isfinite(value) || value <= 0) return fmt::format("must be a positive, finite number, got '{}'", text);
      return "";
    },
    "POSITIVE", "positive finite number");

bool read_all(std::istream& in, std::string& out) {
  std::ostringstream buffer;
  buffer << in.rdbuf();
  out = buffer.str();
  return !in.bad();
}

}  // namespace

namespace {
int run_wpc(int argc, char** argv) {
  using namespace wpca::lang;
  CLI::App app{"wpc: compile WP plan files (.wp) and WP expressions"};
  app.footer(
      "Examples:\n"
      "  wpc examples/robots/symmbot.wp\n"
      "  wpc --emit=plan examples/plans/drive_square.wp\n"
      "  wpc -e 'e wr Z2 wr R2 wr Z2 wr Z3' --emit=bn --evidence 1=true,1.1.1=true,1.2.1=true,1.3.1=true\n"
      "Exit status: 0 ok, 1 diagnostics, 2 usage.");
  std::vector<std::string> files;
  std::string expression;
  std::string emit_name = "summary";
  bool check_only = false, ascii = false, unicode = false;
  std::string skills_path;
  CompileOptions options;
  double angle_step_deg = 10.0;

  app.add_option("files", files, "plan files to compile ('-' reads standard input)");
  app.add_option("-e,--expr", expression, "compile one WP expression or WPCS string instead of files");
  std::vector<std::string> choices;
  for (const auto& [name, _] : emit_names()) choices.push_back(name);
  app.add_option("--emit", emit_name, "what to emit: summary, check, tokens, ast, tree, canonical, points, plan, query, bn")
      ->check(CLI::IsMember(choices))
      ->capture_default_str();
  app.add_flag("--check", check_only, "only check; print diagnostics (same as --emit=check)");
  auto* ascii_flag = app.add_flag("--ascii", ascii, "print WPs in ASCII spelling (default)");
  app.add_flag("--unicode", unicode, "print WPs in Unicode spelling (≀ ℜ ℜ² Z₄)")->excludes(ascii_flag);
  app.add_option("--skills", skills_path, "skill manifest (JSON) to check skill calls against")
      ->check(CLI::ExistingFile)
      ->default_str(SkillManifest::default_description());
  app.add_option("--step", options.points.step_m, "sampling step in metres for --emit=points/plan")
      ->check(kPositiveFinite)
      ->capture_default_str();
  app.add_option("--angle-step", angle_step_deg, "sampling step in degrees for O in --emit=points/plan")
      ->check(kPositiveFinite)
      ->capture_default_str();
  app.add_option("--evidence", options.evidence, "--emit=bn evidence: NODE=true|false,... (node ids as printed)");
  app.add_option("--shape", options.only, "restrict --emit=tree|points|bn to the shape, query or wpcs with this name");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  for (const auto& [name, emit] : emit_names())
    if (name == emit_name) options.emit = emit;
  if (check_only) options.emit = Emit::Check;
  options.spelling = unicode ? Spelling::Unicode : Spelling::Ascii;
  options.points.angle_step_rad = angle_step_deg * M_PI / 180.0;

  if (files.empty() && expression.empty()) {
    std::cerr << "wpc: no input; give plan files, '-' for standard input, or -e 'WP' (see --help)\n";
    return 2;
  }
  if (!files.empty() && !expression.empty()) {
    std::cerr << "wpc: give either files or -e, not both\n";
    return 2;
  }

  // Options the chosen back end would ignore, or that contradict each other, are usage errors.
  const auto given = [&](const char* option) { return app.count(option) > 0; };
  const Emit emit = options.emit;
  const bool samples = emit == Emit::Points || emit == Emit::Plan;
  const bool prints_wps = emit == Emit::Summary || emit == Emit::Tree || emit == Emit::Canonical || emit == Emit::Points ||
                          emit == Emit::Bn;
  std::string conflict;
  if (check_only && given("--emit") && emit_name != "check")
    conflict = fmt::format("--check is --emit=check; it cannot be combined with --emit={}", emit_name);
  else if (given("--evidence") && emit != Emit::Bn)
    conflict = "--evidence applies only to --emit=bn";
  else if (given("--shape") && !expression.empty())
    conflict = "--shape selects a declaration of a file; it cannot be used with -e";
  else if (given("--shape") && emit != Emit::Tree && emit != Emit::Points && emit != Emit::Bn)
    conflict = "--shape applies only to --emit=tree, points or bn";
  else if (given("--step") && !samples)
    conflict = "--step applies only to --emit=points and --emit=plan";
  else if (given("--angle-step") && !samples)
    conflict = "--angle-step applies only to --emit=points and --emit=plan";
  else if ((given("--ascii") || given("--unicode")) && !prints_wps)
    conflict = fmt::format("--{} applies only to back ends that print WPs (summary, tree, canonical, points, bn), not --emit={}",
                           unicode ? "unicode" : "ascii", check_only ? "check" : emit_name);
  else if (given("--skills") && !expression.empty())
    conflict = "--skills checks the plans of a file; it cannot be used with -e";
  if (conflict.empty() && given("--evidence")) {
    if (auto evidence = parse_evidence(options.evidence); !evidence) conflict = evidence.error().message;
  }
  if (!conflict.empty()) {
    std::cerr << "wpc: " << conflict << "\n";
    return 2;
  }

  auto manifest = skills_path.empty() ? SkillManifest::load_default() : SkillManifest::load(skills_path);
  if (!manifest) {
    std::cerr << "wpc: " << manifest.error().message << "\n";
    return 2;
  }
  options.skills = &*manifest;

  int status = 0;
  auto run = [&](const SourceFile& source, bool is_expression) {
    const CompileResult r = compile(source, options, is_expression);
    std::cout << r.output;
    std::cout.flush();
    std::cerr << r.diagnostics;
    status = std::max(status, r.exit_code);
  };

  if (!expression.empty()) {
    run(SourceFile{"<expr>", expression}, true);
    return status;
  }
  for (const auto& path : files) {
    SourceFile source;
    source.name = path == "-" ? "<stdin>" : path;
    if (path == "-") {
      read_all(std::cin, source.text);
    } else {
      auto text = read_source(path);  // refuses directories and files over 16 MiB
      if (!text) {
        std::cerr << "wpc: " << text.error().message << "\n";
        status = std::max(status, 2);
        continue;
      }
      source.text = std::move(*text);
    }
    run(source, false);
  }
  return status;
}
}  // namespace

// Whatever escapes (out of memory, a bug) ends with one line and exit 1, never a signal.
int main(int argc, char** argv) {
  try {
    return run_wpc(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "wpc: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "wpc: internal error\n";
  }
  return 1;
}
