#include "wpca/wplang/compiler.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <type_traits>

#include <fmt/format.h>

#include "wpca/wplang/bayes.hpp"
#include "wpca/wplang/loader.hpp"
#include "wpca/wplang/plan_ir.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::lang {

const std::vector<std::pair<std::string, Emit>>& emit_names() {
  static const std::vector<std::pair<std::string, Emit>> names{
      {"summary", Emit::Summary}, {"check", Emit::Check}, {"tokens", Emit::Tokens}, {"ast", Emit::Ast},
      {"tree", Emit::Tree},       {"canonical", Emit::Canonical}, {"points", Emit::Points}, {"plan", Emit::Plan},
      {"query", Emit::Query},     {"bn", Emit::Bn}};
  return names;
}

namespace {

struct NamedWp {
  std::string label;  // "shape square"
  WpExpr wp;
};

std::vector<NamedWp> named_wps(const Program& program, DiagnosticSink& sink) {
  std::vector<NamedWp> out;
  for (const auto& d : program.decls) {
    if (const auto* s = std::get_if<ShapeDecl>(&d.body)) out.push_back({"shape " + d.name, s->wp});
    if (const auto* q = std::get_if<QueryDecl>(&d.body)) out.push_back({"query " + d.name, q->wp});
    if (const auto* w = std::get_if<WpcsDecl>(&d.body)) {
      const auto items = parse_wpcs(w->text, w->text_range, sink);
      for (std::size_t i = 0; i < items.size(); ++i) out.push_back({fmt::format("wpcs {}[{}]", d.name, i + 1), items[i]});
    }
  }
  return out;
}

std::string emit_wp(const std::string& label, const WpExpr& wp, const CompileOptions& o, std::string& error, SourceRange& where) {
  const bool unicode = o.spelling == Spelling::Unicode;
  std::string out = label.empty() ? "" : label + " = ";
  out += print(wp, o.spelling) + "\n";
  switch (o.emit) {
    case Emit::Tree: {
      const WpTree tree = WpTree::build(wp);
      out += "value: " + tree.value_string(unicode) + "\n" + tree.render(unicode);
      break;
    }
    case Emit::Points: {
      auto points = generate_points(wp, o.points);
      if (!points) {
        error = points.error().message;
        if (const auto& at = points.error().where; at && at->line > 0) where = to_range(*at, where.file);
        return out;
      }
      out = "# " + out;
      out += fmt::format("# {} points in {} stroke{}\n", points->size(), points->strokes.size(), points->strokes.size() == 1 ? "" : "s");
      for (const auto& n : points->notes) out += "# note: " + n + "\n";
      out += format_points(*points);
      break;
    }
    case Emit::Bn: {
      auto net = BayesNetwork::from_wp(wp);
      if (!net) {
        error = net.error().message;
        return out;
      }
      auto evidence = parse_evidence(o.evidence);
      if (!evidence) {
        error = "usage: " + evidence.error().message;
        return out;
      }
      for (const auto& [id, _] : *evidence)
        if (net->find(id) < 0) {
          error = fmt::format("--evidence names node '{}', which the network of '{}' does not have", id, print(wp));
          return out;
        }
      if (auto post = net->posteriors(*evidence); !post) {
        error = post.error().message;
        return out;
      }
      out += net->render(*evidence);
      break;
    }
    default: break;
  }
  return out;
}

std::string summary(const Program& program, const std::string& file, Spelling s) {
  std::size_t own = 0, imported = 0;
  for (const auto& d : program.decls) {
    if (std::holds_alternative<ImportDecl>(d.body)) continue;
    ++(d.imported ? imported : own);
  }
  std::string out = fmt::format("{}: {} declaration{}{}\n", file, own, own == 1 ? "" : "s",
                                imported ? fmt::format(", {} imported", imported) : "");
  for (const auto& d : program.decls) {
    if (d.imported) continue;
    std::visit(
        [&](const auto& b) {
          using T = std::decay_t<decltype(b)>;
          if constexpr (std::is_same_v<T, ImportDecl>) {
            out += fmt::format("  import \"{}\"\n", b.path);
          } else if constexpr (std::is_same_v<T, ShapeDecl>) {
            out += fmt::format("  shape {} = {}\n", d.name, print(b.wp, s));
          } else if constexpr (std::is_same_v<T, WpcsDecl>) {
            out += fmt::format("  wpcs {} = \"{}\"\n", d.name, b.text);
          } else if constexpr (std::is_same_v<T, QueryDecl>) {
            out += fmt::format("  query {} = {} where {}\n", d.name, print(b.wp, s), print(b.where, s));
          } else if constexpr (std::is_same_v<T, BeliefDecl>) {
            out += fmt::format("  belief {} : {} = {}\n", d.name, b.type, print(b.value, s));
          } else if constexpr (std::is_same_v<T, RobotDecl> || std::is_same_v<T, WorldDecl>) {
            const auto& list = [&]() -> const std::vector<Component>& {
              if constexpr (std::is_same_v<T, RobotDecl>) return b.components;
              else return b.items;
            }();
            std::string parts;
            for (const auto& c : list)
              parts += fmt::format("{}{} {}{}", parts.empty() ? "" : ", ", c.kind, c.name, c.type.empty() ? "" : " (" + c.type + ")");
            out += fmt::format("  {} {}: {}\n", d.keyword(), d.name, parts.empty() ? "empty" : parts);
          } else if constexpr (std::is_same_v<T, PlanDecl>) {
            std::size_t transitions = 0;
            for (const auto& s : b.states) transitions += s.guards.size() + 1;
            out += fmt::format("  plan {}: {} state{}, {} transition{}{}{}\n", d.name, b.states.size(), b.states.size() == 1 ? "" : "s",
                               transitions, transitions == 1 ? "" : "s",
                               b.priority ? ", priority " + print(*b.priority, s) : "", b.when ? ", when " + print(*b.when, s) : "");
          } else if constexpr (std::is_same_v<T, GoalDecl>) {
            out += fmt::format("  goal {}: priority {}, achieve {}{}\n", d.name, print(b.priority, s), b.plan,
                               b.when ? " when " + print(*b.when, s) : "");
          }
        },
        d.body);
  }
  return out;
}

}  // namespace

