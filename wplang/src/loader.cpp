#include "wpca/wplang/loader.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <system_error>
#include <vector>

#include <fmt/format.h>

namespace wpca::lang {

namespace fs = std::filesystem;

Expected<std::string> read_source(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Error{ErrorCode::Io, fmt::format("cannot read '{}': is a directory", path)};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::Io, fmt::format("cannot read '{}'", path)};
  if (const auto size = fs::file_size(path, ec); !ec && size > kMaxSourceBytes)
    return Error{ErrorCode::Invalid, fmt::format("'{}' is {:.1f} MiB; plan files are limited to {} MiB", path, static_cast<double>(size) / (1 << 20),
                             kMaxSourceBytes >> 20)};
  // Pipes and devices are not sized above, and /dev/zero never ends: read at
  // most one byte more than the limit, in chunks.
  std::string out;
  char chunk[1 << 16];
  while (out.size() <= kMaxSourceBytes) {
    const std::size_t want = std::min(sizeof chunk, kMaxSourceBytes + 1 - out.size());
    in.read(chunk, static_cast<std::streamsize>(want));
    out.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (!in) break;
  }
  if (in.bad()) return Error{ErrorCode::Io, fmt::format("cannot read '{}'", path)};
  if (out.size() > kMaxSourceBytes) return Error{ErrorCode::Invalid, fmt::format("'{}' is larger than {} MiB", path, kMaxSourceBytes >> 20)};
  return out;
}

const SourceFile& SourceSet::add(SourceFile file) {
  imported_.push_back(std::move(file));
  return imported_.back();
}

const std::string* SourceSet::text_of(const std::string* file_name) const {
  if (file_name == &root_->name) return &root_->text;
  for (const auto& f : imported_)
    if (file_name == &f.name) return &f.text;
  return file_name == nullptr ? &root_->text : nullptr;
}

std::string SourceSet::render(const DiagnosticSink& sink) const {
  return sink.render([this](const std::string* file) { return text_of(file); });
}

namespace {

class Loader {
 public:
  Loader(SourceSet& sources, DiagnosticSink& sink) : sources_(sources), sink_(sink) {}

  void enter(const std::string& display, const std::string& key) {
    chain_.push_back({display, key});
    loaded_.insert(key);
  }

  // Loads what `program` (the file `importer`) imports, depth first.
  void load_imports(const Program& program, const std::string& importer) {
    for (const auto& decl : program.decls) {
      const auto* import = std::get_if<ImportDecl>(&decl.body);
      if (!import) continue;
      const bool virtual_file = importer.empty() || importer.front() == '<';  // <stdin>, <expr>
      const fs::path base = virtual_file ? fs::path() : fs::path(importer).parent_path();
      const fs::path full = (base / import->path).lexically_normal();
      std::error_code ec;
      const std::string key = fs::weakly_canonical(full, ec).string();
      if (const auto start = in_chain(key)) {
        std::string cycle = chain_[*start].display;
        for (std::size_t k = *start + 1; k < chain_.size(); ++k) cycle += (k == *start + 1 ? " imports " : ", which imports ") + chain_[k].display;
        cycle += (chain_.size() - *start == 1 ? " imports " : ", which imports ") + chain_[*start].display;
        sink_.error(import->path_range, fmt::format("import cycle: {}", cycle));
        continue;
      }
      if (loaded_.count(key)) continue;  // a file imported twice is read once
      if (chain_.size() >= kMaxImportDepth) {
        sink_.error(import->path_range, fmt::format("imports nested more than {} deep", kMaxImportDepth));
        continue;
      }
      if (loaded_.size() >= kMaxImportedFiles) {
        sink_.error(import->path_range, fmt::format("a program may import at most {} files", kMaxImportedFiles));
        continue;
      }
      {
        auto text = read_source(full.string());
        if (!text) {
          sink_.error(import->path_range, fmt::format("cannot import \"{}\": {}", import->path, text.error().message));
          continue;
        }
        const SourceFile& file = sources_.add(SourceFile{full.string(), std::move(*text)});
        auto imported = parse_program(file, sink_);
        enter(file.name, key);
        if (imported) {
          load_imports(*imported, file.name);  // depth bounded by kMaxImportDepth
          for (auto& d : imported->decls) {
            d.imported = true;
            decls_.push_back(std::move(d));
          }
        }
        chain_.pop_back();
      }
    }
  }

  std::vector<Decl> take() { return std::move(decls_); }

 private:
  std::optional<std::size_t> in_chain(const std::string& key) const {
    for (std::size_t i = 0; i < chain_.size(); ++i)
      if (chain_[i].key == key) return i;
    return std::nullopt;
  }

  struct Link {
    std::string display;
    std::string key;
  };
  SourceSet& sources_;
  DiagnosticSink& sink_;
  std::vector<Link> chain_;     // the files being loaded, root first
  std::set<std::string> loaded_;
  std::vector<Decl> decls_;
};

}  // namespace

std::optional<Program> parse_with_imports(const SourceFile& root, SourceSet& sources, DiagnosticSink& sink, bool allow_imports) {
  if (root.text.size() > kMaxSourceBytes) {
    SourceRange at;
    at.file = &root.name;
    sink.error(at, fmt::format("the input is {:.1f} MiB; plan files are limited to {} MiB",
                               static_cast<double>(root.text.size()) / (1 << 20), kMaxSourceBytes >> 20));
    return std::nullopt;
  }
  auto program = parse_program(root, sink);
  if (!program) return program;
  bool has_imports = false;
  for (const auto& d : program->decls) has_imports = has_imports || std::holds_alternative<ImportDecl>(d.body);
  if (!has_imports) return program;
  if (!allow_imports) {
    for (const auto& d : program->decls)
      if (const auto* import = std::get_if<ImportDecl>(&d.body)) sink.error(import->path_range, "imports are not allowed here");
    return program;
  }
  Loader loader(sources, sink);
  std::error_code ec;
  const bool virtual_file = root.name.empty() || root.name.front() == '<';
  loader.enter(root.name, virtual_file ? root.name : fs::weakly_canonical(root.name, ec).string());
  loader.load_imports(*program, root.name);
  std::vector<Decl> decls = loader.take();
  for (auto& d : program->decls) decls.push_back(std::move(d));
  program->decls = std::move(decls);
  return program;
}

}  // namespace wpca::lang
