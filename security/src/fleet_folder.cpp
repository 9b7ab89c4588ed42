// The fleet folder's files (fleet_folder.hpp): POSIX open/flock/fsync/rename,
// so a failed write leaves the old file in place.
#include "fleet_folder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

constexpr const char* kInitHint = "(is this a folder made by `wpca fleet init`?)";

// "fleet 'DIR': what".
Error fleet_error(ErrorCode code, const fs::path& dir, std::string_view what) {
  return Error{code, fmt::format("fleet '{}': {}", dir.string(), what)};
}

std::string error_what(const Error& error, const fs::path& dir) {
  const std::string prefix = fmt::format("fleet '{}': ", dir.string());
  return error.message.starts_with(prefix) ? error.message.substr(prefix.size()) : error.message;
}

std::string errno_text(int error) { return std::strerror(error); }


// flock on the fleet folder itself: concurrent `wpca fleet add` runs take
// turns (next_serial stays unique); readers share it.
Expected<Fd> lock_folder(const fs::path& dir, bool exclusive) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) return fleet_error(ErrorCode::Io, dir, "cannot open the folder: " + errno_text(errno));
  while (::flock(fd.get(), exclusive ? LOCK_EX : LOCK_SH) != 0) {
    if (errno != EINTR) return fleet_error(ErrorCode::Io, dir, "cannot lock the folder: " + errno_text(errno));
  }
  return fd;
}

Expected<std::string> read_file(const fs::path& dir, const fs::path& rel) {
  const fs::path path = dir / rel;
  std::error_code ec;
  if (!fs::exists(path, ec))
    return fleet_error(ErrorCode::NotFound, dir, fmt::format("{} is missing {}", rel.string(), kInitHint));
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return fleet_error(ErrorCode::Io, dir, fmt::format("{} cannot be opened: {}", rel.string(), errno_text(errno)));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fleet_error(ErrorCode::Io, dir, fmt::format("{} cannot be read", rel.string()));
  return text;
}

namespace {
std::atomic<unsigned> g_temp_counter{0};
}  // namespace

fs::path temp_name(const fs::path& path) {
  return path.parent_path() / fmt::format(".{}.tmp{}-{}", path.filename().string(), ::getpid(), g_temp_counter++);
}

// Writes `bytes` to DIR/REL through a temporary file and a rename. A private
// file (mode without group/other bits) gets exactly that mode whatever the umask.
Expected<bool> write_file(const fs::path& dir, const fs::path& rel, std::string_view bytes, mode_t mode) {
  const fs::path path = dir / rel;
  const fs::path temp = temp_name(path);
  const auto failure = [&](std::string_view what) {
    const int error = errno;
    ::unlink(temp.c_str());
    return fleet_error(ErrorCode::Io, dir,
                       fmt::format("cannot write {}: {}: {}", rel.string(), what, errno_text(error)));
  };
  Fd fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode));
  if (fd.get() < 0) return failure("open");
  if ((mode & 077) == 0 && ::fchmod(fd.get(), mode) != 0) return failure("chmod");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return failure("write");
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd.get()) != 0) return failure("fsync");
  if (::close(fd.release()) != 0) return failure("close");
  if (::rename(temp.c_str(), path.c_str()) != 0) return failure("rename");
  return true;
}


// The absolute fleet folder, which must exist.
Expected<fs::path> existing_folder(const fs::path& dir) {
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot make the path absolute: " + ec.message());
  if (!fs::exists(root, ec)) {
    return fleet_error(ErrorCode::NotFound, dir, "the folder does not exist (make it with `wpca fleet init`)");
  }
  if (!fs::is_directory(root, ec)) return fleet_error(ErrorCode::Invalid, dir, "is not a folder");
  return root;
}

Expected<bool> check_no_fleet(const fs::path& dir) {
  for (const char* file : {"fleet.json", "ca.pem", "ca.key.pem"}) {
    std::error_code ec;
    if (fs::exists(dir / file, ec)) {
      return fleet_error(ErrorCode::Invalid, dir,
                         fmt::format("already holds a fleet ({} exists); refusing to overwrite it", file));
    }
  }
  return true;
}

// The absolute folder, created if missing (then added to `rollback`).
Expected<fs::path> make_folder(const fs::path& dir, Rollback& rollback) {
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot make the path absolute: " + ec.message());
  if (fs::exists(root, ec)) {
    if (!fs::is_directory(root, ec)) return fleet_error(ErrorCode::Invalid, dir, "exists and is not a folder");
    return root;
  }
  fs::create_directories(root, ec);
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot create the folder: " + ec.message());
  rollback.add(root);
  return root;
}

Expected<NewFolder> new_fleet_folder(const fs::path& dir, Rollback& rollback) {
  auto root = make_folder(dir, rollback);
  if (!root) return root.error();
  auto lock = lock_folder(*root, true);
  if (!lock) return lock.error();
  if (auto ok = check_no_fleet(*root); !ok) return ok.error();
  return NewFolder{std::move(*root), std::move(*lock)};
}


}  // namespace wpca::security::detail