Expected<Program> load_program(const std::string& path) {
  auto text = read_source(path);
  if (!text) return text.error();
  const SourceFile file{path, std::move(*text)};
  SourceSet sources(file);
  DiagnosticSink sink;
  auto program = parse_with_imports(file, sources, sink);
  if (program && !sink.has_errors()) {
    auto skills = SkillManifest::load_default();
    if (!skills) return Error{skills.error().code, fmt::format("{}: {}", path, skills.error().message)};
    check_program(*program, *skills, sink);
    if (!sink.has_errors()) (void)lower_plans(*program, *skills, {}, sink);
  }
  if (!program || sink.has_errors()) return Error{ErrorCode::Parse, sources.render(sink)};
  return std::move(*program);
}

CompileResult compile(const SourceFile& file, const CompileOptions& o, bool expression) {
  CompileResult result;
  DiagnosticSink sink;
  SourceSet sources(file);
  auto finish = [&](int code) {
    result.diagnostics = sources.render(sink);
    result.exit_code = code != 0 ? code : (sink.has_errors() ? 1 : 0);
    if (result.exit_code != 0 && o.emit != Emit::Tokens) result.output.clear();
    return result;
  };
  // A back end's error: "usage: ..." is the caller's mistake (exit 2), anything else a diagnostic at `where`.
  auto fail = [&](const std::string& error, const SourceRange& where) {
    if (error.rfind("usage: ", 0) == 0) {
      result.diagnostics = "wpc: " + error.substr(7) + "\n";
      result.exit_code = 2;
      result.output.clear();
      return result;
    }
    sink.error(where, error);
    return finish(1);
  };

  if (file.text.size() > kMaxSourceBytes) {
    sink.error(SourceRange{&file.name, {}, {}}, fmt::format("the input is {:.1f} MiB; plan files and expressions are limited to {} MiB",
                                                         static_cast<double>(file.text.size()) / (1 << 20), kMaxSourceBytes >> 20));
    return finish(1);
  }

  if (o.emit == Emit::Tokens) {
    for (const auto& t : tokenize(file, sink))
      result.output += fmt::format("{}:{}-{}:{} {} {:?}\n", t.range.begin.line, t.range.begin.column, t.range.end.line,
                                   t.range.end.column, t.kind, t.text);
    return finish(0);
  }

  if (expression) {
    if (o.emit == Emit::Plan || o.emit == Emit::Query) {
      result.diagnostics = "wpc: --emit=plan and --emit=query need a plan file, not an expression\n";
      result.exit_code = 2;
      return result;
    }
    if (file.text.find_first_not_of(" \t\r\n") == std::string::npos) {
      result.diagnostics = "wpc: -e needs a WP expression, like -e 'e wr Z2 wr R wr Z4'\n";
      result.exit_code = 2;
      return result;
    }
    auto unit = parse_expression(file, sink);
    if (!unit || sink.has_errors()) return finish(1);
    std::vector<WpExpr> wps;
    if (unit->wp) {
      check_wp(*unit->wp, sink);
      wps.push_back(*unit->wp);
    } else if (unit->wpcs) {
      wps = parse_wpcs(*unit->wpcs, unit->range, sink);
      for (const auto& w : wps) check_wp(w, sink);
    }
    if (sink.has_errors()) return finish(1);
    switch (o.emit) {
      case Emit::Ast: result.output = dump_ast(*unit); break;
      case Emit::Canonical: result.output = print(canonicalize(*unit), o.spelling); break;
      case Emit::Check: break;
      default:
        for (const auto& w : wps) {
          std::string error;
          SourceRange where = w.range;
          CompileOptions wp_options = o;
          if (o.emit == Emit::Summary) wp_options.emit = Emit::Tree;
          result.output += emit_wp("", w, wp_options, error, where);
          if (!error.empty()) return fail(error, where);
          if (wps.size() > 1) result.output += "\n";
        }
    }
    return finish(0);
  }

  auto program = parse_with_imports(file, sources, sink, o.allow_imports);
  if (!program) return finish(1);
  const SkillManifest none;
  const SkillManifest& skills = o.skills ? *o.skills : none;
  if (!sink.has_errors()) check_program(*program, skills, sink);
  if (sink.has_errors()) return finish(1);
  // Lowering the plans finds motion-program problems, so every back end runs it.
  const PlanProgram plans = lower_plans(*program, skills, o.points, sink);
  if (sink.has_errors()) return finish(1);

  switch (o.emit) {
    case Emit::Summary: result.output = summary(*program, file.name, o.spelling); break;
    case Emit::Check: break;
    case Emit::Ast: result.output = dump_ast(*program); break;
    case Emit::Canonical: result.output = print(canonicalize(*program), o.spelling); break;
    case Emit::Plan: result.output = to_json(plans).dump(2) + "\n"; break;
    case Emit::Query: result.output = query_ir(*program).dump(2) + "\n"; break;
    case Emit::Tree:
    case Emit::Points:
    case Emit::Bn: {
      bool found = o.only.empty();
      for (const auto& n : named_wps(*program, sink)) {
        if (!o.only.empty() && n.label.substr(n.label.find(' ') + 1) != o.only) continue;
        found = true;
        std::string error;
        SourceRange where = n.wp.range;
        if (!result.output.empty()) result.output += "\n";
        result.output += emit_wp(n.label, n.wp, o, error, where);
        if (!error.empty()) return fail(error, where);
      }
      if (!found) {
        result.diagnostics = fmt::format("wpc: {} has no shape, query or wpcs named '{}'\n", file.name, o.only);
        result.exit_code = 2;
        return result;
      }
      break;
    }
    case Emit::Tokens: break;
  }
  return finish(0);
}

}  // namespace wpca::lang
