#pragma once
// The executor tests' fake ports and helpers (shared by executor_test.cpp and
// plan_structure_test.cpp): a Ports that records every cycle, serves scripted
// percepts and bumps, and applies the store commands to a BeliefView the test
// controls (or, where the beliefs themselves matter, to a real BeliefStore).
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "wpca/beliefs/store.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/perception/types.hpp"

namespace wpca_executor_test {
using namespace wpca;
using executor::Command;
using executor::CycleReport;
using executor::Finish;
using Kind = executor::Command::Kind;

inline const std::string kSource = WPCA_SOURCE_DIR;
inline const std::string kSymmbot = kSource + "/examples/robots/symmbot.wp";

constexpr double deg(double d) { return d * M_PI / 180.0; }

// --- the fake ports ----------------------------------------------------------

// Records every (seq, Command); TakeData serves the next scripted percept (an
// empty WpSet once the script is used up), Translate the next scripted bump
// (none once used up). The view starts with the program's innate beliefs.
// Without a real store the store commands are applied by hand: SetPlanDone
// sets belief 12 (plan_done), Terminate belief 7 (terminate), AdoptWorldFrame
// adds a WorldFrame belief. With a real store (real_store = true) percepts are
// revised into it and store commands applied by BeliefStore::apply, and the
// view follows the store's change list.
class FakePorts final : public executor::Ports {
 public:
  explicit FakePorts(const lang::Program& program, bool real_store = false) {
    auto s = beliefs::BeliefStore::from_program("fake", program);
    if (!s) {
      setup_error = s.error().message;
      return;
    }
    for (const auto& b : s->all()) view.upsert(b);
    if (real_store) store.emplace(std::move(*s));
  }

  Expected<executor::CycleResult> run(std::uint64_t seq, const Command& command) override {
    received.emplace_back(seq, command);
    if (auto it = fail_at.find(seq); it != fail_at.end()) return Error{ErrorCode::Io, it->second};
    executor::CycleResult result;
    switch (command.kind) {
      case Kind::TakeData: {
        wp::WpSet wps;
        if (!percepts.empty()) {
          wps = std::move(percepts.front());
          percepts.pop_front();
        }
        if (store) {
          beliefs::Observation o;
          o.robot_id = "fake";
          o.seq = seq;
          o.wps = wps;
          auto report = store->revise(o);
          if (!report) return report.error();
          refresh(*report);
        }
        result.percept = std::move(wps);
        break;
      }
      case Kind::Translate:
        if (!bumps.empty()) {
          result.bumped = bumps.front();
          bumps.pop_front();
        }
        result.executed_m = result.bumped ? command.value / 2 : command.value;
        break;
      case Kind::Rotate: result.executed_rad = command.value; break;
      case Kind::Store:
        if (store) {
          auto report = store->apply(command.store, seq);
          if (!report) return report.error();
          refresh(*report);
        } else {
          apply_by_hand(command.store, seq);
        }
        break;
    }
    if (on_command) on_command(seq, command, view);
    result.world_frame_known = view.world_frame_known();
    result.belief_count = view.size();
    return result;
  }
  const executor::BeliefView& beliefs() const override { return view; }

  std::vector<Command> commands() const {
    std::vector<Command> out;
    for (const auto& [seq, c] : received) out.push_back(c);
    return out;
  }

  std::string setup_error;
  std::vector<std::pair<std::uint64_t, Command>> received;
  std::deque<wp::WpSet> percepts;
  std::deque<bool> bumps;
  std::map<std::uint64_t, std::string> fail_at;  // seq -> the error the cycle returns
  std::function<void(std::uint64_t, const Command&, executor::BeliefView&)> on_command;
  std::optional<beliefs::BeliefStore> store;
  executor::BeliefView view;

