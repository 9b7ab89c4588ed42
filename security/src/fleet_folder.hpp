#pragma once
// The fleet folder on disk (internal to wpca_security): its lock, whole-file
// reads, atomic writes (temporary name, fsync, rename) and the rollback of a
// failed operation. Errors name the folder: "fleet 'DIR': what".
#include <sys/types.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "wpca/core/expected.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

// "fleet 'DIR': what".
[[nodiscard]] Error fleet_error(ErrorCode code, const fs::path& dir, std::string_view what);
// The `what` of an error fleet_error(code, dir, what) made, else the whole message.
[[nodiscard]] std::string error_what(const Error& error, const fs::path& dir);
[[nodiscard]] std::string errno_text(int error);

// An owned file descriptor, closed on destruction.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    std::swap(fd_, other.fd_);
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_ = -1;
};

// flock on the fleet folder itself: concurrent `wpca fleet add` runs take
// turns (next_serial stays unique); readers share it.
[[nodiscard]] Expected<Fd> lock_folder(const fs::path& dir, bool exclusive);
[[nodiscard]] Expected<std::string> read_file(const fs::path& dir, const fs::path& rel);
// A hidden name beside `path`, unique in this process.
[[nodiscard]] fs::path temp_name(const fs::path& path);
// Writes `bytes` to DIR/REL through a temporary file and a rename. A private
// file (mode without group/other bits) gets exactly that mode whatever the umask.
[[nodiscard]] Expected<bool> write_file(const fs::path& dir, const fs::path& rel, std::string_view bytes, mode_t mode);

// Files and folders written so far by an operation; removed unless committed.
class Rollback {
 public:
  Rollback() = default;
  Rollback(const Rollback&) = delete;
  Rollback& operator=(const Rollback&) = delete;
  ~Rollback() {
    if (committed_) return;
    for (auto it = paths_.rbegin(); it != paths_.rend(); ++it) {
      std::error_code ec;
      fs::remove_all(*it, ec);
    }
  }
  void add(fs::path path) { paths_.push_back(std::move(path)); }
  void commit() { committed_ = true; }

 private:
  std::vector<fs::path> paths_;
  bool committed_ = false;
};

// The absolute fleet folder, which must exist.
[[nodiscard]] Expected<fs::path> existing_folder(const fs::path& dir);
// Refuses a folder that already holds (part of) a fleet.
[[nodiscard]] Expected<bool> check_no_fleet(const fs::path& dir);
// The absolute folder, created if missing (then added to `rollback`).
[[nodiscard]] Expected<fs::path> make_folder(const fs::path& dir, Rollback& rollback);

// A folder for a new fleet: created if missing, locked for the caller, holding no fleet yet.
struct NewFolder {
  fs::path root;
  Fd lock;
};
[[nodiscard]] Expected<NewFolder> new_fleet_folder(const fs::path& dir, Rollback& rollback);

}  // namespace wpca::security::detail
