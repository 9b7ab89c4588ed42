#pragma once
// What the multi-process benchmarks share: a belief set that adopts whole,
// and this binary started again in a child role.
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "wpca/beliefs/belief.hpp"

extern char** environ;

namespace wpca::bench {

// n world-frame planes of robot "server": parallel walls 0.2 m apart, so none
// matches another (Ψ: 0.1 m) and an adoption adds them all.
inline std::vector<beliefs::Belief> planes(std::size_t n) {
  std::vector<beliefs::Belief> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    beliefs::Belief b;
    b.id = static_cast<beliefs::BeliefId>(13 + i);
    b.name = fmt::format("plane_{}", b.id);
    const double d = 0.5 + 0.2 * static_cast<double>(i);
    b.set(beliefs::PlaneValue{{1, 0, 0}, d, {d, 0, 1}, 2.0});
    b.set_sigma(beliefs::PlaneSigma{0.01, 0.01});
    b.wp = fmt::format("e{{at:({:.4f}, 0, 1) m}} wr R2{{u:(0, 1, 0), v:(0, 0, 1)}}", d);
    b.frame = beliefs::Frame::World;
    b.source_robot = "server";
    b.revision = 1;
    b.observations = 1;
    out.push_back(std::move(b));
  }
  return out;
}

// This binary again, with `args` (args[0] is its name).
inline pid_t spawn_self(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
    std::perror("posix_spawn");
    std::exit(1);
  }
  return pid;
}

// Its exit status (128 when it did not exit).
inline int wait_child(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace wpca::bench