 private:
  void refresh(const beliefs::FrameReport& report) {
    for (const auto& c : report.changes) {
      if (c.kind == beliefs::Change::Kind::Removed)
        view.erase(c.id);
      else if (const auto* b = store->find(c.id))
        view.upsert(*b);
    }
  }
  void set_flag(beliefs::BeliefId id, double value) {
    const beliefs::Belief* b = view.find(id);
    beliefs::Belief copy = b ? *b : beliefs::Belief{};
    copy.id = id;
    if (copy.type == beliefs::BeliefType::Action) copy.set(beliefs::ActionValue{value});
    else copy.set(beliefs::FactValue{value});
    ++copy.revision;
    view.upsert(std::move(copy));
  }
  void apply_by_hand(beliefs::StoreCommand command, std::uint64_t seq) {
    switch (command) {
      case beliefs::StoreCommand::SetPlanDone: set_flag(12, 1.0); break;
      case beliefs::StoreCommand::Terminate: set_flag(7, 1.0); break;
      case beliefs::StoreCommand::AdoptWorldFrame: {
        beliefs::Belief w;
        w.id = 1000;
        w.set(beliefs::WorldFrameValue{Eigen::Isometry3d::Identity()});
        w.name = "world_frame";
        w.first_seq = w.last_seq = seq;
        view.upsert(std::move(w));
        break;
      }
      default: break;
    }
  }
};

// Sets the uncertainty of the named belief (so known()/uncertain() change).
inline void set_uncertainty(executor::BeliefView& view, const std::string& name, double u) {
  const beliefs::Belief* b = view.find(name);
  ASSERT_NE(b, nullptr) << name;
  beliefs::Belief copy = *b;
  copy.set_sigma(beliefs::DeclaredSigma{{u}});
  view.upsert(std::move(copy));
}

// --- programs ----------------------------------------------------------------

// Writes `text` to a fresh file in a temp dir of its own and loads it.
inline Expected<executor::LoadedProgram> load_text(const std::string& name, const std::string& text) {
  namespace fs = std::filesystem;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(testing::TempDir()) / fmt::format("wpca_executor_{}_{}_{}", info->test_suite_name(), info->name(), name);
  fs::create_directories(dir);
  const fs::path file = dir / (name + ".wp");
  std::ofstream(file) << text;
  return executor::load_program(file.string());
}

inline std::string import_symmbot() { return fmt::format("import \"{}\";\n", kSymmbot); }

// Runs `plans` to the end against `ports`; the reports in order.
struct RunLog {
  Finish finish = Finish::Running;
  std::string why;
  std::vector<CycleReport> reports;
  std::vector<std::string> done;
};
inline RunLog run_all(const lang::PlanProgram& plans, FakePorts& ports, executor::ExecutorOptions options = {}) {
  RunLog r;
  auto brain = executor::Executor::create(plans, ports, options);
  if (!brain) {
    r.finish = Finish::Failed;
    r.why = "create: " + brain.error().message;
    return r;
  }
  r.finish = (*brain)->run([&](const CycleReport& c) { r.reports.push_back(c); });
  r.why = (*brain)->why();
  r.done = (*brain)->plans_done();
  return r;
}

inline std::string trace_of(const RunLog& r) {
  std::string s = fmt::format("finish: {} ({})\n", executor::finish_name(r.finish), r.why);
  for (const auto& c : r.reports) s += fmt::format("{} {}/{}/{} {}{}\n", c.seq, c.goal, c.plan, c.state, c.action, c.reactive ? " REACTIVE" : "");
  return s;
}

inline wp::Plane plane(Eigen::Vector3d normal, double offset_m, double area_m2, double rms_m = 0.01) {
  wp::Plane p;
  p.normal = normal.normalized();
  p.offset_m = offset_m;
  p.area_m2 = area_m2;
  p.rms_m = rms_m;
  p.support = 1000;
  p.centroid = p.normal * p.offset_m;  // the foot of the perpendicular from the robot
  return p;
}
inline wp::Plane floor_plane(double rms_m = 0.01) {
  wp::Plane p = plane({0, 0, 1}, 0.0, 20.0, rms_m);
  p.centroid = {0, 2, 0};
  return p;
}
// A WP set with the floor (index 0) and the given planes.
inline wp::WpSet percept(std::vector<wp::Plane> others = {}, bool world_frame = false) {
  wp::WpSet w;
  w.planes.push_back(floor_plane());
  w.floor = 0;
  for (auto& p : others) w.planes.push_back(std::move(p));
  if (world_frame) {
    wp::WorldFrame f;
    f.planes = {0, 1, 2};
    f.uncertainty = {0.01, 0.01, 0.01};
    w.world_frame = f;
  }
  return w;
}

#define LOAD(var, expr)                              \
  auto var##_loaded = (expr);                        \
  ASSERT_TRUE(var##_loaded) << var##_loaded.error().message; \
  auto& var = *var##_loaded


// What a cycle was, for comparing runs.
inline std::vector<std::string> cycles_text(const std::vector<CycleReport>& reports) {
  std::vector<std::string> out;
  for (const auto& c : reports)
    out.push_back(fmt::format("{} {}/{}/{} {}{}{}", c.seq, c.goal, c.plan, c.state, c.action, c.reactive ? " REACTIVE" : "", c.result.bumped ? " bumped" : ""));
  return out;
}

// A run cut after `cut` cycles (--max-cycles), its intention saved as JSON
// text (as run.json keeps it), and a fresh executor on the same services
// (the ports: the store and the robot go on) resumed from it to the end.
struct CutRun {
  Finish first = Finish::Running, finish = Finish::Running;
  std::string why, saved;
  executor::IntentionState intention;
  std::vector<CycleReport> reports;  // both sessions
  std::vector<std::string> done;
};
inline CutRun run_cut(const lang::PlanProgram& plans, FakePorts& ports, executor::ExecutorOptions options, std::uint64_t cut) {
  CutRun r;
  std::uint64_t next = 0;
  {
    executor::ExecutorOptions first = options;
    first.max_cycles = cut;
    auto brain = executor::Executor::create(plans, ports, first);
    if (!brain) return r.why = "create: " + brain.error().message, r;
    r.first = (*brain)->run([&](const CycleReport& c) { r.reports.push_back(c); });
    r.saved = executor::to_json((*brain)->intention()).dump();
    next = (*brain)->next_seq();
  }
  auto parsed = executor::intention_from_json(nlohmann::json::parse(r.saved));
  if (!parsed) return r.why = "intention_from_json: " + parsed.error().message, r;
  r.intention = *parsed;
  options.first_seq = next;
  auto brain = executor::Executor::create(plans, ports, options);
  if (!brain) return r.why = "create: " + brain.error().message, r;
  if (auto resumed = (*brain)->resume(*parsed); !resumed) return r.why = "resume: " + resumed.error().message, r;
  r.finish = (*brain)->run([&](const CycleReport& c) { r.reports.push_back(c); });
  r.why = (*brain)->why();
  r.done = (*brain)->plans_done();
  return r;
}

}  // namespace wpca_executor_test
