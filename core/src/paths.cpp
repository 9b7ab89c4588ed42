#include "wpca/core/paths.hpp"

#include <filesystem>
#include <system_error>

namespace wpca {

namespace {
constexpr int kLevelsUp = 4;  // bin/ -> prefix; tests/<component>/x -> build
}  // namespace

std::string find_beside_binaries(const std::string& relative) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return relative;
  const std::filesystem::path installed = exe.parent_path().parent_path() / relative;
  std::filesystem::path dir = exe.parent_path();
  for (int level = 0; level < kLevelsUp && dir.has_parent_path() && dir != dir.parent_path(); ++level) {
    dir = dir.parent_path();
    const std::filesystem::path candidate = dir / relative;
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
  }
  return installed.lexically_normal().string();
}

}  // namespace wpca
