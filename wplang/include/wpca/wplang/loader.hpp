#pragma once
// Programs of several files: `import "robots/symmbot.wp";` (docs/language.md).
// The loader reads source files safely (no directories, a size limit) and
// resolves imports relative to the importing file, each file once.

#include <cstddef>
#include <deque>
#include <optional>
#include <string>

#include "wpca/core/expected.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::lang {

// Larger inputs are refused (every pass is linear, but memory is not free).
inline constexpr std::size_t kMaxSourceBytes = std::size_t{16} << 20;
// Imports nest at most this deep, and one program has at most this many files.
inline constexpr std::size_t kMaxImportDepth = 64;
inline constexpr std::size_t kMaxImportedFiles = 1000;

// The whole text of a file; refuses directories, unreadable files and files
// over kMaxSourceBytes with a message that names the file. Reads at most
// kMaxSourceBytes + 1 bytes, so pipes and devices (/dev/zero) end too.
[[nodiscard]] Expected<std::string> read_source(const std::string& path);

// The texts of one compilation: the root file and every file it imports, so
// diagnostics can show the line they point into, whichever file it is in.
class SourceSet {
 public:
  explicit SourceSet(const SourceFile& root) : root_(&root) {}
  const SourceFile& add(SourceFile file);  // the address stays valid
  [[nodiscard]] const std::string* text_of(const std::string* file_name) const;
  [[nodiscard]] std::string render(const DiagnosticSink& sink) const;

 private:
  const SourceFile* root_;
  std::deque<SourceFile> imported_;
};

// Parses `root` and, recursively, every file it imports. Imported
// declarations come first (dependencies before the files that import them),
// marked `imported`; the root's own declarations follow. Import cycles,
// missing files and too deep nesting are errors at the import. Without
// `allow_imports`, every import of `root` is an error and no file is read.
[[nodiscard]] std::optional<Program> parse_with_imports(const SourceFile& root, SourceSet& sources, DiagnosticSink& sink,
                                                        bool allow_imports = true);

}  // namespace wpca::lang
