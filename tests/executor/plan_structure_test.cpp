// Unit tests of the plan structure of issue 21 in the executor: plan
// parameters, sub-plans, repeat, state timeouts, the on bump / on failure /
// on preempt handlers, urgent plans and preemption between goals, queries in
// conditions, and saving and resuming all of it (IntentionState::frames,
// ::suspended). Every test asserts the exact command sequence (and where it
// matters the plan and state of each cycle, the events and plans_done).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "fake_ports.hpp"

namespace {
using namespace wpca_executor_test;
using Strings = std::vector<std::string>;

// What each cycle did, as the progress line names it ("translate(1.00 m)",
// "rotate(-90.0 deg)", "take_data", "set_plan_done"); the reactive back-off too.
Strings actions(const RunLog& r) {
  Strings out;
  for (const auto& c : r.reports) out.push_back(c.action);
  return out;
}
// "plan/state" of each cycle ("avoid_obstacle/" for a back-off).
Strings places(const RunLog& r) {
  Strings out;
  for (const auto& c : r.reports) out.push_back(c.plan + "/" + c.state);
  return out;
}
Strings goals(const RunLog& r) {
  Strings out;
  for (const auto& c : r.reports) out.push_back(c.goal);
  return out;
}
// Every event line of the run, prefixed with the seq of the cycle whose report carries it.
Strings events(const RunLog& r) {
  Strings out;
  for (const auto& c : r.reports)
    for (const auto& e : c.events) out.push_back(fmt::format("{}: {}", c.seq, e));
  return out;
}
// How many event lines contain all of `parts`; `at` gets the seq of the last one.
int count_events(const RunLog& r, const Strings& parts, std::uint64_t* at = nullptr) {
  int n = 0;
  for (const auto& c : r.reports)
    for (const auto& e : c.events) {
      bool all = true;
      for (const auto& p : parts) all = all && e.find(p) != std::string::npos;
      if (all) {
        ++n;
        if (at) *at = c.seq;
      }
    }
  return n;
}
std::string dump(const RunLog& r) { return trace_of(r) + fmt::format("events:\n  {}\n", fmt::join(events(r), "\n  ")); }

executor::ExecutorOptions forced(const std::string& plan) {
  executor::ExecutorOptions o;
  o.plan = plan;
  return o;
}

bool is_rotate(const Command& c, double degrees) { return c.kind == Kind::Rotate && std::abs(c.value - deg(degrees)) < 1e-9; }
bool is_translate(const Command& c, double metres) { return c.kind == Kind::Translate && std::abs(c.value - metres) < 1e-9; }

// --- 1. plan parameters ----------------------------------------------------------

const char* kApproach = R"(
plan approach(standoff: length = 1 m, tries: number = 3, turn: angle = 90 deg) {
  start: translate(standoff), rotate(turn) -> s1;
  s1: translate(standoff * 2), translate(-standoff), rotate(-turn) -> s2;
  s2: if tries > 2 rotate(1 deg) -> done else rotate(2 deg) -> done;
}
)";

TEST(PlanParams, ForcedPlanUsesTheDefaults) {
  LOAD(p, load_text("params", import_symmbot() + kApproach));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("approach"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(90.0 deg)", "translate(2.00 m)", "translate(-1.00 m)", "rotate(-90.0 deg)",
                                 "rotate(1.0 deg)"}));
  const auto c = ports.commands();
  ASSERT_EQ(c.size(), 6u);
  EXPECT_TRUE(is_translate(c[0], 1.0));
  EXPECT_TRUE(is_rotate(c[1], 90));
  EXPECT_TRUE(is_translate(c[2], 2.0));
  EXPECT_TRUE(is_translate(c[3], -1.0));
  EXPECT_TRUE(is_rotate(c[4], -90));
  EXPECT_TRUE(is_rotate(c[5], 1));  // tries = 3 > 2
  EXPECT_EQ(r.done, Strings{"approach"});
}

TEST(PlanParams, ArgumentsOverrideAndMissingTrailingOnesTakeTheDefaults) {
  LOAD(p, load_text("params", import_symmbot() + kApproach + R"(
plan caller {
  start: approach(0.5 m) -> s1;
  s1: approach(2 m, 1, 45 deg) -> s2;
  s2: approach(25 cm, 5) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("caller"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{// approach(0.5 m): tries 3, turn 90 deg (defaults)
                                 "translate(0.50 m)", "rotate(90.0 deg)", "translate(1.00 m)", "translate(-0.50 m)", "rotate(-90.0 deg)",
                                 "rotate(1.0 deg)",
                                 // approach(2 m, 1, 45 deg)
                                 "translate(2.00 m)", "rotate(45.0 deg)", "translate(4.00 m)", "translate(-2.00 m)", "rotate(-45.0 deg)",
                                 "rotate(2.0 deg)",
                                 // approach(25 cm, 5): turn 90 deg (default)
                                 "translate(0.25 m)", "rotate(90.0 deg)", "translate(0.50 m)", "translate(-0.25 m)", "rotate(-90.0 deg)",
                                 "rotate(1.0 deg)"}));
  const auto c = ports.commands();
  ASSERT_EQ(c.size(), 18u);
  EXPECT_TRUE(is_rotate(c[7], 45));
  EXPECT_TRUE(is_translate(c[12], 0.25));
  for (const auto& rep : r.reports) EXPECT_EQ(rep.plan, "approach") << rep.seq;  // the caller itself never acts
  EXPECT_EQ(r.done, (Strings{"approach", "approach", "approach", "caller"}));
}

TEST(PlanParams, ArithmeticOnAParameterAndALetBuiltOnOne) {
  LOAD(p, load_text("params", import_symmbot() + R"(
plan go(standoff: length = 40 cm, n: number = 2) {
  let gap = standoff + 10 cm;
  start: translate(standoff * 2), translate(gap), translate(gap * n - standoff), rotate(90 deg / n) -> done;
}
plan caller { start: go(), go(1 m, 4) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("caller"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  const auto c = ports.commands();
  ASSERT_EQ(c.size(), 8u);
  EXPECT_TRUE(is_translate(c[0], 0.8));
  EXPECT_TRUE(is_translate(c[1], 0.5));
  EXPECT_TRUE(is_translate(c[2], 0.6));  // 0.5 * 2 - 0.4
  EXPECT_TRUE(is_rotate(c[3], 45));
  EXPECT_TRUE(is_translate(c[4], 2.0));
  EXPECT_TRUE(is_translate(c[5], 1.1));
  EXPECT_TRUE(is_translate(c[6], 3.4));  // 1.1 * 4 - 1
  EXPECT_TRUE(is_rotate(c[7], 22.5));
  EXPECT_EQ(r.done, (Strings{"go", "go", "caller"}));
}

TEST(PlanParams, ABeliefParameterIsPassedToTheSkills) {
  LOAD(p, load_text("params", R"(
belief open : FACT = 0 uncertainty inf;
belief closed : FACT = 0 uncertainty 0;
plan probe(b: belief = open) { start: if uncertain(b) rotate(1 deg) -> done else rotate(2 deg) -> done; }
plan caller { start: probe(closed), probe(), probe(open) -> done; }
)"));
  {
    FakePorts ports(p.program);
    const RunLog r = run_all(p.plans, ports, forced("probe"));
    EXPECT_EQ(actions(r), Strings{"rotate(1.0 deg)"}) << dump(r);
  }
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("caller"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"rotate(2.0 deg)", "rotate(1.0 deg)", "rotate(1.0 deg)"}));
}

TEST(PlanParams, ABoolParameterIsACondition) {
  LOAD(p, load_text("params", R"(
plan probe(careful: bool = true) { start: if careful rotate(1 deg) -> done else rotate(2 deg) -> done; }
plan caller { start: probe(false), probe(), probe(true) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("caller"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(2.0 deg)", "rotate(1.0 deg)", "rotate(1.0 deg)"}));
}

TEST(PlanParams, AGoalStartsItsPlanWithTheDefaults) {
  LOAD(p, load_text("params", R"(
belief open : FACT = 0 uncertainty inf;
plan turn(by: angle = 30 deg) { start: rotate(by), rotate(-by / 2) -> done; }
goal g priority 1 achieve turn when uncertain(open);
)"));
  FakePorts ports(p.program);
  ports.on_command = [](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (c.kind == Kind::Rotate && c.value < 0) set_uncertainty(v, "open", 0.0);
  };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal);
  EXPECT_EQ(actions(r), (Strings{"rotate(30.0 deg)", "rotate(-15.0 deg)"}));
  EXPECT_EQ(goals(r), (Strings{"g", "g"}));
  EXPECT_EQ(r.done, Strings{"turn"});
}

// --- 2. sub-plans -------------------------------------------------------------------

TEST(SubPlans, StepsBeforeTheCallRunFirstThenThePlanThenTheRestThenTheTarget) {
  LOAD(p, load_text("subplans", import_symmbot() + R"(
plan inner { start: rotate(10 deg) -> s1; s1: rotate(11 deg) -> done; }
plan outer {
  start: take_data, translate(1 m), inner(), rotate(20 deg), translate(2 m) -> s1;
  s1: inner(), inner() -> s2;
  s2: rotate(30 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"take_data", "translate(1.00 m)", "rotate(10.0 deg)", "rotate(11.0 deg)", "rotate(20.0 deg)",
                                 "translate(2.00 m)", "rotate(10.0 deg)", "rotate(11.0 deg)", "rotate(10.0 deg)", "rotate(11.0 deg)",
                                 "rotate(30.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"outer/start", "outer/start", "inner/start", "inner/s1", "outer/start", "outer/start", "inner/start",
                                "inner/s1", "inner/start", "inner/s1", "outer/s2"}));
  EXPECT_EQ(r.done, (Strings{"inner", "inner", "inner", "outer"}));
  for (std::size_t i = 0; i < r.reports.size(); ++i) EXPECT_EQ(r.reports[i].seq, i + 1);
}

TEST(SubPlans, NestedTwoDeepAndPlansDoneInTheOrderTheyFinish) {
  LOAD(p, load_text("subplans", import_symmbot() + R"(
plan leaf(a: angle = 5 deg) { start: rotate(a) -> done; }
plan middle(d: length = 1 m) {
  start: translate(d), leaf(), translate(-d) -> s1;
  s1: leaf(7 deg) -> done;
}
plan top {
  start: rotate(1 deg), middle(0.5 m), rotate(2 deg) -> s1;
  s1: middle(), leaf(9 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("top"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "translate(0.50 m)", "rotate(5.0 deg)", "translate(-0.50 m)", "rotate(7.0 deg)",
                                 "rotate(2.0 deg)", "translate(1.00 m)", "rotate(5.0 deg)", "translate(-1.00 m)", "rotate(7.0 deg)",
                                 "rotate(9.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"top/start", "middle/start", "leaf/start", "middle/start", "leaf/start", "top/start", "middle/start",
                                "leaf/start", "middle/start", "leaf/start", "leaf/start"}));
  EXPECT_EQ(r.done, (Strings{"leaf", "leaf", "middle", "leaf", "leaf", "middle", "leaf", "top"}));
}

TEST(SubPlans, AFailureInACalledPlanGoesToTheCallersOnFailure) {
  LOAD(p, load_text("subplans", import_symmbot() + R"(
plan risky {
  let zero = 0;
  start: rotate(5 deg) -> s1;
  s1: translate(1 m / zero) -> done;
}
plan careful {
  on failure -> recover;
  start: translate(1 m), risky(), rotate(99 deg) -> s1;
  s1: rotate(98 deg) -> done;
  recover: rotate(-5 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("careful"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(5.0 deg)", "rotate(-5.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"careful/start", "risky/start", "careful/recover"}));
  EXPECT_EQ(r.done, Strings{"careful"});  // risky never finished
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"plan careful: failure (", "division by zero", ") -> recover"}, &at), 1);
  EXPECT_EQ(at, 3u);  // before the handler's first cycle
}

TEST(SubPlans, TheInnermostPlanWithOnFailureHandlesIt) {
  LOAD(p, load_text("subplans", import_symmbot() + R"(
query posts = O where radius < 0.5 m;
plan risky {
  on failure -> fallback;
  start: rotate(5 deg) -> s1;
  s1: go_to(nearest(posts)) -> done;
  fallback: rotate(6 deg) -> done;
}
plan careful {
  on failure -> recover;
  start: risky(), rotate(99 deg) -> done;
  recover: rotate(-5 deg) -> done;
}
)"));
  FakePorts ports(p.program);  // no cylinder among the beliefs: nearest() fails
  const RunLog r = run_all(p.plans, ports, forced("careful"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(5.0 deg)", "rotate(6.0 deg)", "rotate(99.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"risky/start", "risky/fallback", "careful/start"}));
  EXPECT_EQ(r.done, (Strings{"risky", "careful"}));
  EXPECT_EQ(count_events(r, {"plan risky: failure (", "nearest", ") -> fallback"}), 1);
  EXPECT_EQ(count_events(r, {"plan careful: failure"}), 0);
}

TEST(PlanParams, UnaryMinusOnANameAndOnACall) {
  LOAD(p, load_text("params", import_symmbot() + R"(
plan back(standoff: length = 0.7 m, turn: angle = 45 deg) {
  start: take_data -> s1;
  s1: translate(-standoff), translate(-distance_to_wall()), rotate(-turn) -> done;
}
)"));
  FakePorts ports(p.program);  // no wall in view: distance_to_wall() is the 1 m step
  const RunLog r = run_all(p.plans, ports, forced("back"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"take_data", "translate(-0.70 m)", "translate(-1.00 m)", "rotate(-45.0 deg)"}));
}

TEST(PlanParams, ForcingAPlanWithAParameterWithoutDefaultSendsNothing) {
  LOAD(p, load_text("params", import_symmbot() + R"(
plan aim(heading: angle) { start: rotate(heading) -> done; }
plan caller { start: aim(30 deg) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("aim"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::Failed);
  EXPECT_NE(r.why.find("heading"), std::string::npos) << r.why;
  EXPECT_TRUE(ports.commands().empty());
  FakePorts ok_ports(p.program);
  const RunLog ok = run_all(p.plans, ok_ports, forced("caller"));
  EXPECT_EQ(actions(ok), Strings{"rotate(30.0 deg)"}) << dump(ok);
}

TEST(SubPlans, ACalledPlanThatEndsWithoutActingLetsTheCallerGoOn) {
  LOAD(p, load_text("subplans", import_symmbot() + R"(
belief never : FACT = 0 uncertainty 0;
plan check { start: if known(never) -> done else rotate(9 deg) -> done; }
plan outer { start: rotate(1 deg), check(), rotate(2 deg) -> s1; s1: check() -> s2; s2: rotate(3 deg) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "rotate(3.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"outer/start", "outer/start", "outer/s2"}));
  EXPECT_EQ(r.done, (Strings{"check", "check", "outer"}));
}

// --- 3. repeat ------------------------------------------------------------------------

TEST(Repeat, ThreeTimesTwoActionsAreSixCyclesInOrder) {
  LOAD(p, load_text("repeat", import_symmbot() + R"(
plan square { start: repeat 3 { translate(1 m), rotate(90 deg) } -> s1; s1: rotate(1 deg) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("square"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(90.0 deg)", "translate(1.00 m)", "rotate(90.0 deg)", "translate(1.00 m)",
                                 "rotate(90.0 deg)", "rotate(1.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"square/start", "square/start", "square/start", "square/start", "square/start", "square/start", "square/s1"}));
}

TEST(Repeat, NestedRepeatsAndAPlanCallInsideOne) {
  LOAD(p, load_text("repeat", import_symmbot() + R"(
plan nod { start: rotate(5 deg), rotate(-5 deg) -> done; }
plan scan {
  start: repeat 2 { take_data, repeat 3 { rotate(10 deg) } }, translate(1 m) -> s1;
  s1: repeat 2 { nod(), translate(0.5 m) } -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("scan"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"take_data", "rotate(10.0 deg)", "rotate(10.0 deg)", "rotate(10.0 deg)", "take_data", "rotate(10.0 deg)",
                                 "rotate(10.0 deg)", "rotate(10.0 deg)", "translate(1.00 m)", "rotate(5.0 deg)", "rotate(-5.0 deg)",
                                 "translate(0.50 m)", "rotate(5.0 deg)", "rotate(-5.0 deg)", "translate(0.50 m)"}));
  EXPECT_EQ(r.done, (Strings{"nod", "nod", "scan"}));
}

// --- 4. state timeouts ----------------------------------------------------------------

TEST(Timeouts, ASelfLoopingStateLeavesAfterExactlyNCycles) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan look {
  start: take_data -> s1;
  s1: if corner_visible() -> done else rotate(45 deg), take_data -> s1 timeout 8 cycles -> lost;
  lost: translate(-1 m) -> done;
}
)"));
  FakePorts ports(p.program);  // no corner ever
  const RunLog r = run_all(p.plans, ports, forced("look"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  Strings want{"take_data"};
  for (int i = 0; i < 4; ++i) want.insert(want.end(), {"rotate(45.0 deg)", "take_data"});
  want.push_back("translate(-1.00 m)");
  EXPECT_EQ(actions(r), want);
  ASSERT_EQ(r.reports.size(), 10u);
  EXPECT_EQ(r.reports[9].state, "lost");
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"plan look: state s1 timed out after 8 cycles -> lost"}, &at), 1);
  EXPECT_EQ(at, 10u);
}

TEST(Timeouts, ATimeoutInTheMiddleOfAStatesCyclesDropsTheRest) {
  // 7 cycles: the 4th rotate(45) is the 7th, its take_data is never run.
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan look {
  start: rotate(1 deg) -> s1;
  s1: rotate(45 deg), take_data -> s1 timeout 7 cycles -> lost;
  lost: translate(-1 m) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("look"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  Strings want{"rotate(1.0 deg)"};
  for (int i = 0; i < 3; ++i) want.insert(want.end(), {"rotate(45.0 deg)", "take_data"});
  want.insert(want.end(), {"rotate(45.0 deg)", "translate(-1.00 m)"});
  EXPECT_EQ(actions(r), want);
  EXPECT_EQ(count_events(r, {"state s1 timed out after 7 cycles -> lost"}), 1);
}

TEST(Timeouts, SecondsFollowTheClockFigures) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan creep {
  start: take_data -> s1;
  s1: translate(0.5 m) -> s1 timeout 5 s -> s2;
  s2: rotate(1 deg) -> done;
}
)"));
  {
    // 0.5 m at 0.25 m/s is 2 s: 4 s after two, 6 s after three (the take_data before s1 does not count).
    FakePorts ports(p.program);
    const RunLog r = run_all(p.plans, ports, forced("creep"));
    SCOPED_TRACE(dump(r));
    EXPECT_EQ(actions(r), (Strings{"take_data", "translate(0.50 m)", "translate(0.50 m)", "translate(0.50 m)", "rotate(1.0 deg)"}));
    EXPECT_EQ(count_events(r, {"plan creep: state s1 timed out after", "-> s2"}), 1);
  }
  {
    // The clock comes from the options: at 0.5 m/s each one is 1 s, five of them.
    FakePorts ports(p.program);
    auto o = forced("creep");
    o.clock.drive_speed_mps = 0.5;
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(dump(r));
    EXPECT_EQ(actions(r), (Strings{"take_data", "translate(0.50 m)", "translate(0.50 m)", "translate(0.50 m)", "translate(0.50 m)",
                                   "translate(0.50 m)", "rotate(1.0 deg)"}));
  }
  {
    // A bumped translation went half as far (the fake): 1 s. Bumps on the
    // first two: 1 s + back-off 0.3 m (1.2 s) + 1 s + 1.2 s = 4.4 s, then a
    // whole one: 6.4 s.
    FakePorts ports(p.program);
    ports.bumps = {true, false, true, false, false};
    const RunLog r = run_all(p.plans, ports, forced("creep"));
    SCOPED_TRACE(dump(r));
    EXPECT_EQ(actions(r), (Strings{"take_data", "translate(0.50 m)", "translate(-0.30 m)", "translate(0.50 m)", "translate(-0.30 m)",
                                   "translate(0.50 m)", "rotate(1.0 deg)"}));
  }
}

TEST(Timeouts, SecondsOfRotationsAndTakeData) {
  // rotate(45 deg) is 0.785 rad at 0.8 rad/s: 0.982 s; take_data 0.5 s. Two
  // loops are 2.963 s < 2.97 s; the third rotation makes 3.945 s: its
  // take_data is dropped.
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan look {
  start: translate(1 m) -> s1;
  s1: rotate(45 deg), take_data -> s1 timeout 2.97 s -> s2;
  s2: translate(-1 m) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("look"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(45.0 deg)", "take_data", "rotate(45.0 deg)", "take_data", "rotate(45.0 deg)",
                                 "translate(-1.00 m)"}));
  // A store action is 0.05 s (options.clock.store_action_s).
  LOAD(q, load_text("timeouts2", import_symmbot() + R"(
plan tidy {
  start: translate(1 m) -> s1;
  s1: forget_non_floor() -> s1 timeout 0.12 s -> s2;
  s2: translate(-1 m) -> done;
}
)"));
  FakePorts ports2(q.program);
  const RunLog r2 = run_all(q.plans, ports2, forced("tidy"));
  EXPECT_EQ(actions(r2), (Strings{"translate(1.00 m)", "forget_non_floor", "forget_non_floor", "forget_non_floor", "translate(-1.00 m)"}))
      << dump(r2);
}

TEST(Timeouts, ATimeoutInterruptsALongTrace) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
shape square_1m_ccw = e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4{center:(-0.5, 0.5) m, axis: z};
plan whole { start: trace square_1m_ccw with base -> done; }
plan cut {
  start: trace square_1m_ccw with base -> done timeout 3 cycles -> stop;
  stop: rotate(-1 deg) -> done;
}
)"));
  FakePorts whole_ports(p.program);
  const RunLog whole = run_all(p.plans, whole_ports, forced("whole"));
  ASSERT_EQ(whole.finish, Finish::PlanDone) << dump(whole);
  ASSERT_GT(whole.reports.size(), 4u);
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("cut"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  const Strings whole_actions = actions(whole);
  Strings want(whole_actions.begin(), whole_actions.begin() + 3);
  want.push_back("rotate(-1.0 deg)");
  EXPECT_EQ(actions(r), want);
  EXPECT_EQ(actions(r)[0], "translate(1.00 m)");
  EXPECT_EQ(count_events(r, {"plan cut: state start timed out after 3 cycles -> stop"}), 1);
}

TEST(Timeouts, TheClockRestartsWhenTheStateIsEnteredFromAnother) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan pingpong {
  start: rotate(1 deg) -> b timeout 2 cycles -> out;
  b: rotate(2 deg) -> start;
  out: rotate(3 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  auto o = forced("pingpong");
  o.max_cycles = 10;
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::MaxCycles);
  Strings want;
  for (int i = 0; i < 5; ++i) want.insert(want.end(), {"rotate(1.0 deg)", "rotate(2.0 deg)"});
  EXPECT_EQ(actions(r), want);
  EXPECT_TRUE(events(r).empty());
}

TEST(Timeouts, ATimeoutToDoneEndsACalledPlanAndTheCallerGoesOn) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan inner { start: rotate(1 deg) -> start timeout 2 cycles -> done; }
plan outer { start: translate(1 m), inner(), rotate(9 deg) -> done; }
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(1.0 deg)", "rotate(1.0 deg)", "rotate(9.0 deg)"}));
  EXPECT_EQ(r.done, (Strings{"inner", "outer"}));
  EXPECT_EQ(count_events(r, {"plan inner: state start timed out after 2 cycles -> done"}), 1);
}

TEST(Timeouts, AnOuterStatesTimeoutEndsTheCalledPlan) {
  LOAD(p, load_text("timeouts", import_symmbot() + R"(
plan spin { start: if localized() -> done else rotate(10 deg) -> start; }
plan outer {
  start: translate(1 m), spin() -> done timeout 4 cycles -> out;
  out: rotate(-7 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(10.0 deg)", "rotate(10.0 deg)", "rotate(10.0 deg)", "rotate(-7.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"outer/start", "spin/start", "spin/start", "spin/start", "outer/out"}));
  EXPECT_EQ(r.done, Strings{"outer"});
  EXPECT_EQ(count_events(r, {"plan outer: state start timed out after 4 cycles -> out"}), 1);
}

// --- 5. on bump ---------------------------------------------------------------------------

TEST(OnBump, ABumpDuringATraceBacksOffThenGoesToTheHandlerState) {
  LOAD(p, load_text("bump", import_symmbot() + R"(
shape square_1m_ccw = e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4{center:(-0.5, 0.5) m, axis: z};
plan drive {
  on bump -> recover;
  start: trace square_1m_ccw with base -> s1;
  s1: rotate(123 deg) -> done;
  recover: rotate(-45 deg), translate(0.2 m) -> done;
}
)"));
  FakePorts ports(p.program);
  ports.bumps = {false, true};  // the second side
  const RunLog r = run_all(p.plans, ports, forced("drive"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(90.0 deg)", "translate(1.00 m)", "translate(-0.30 m)", "rotate(-45.0 deg)",
                                 "translate(0.20 m)"}));
  ASSERT_EQ(r.reports.size(), 6u);
  EXPECT_TRUE(r.reports[2].result.bumped);
  EXPECT_TRUE(r.reports[3].reactive);
  EXPECT_EQ(r.reports[3].plan, "avoid_obstacle");
  EXPECT_EQ(r.reports[4].state, "recover");
  EXPECT_EQ(r.done, Strings{"drive"});
  EXPECT_EQ(count_events(r, {"plan drive: bump -> recover (after the back-off)"}), 1);
}

TEST(OnBump, TheCallersHandlerDropsTheCalledPlan) {
  LOAD(p, load_text("bump", import_symmbot() + R"(
plan inner { start: translate(1 m), translate(2 m) -> s1; s1: rotate(5 deg) -> done; }
plan outer {
  on bump -> recover;
  start: rotate(1 deg), inner(), rotate(10 deg) -> done;
  recover: rotate(-45 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  ports.bumps = {true};
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "translate(1.00 m)", "translate(-0.30 m)", "rotate(-45.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"outer/start", "inner/start", "avoid_obstacle/", "outer/recover"}));
  EXPECT_EQ(r.done, Strings{"outer"});
  EXPECT_EQ(count_events(r, {"plan outer: bump -> recover"}), 1);
}

TEST(OnBump, TheInnermostHandlerWinsAndTheCallerGoesOn) {
  LOAD(p, load_text("bump", import_symmbot() + R"(
plan inner {
  on bump -> back;
  start: translate(1 m), translate(2 m) -> s1;
  s1: rotate(5 deg) -> done;
  back: rotate(6 deg) -> done;
}
plan outer {
  on bump -> recover;
  start: inner(), rotate(10 deg) -> done;
  recover: rotate(-45 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  ports.bumps = {true};
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "translate(-0.30 m)", "rotate(6.0 deg)", "rotate(10.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"inner/start", "avoid_obstacle/", "inner/back", "outer/start"}));
  EXPECT_EQ(r.done, (Strings{"inner", "outer"}));
  EXPECT_EQ(count_events(r, {"plan inner: bump -> back"}), 1);
  EXPECT_EQ(count_events(r, {"plan outer: bump"}), 0);
}

TEST(OnBump, ABumpOnThePlansLastCycleNamesOnlyWhatHappens) {
  // The bumped translation ends the plan. Whether the handler still runs or
  // not, the events must not name a state the plan never goes to.
  LOAD(p, load_text("bump", import_symmbot() + R"(
plan p { on bump -> r; start: rotate(2 deg), translate(1 m) -> done; r: rotate(1 deg) -> done; }
)"));
  FakePorts ports(p.program);
  ports.bumps = {true};
  const RunLog r = run_all(p.plans, ports, forced("p"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  const Strings a = actions(r);
  ASSERT_GE(a.size(), 3u);
  EXPECT_EQ((Strings{a.begin(), a.begin() + 3}), (Strings{"rotate(2.0 deg)", "translate(1.00 m)", "translate(-0.30 m)"}));
  const bool handled = a.size() == 4 && a[3] == "rotate(1.0 deg)" && r.reports[3].state == "r";
  EXPECT_EQ(count_events(r, {"plan p: bump -> r"}), handled ? 1 : 0);
}

TEST(OnBump, WithoutAHandlerThePlanGoesOnAfterTheBackOff) {
  LOAD(p, load_text("bump", import_symmbot() + R"(
plan inner { start: translate(1 m), translate(2 m) -> done; }
plan outer { start: inner(), rotate(10 deg) -> done; }
)"));
  FakePorts ports(p.program);
  ports.bumps = {true};
  const RunLog r = run_all(p.plans, ports, forced("outer"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "translate(-0.30 m)", "translate(2.00 m)", "rotate(10.0 deg)"}));
  EXPECT_EQ(r.done, (Strings{"inner", "outer"}));
  EXPECT_TRUE(events(r).empty());
}

// --- 6. on failure ------------------------------------------------------------------------

TEST(OnFailure, ADivisionByZeroGoesToTheHandlerAndTheRunGoesOn) {
  LOAD(p, load_text("failure", import_symmbot() + R"(
plan p {
  let zero_len = 0;
  on failure -> recover;
  start: rotate(1 deg) -> s1;
  s1: translate(1 m / zero_len) -> done;
  recover: rotate(-1 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("p"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(-1.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"p/start", "p/recover"}));
  EXPECT_EQ(r.done, Strings{"p"});
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"plan p: failure (", "division by zero", ") -> recover"}, &at), 1);
  EXPECT_EQ(at, 2u);
}

TEST(OnFailure, ASkillErrorGoesToTheHandler) {
  LOAD(p, load_text("failure", import_symmbot() + R"(
query posts = O where radius < 0.5 m;
plan p {
  on failure -> recover;
  start: take_data -> s1;
  s1: if distance_to(nearest(posts)) < 1 m -> done else rotate(45 deg) -> done;
  recover: rotate(-1 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("p"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"take_data", "rotate(-1.0 deg)"}));
  EXPECT_EQ(count_events(r, {"plan p: failure (", "nearest", "-> recover"}), 1);
}

TEST(OnFailure, WithoutAHandlerTheForcedPlanFailsAsBefore) {
  LOAD(p, load_text("failure", import_symmbot() + R"(
plan p {
  let zero_len = 0;
  start: rotate(1 deg) -> s1;
  s1: translate(1 m / zero_len) -> done;
}
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports, forced("p"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::Failed);
  EXPECT_NE(r.why.find("division by zero"), std::string::npos) << r.why;
  EXPECT_EQ(actions(r), Strings{"rotate(1.0 deg)"});
}

TEST(OnFailure, AHandlerThatFailsEveryTimeEndsTheRunAfterMaxPlanFailures) {
  LOAD(p, load_text("failure", import_symmbot() + R"(
plan p {
  let zero_len = 0;
  on failure -> recover;
  start: rotate(1 deg) -> s1;
  s1: translate(1 m / zero_len) -> done;
  recover: translate(2 m / zero_len) -> done;
}
)"));
  for (const int max : {1, 3, 5}) {
    SCOPED_TRACE(fmt::format("max_plan_failures {}", max));
    FakePorts ports(p.program);
    auto o = forced("p");
    o.max_plan_failures = max;
    auto brain = executor::Executor::create(p.plans, ports, o);
    ASSERT_TRUE(brain) << brain.error().message;
    EXPECT_EQ((*brain)->run(), Finish::Failed);
    EXPECT_NE((*brain)->why().find("division by zero"), std::string::npos) << (*brain)->why();
    EXPECT_EQ((*brain)->intention().failures, max);
    ASSERT_EQ(ports.commands().size(), 1u);  // the rotation, then failures only
    EXPECT_TRUE(is_rotate(ports.commands()[0], 1));
  }
}

// --- 7. preemption ------------------------------------------------------------------------

// g_work runs `work` while work_open is uncertain; g_alarm (above it) runs
// `escape` while alarm is known. The fake raises the alarm after the
// `alarm_on`-th rotate(1 deg), lowers it after the `alarm_off`-th
// translate(-1 m), and closes work_open at rotate(5 deg), work's last.
const char* kPreemptBeliefs = R"(
belief work_open : FACT = 0 uncertainty inf;
belief alarm : FACT = 0 uncertainty inf;
)";
std::string preempt_program(const std::string& work_items, const std::string& escape_items, int alarm_priority = 1) {
  return std::string(kPreemptBeliefs) + fmt::format(R"(
plan work {{
  {}
  start: rotate(1 deg), rotate(2 deg) -> s1;
  s1: rotate(3 deg), rotate(4 deg) -> s2;
  s2: rotate(5 deg) -> done;
}}
plan escape {{
  {}
  start: translate(-1 m) -> done;
}}
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority {} achieve escape when known(alarm);
)",
                                                    work_items, escape_items, alarm_priority);
}
void script_alarm(FakePorts& ports, int alarm_on = 1, int alarm_off = 1, bool close_work_on_escape = false) {
  auto rotations = std::make_shared<int>(0), escapes = std::make_shared<int>(0);
  ports.on_command = [=](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (is_rotate(c, 1) && ++*rotations == alarm_on) set_uncertainty(v, "alarm", 0.0);
    if (is_translate(c, -1)) {
      if (++*escapes == alarm_off) set_uncertainty(v, "alarm", std::numeric_limits<double>::infinity());
      if (close_work_on_escape) set_uncertainty(v, "work_open", 0.0);
    }
    if (is_rotate(c, 5)) set_uncertainty(v, "work_open", 0.0);
  };
}

TEST(Preemption, AHigherGoalTakesOverAtTheNextStateBoundaryAndThePlanResumesInItsState) {
  LOAD(p, load_text("preempt", preempt_program("", "")));
  FakePorts ports(p.program);
  script_alarm(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  // The alarm after rotate(1): rotate(2) is still queued, so escape waits for s1.
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(3.0 deg)", "rotate(4.0 deg)",
                                 "rotate(5.0 deg)"}));
  EXPECT_EQ(goals(r), (Strings{"g_work", "g_work", "g_alarm", "g_work", "g_work", "g_work"}));
  EXPECT_EQ(places(r), (Strings{"work/start", "work/start", "escape/start", "work/s1", "work/s1", "work/s2"}));
  EXPECT_EQ(r.done, (Strings{"escape", "work"}));
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan work, state s1)"}, &at), 1);
  EXPECT_EQ(at, 3u);
  EXPECT_EQ(count_events(r, {"goal g_work resumes (", "plan work", "state s1"}, &at), 1);
  EXPECT_EQ(at, 4u);
  EXPECT_EQ(count_events(r, {"urgent"}), 0);
}

TEST(Preemption, AnUrgentPlanTakesOverAtOnceDroppingTheQueuedCycles) {
  LOAD(p, load_text("preempt", preempt_program("", "urgent;")));
  FakePorts ports(p.program);
  script_alarm(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  // rotate(2) was queued: dropped; the state is entered again when work resumes.
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "translate(-1.00 m)", "rotate(1.0 deg)", "rotate(2.0 deg)", "rotate(3.0 deg)",
                                 "rotate(4.0 deg)", "rotate(5.0 deg)"}));
  EXPECT_EQ(goals(r), (Strings{"g_work", "g_alarm", "g_work", "g_work", "g_work", "g_work", "g_work"}));
  EXPECT_EQ(r.done, (Strings{"escape", "work"}));
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan work, state start)"}, &at), 1);
  EXPECT_EQ(at, 2u);
  EXPECT_EQ(count_events(r, {"goal g_work resumes (", "state start"}, &at), 1);
  EXPECT_EQ(at, 3u);
}

TEST(Preemption, AnUrgentPlanCutsATraceShort) {
  LOAD(p, load_text("preempt", std::string(kPreemptBeliefs) + R"(
shape square_1m_ccw = e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4{center:(-0.5, 0.5) m, axis: z};
plan work { start: rotate(1 deg) -> s1; s1: trace square_1m_ccw with base -> s2; s2: rotate(5 deg) -> done; }
plan escape { urgent; start: translate(-1 m) -> done; }
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority 1 achieve escape when known(alarm);
)"));
  FakePorts ports(p.program);
  int n = 0;
  ports.on_command = [&n](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (c.kind == Kind::Rotate && std::abs(c.value - M_PI / 2) < 1e-9 && ++n == 1) set_uncertainty(v, "alarm", 0.0);  // the first corner
    if (is_translate(c, -1)) set_uncertainty(v, "alarm", std::numeric_limits<double>::infinity());
    if (is_rotate(c, 5)) set_uncertainty(v, "work_open", 0.0);
  };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  const Strings a = actions(r);
  ASSERT_GE(a.size(), 5u);
  EXPECT_EQ((Strings{a.begin(), a.begin() + 5}),
            (Strings{"rotate(1.0 deg)", "translate(1.00 m)", "rotate(90.0 deg)", "translate(-1.00 m)", "translate(1.00 m)"}));
  // The trace starts over when work resumes in s1, then s2.
  EXPECT_EQ(a.back(), "rotate(5.0 deg)");
  EXPECT_EQ(places(r)[3], "escape/start");
  EXPECT_EQ(places(r)[4], "work/s1");
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan work, state s1)"}), 1);
}

TEST(Preemption, OnPreemptStartRestartsThePlan) {
  LOAD(p, load_text("preempt", preempt_program("on preempt -> start;", "")));
  FakePorts ports(p.program);
  script_alarm(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(1.0 deg)", "rotate(2.0 deg)",
                                 "rotate(3.0 deg)", "rotate(4.0 deg)", "rotate(5.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"work/start", "work/start", "escape/start", "work/start", "work/start", "work/s1", "work/s1", "work/s2"}));
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan work, state s1)"}), 1);
  EXPECT_EQ(count_events(r, {"goal g_work resumes (", "state start"}), 1);
}

TEST(Preemption, OnPreemptResumeIsTheDefault) {
  LOAD(p, load_text("preempt", preempt_program("on preempt -> resume;", "")));
  FakePorts ports(p.program);
  script_alarm(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(3.0 deg)", "rotate(4.0 deg)",
                                 "rotate(5.0 deg)"}));
}

TEST(Preemption, APreemptedGoalThatNoLongerAppliesIsDropped) {
  LOAD(p, load_text("preempt", preempt_program("", "")));
  FakePorts ports(p.program);
  script_alarm(ports, 1, 1, /*close_work_on_escape=*/true);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)"}));
  EXPECT_EQ(r.done, Strings{"escape"});
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work"}), 1);
  // No cycle follows: the line is in no report, but the executor dropped it (NoGoal, not a resume).
  EXPECT_EQ(count_events(r, {"resumes"}), 0);
}

TEST(Preemption, TheDroppedLineIsReportedWhenAnotherGoalRunsNext) {
  LOAD(p, load_text("preempt", std::string(kPreemptBeliefs) + R"(
plan work { start: rotate(1 deg), rotate(2 deg) -> s1; s1: rotate(3 deg) -> done; }
plan escape { start: translate(-1 m) -> done; }
plan idle { start: rotate(7 deg) -> done; }
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority 1 achieve escape when known(alarm);
goal g_idle priority 3 achieve idle when known(work_open);
)"));
  FakePorts ports(p.program);
  script_alarm(ports, 1, 1, /*close_work_on_escape=*/true);
  auto idle_runs = std::make_shared<int>(0);
  auto base = ports.on_command;
  ports.on_command = [=](std::uint64_t s, const Command& c, executor::BeliefView& v) {
    base(s, c, v);
    if (is_rotate(c, 7) && ++*idle_runs == 1) set_uncertainty(v, "work_open", std::numeric_limits<double>::infinity());
  };
  auto o = executor::ExecutorOptions{};
  o.max_cycles = 20;
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(dump(r));
  // After escape work_open is known: g_work's intention is dropped and g_idle runs.
  ASSERT_GE(r.reports.size(), 4u);
  const Strings a = actions(r);
  EXPECT_EQ((Strings{a.begin(), a.begin() + 4}),
            (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(7.0 deg)"}));
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"goal g_work no longer applies"}, &at), 1);
  EXPECT_EQ(at, 4u);
  // g_work applies again afterwards: it starts afresh (from start), not resumed.
  ASSERT_GE(r.reports.size(), 5u);
  EXPECT_EQ(r.reports[4].action, "rotate(1.0 deg)");
  EXPECT_EQ(r.reports[4].state, "start");
  EXPECT_EQ(count_events(r, {"resumes"}), 0);
}

TEST(Preemption, AGoalAboveThePreemptedOneRunsFirst) {
  // The alarm stays up for two escapes: escape's goal still applies when it
  // is done, so it runs again before work resumes.
  LOAD(p, load_text("preempt", preempt_program("", "")));
  FakePorts ports(p.program);
  script_alarm(ports, 1, /*alarm_off=*/2);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "translate(-1.00 m)", "rotate(3.0 deg)",
                                 "rotate(4.0 deg)", "rotate(5.0 deg)"}));
  EXPECT_EQ(r.done, (Strings{"escape", "escape", "work"}));
  EXPECT_EQ(count_events(r, {"goal g_work resumes"}), 1);
}

TEST(Preemption, OnlyAStrictlyHigherGoalWhosePlanWhenHoldsPreempts) {
  {
    // Equal priority: work runs to its end, then escape.
    LOAD(p, load_text("preempt", preempt_program("", "", /*alarm_priority=*/2)));
    FakePorts ports(p.program);
    script_alarm(ports);
    const RunLog r = run_all(p.plans, ports);
    SCOPED_TRACE(dump(r));
    EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "rotate(3.0 deg)", "rotate(4.0 deg)", "rotate(5.0 deg)",
                                   "translate(-1.00 m)"}));
    EXPECT_EQ(count_events(r, {"preempts"}), 0);
  }
  {
    // escape's own `when` is false: it does not apply, so it preempts nothing.
    LOAD(p, load_text("preempt", preempt_program("", "when uncertain(work_open) and known(work_open);")));
    FakePorts ports(p.program);
    script_alarm(ports);
    const RunLog r = run_all(p.plans, ports);
    SCOPED_TRACE(dump(r));
    EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "rotate(3.0 deg)", "rotate(4.0 deg)", "rotate(5.0 deg)"}));
    EXPECT_EQ(count_events(r, {"preempts"}), 0);
  }
}

TEST(Preemption, APreemptedSubPlanResumesInsideTheCall) {
  LOAD(p, load_text("preempt", std::string(kPreemptBeliefs) + R"(
plan inner { start: rotate(1 deg), rotate(2 deg) -> s1; s1: rotate(3 deg) -> done; }
plan work { start: translate(1 m), inner(), rotate(4 deg) -> s1; s1: rotate(5 deg) -> done; }
plan escape { start: translate(-1 m) -> done; }
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority 1 achieve escape when known(alarm);
)"));
  FakePorts ports(p.program);
  script_alarm(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  EXPECT_EQ(actions(r), (Strings{"translate(1.00 m)", "rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(3.0 deg)",
                                 "rotate(4.0 deg)", "rotate(5.0 deg)"}));
  EXPECT_EQ(places(r), (Strings{"work/start", "inner/start", "inner/start", "escape/start", "inner/s1", "work/start", "work/s1"}));
  EXPECT_EQ(r.done, (Strings{"escape", "inner", "work"}));
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan inner, state s1)"}), 1);
}

// Three goals: panic (0) preempts escape (1), which preempted work (2); they
// resume last first.
const char* kNestedPreemption = R"(
belief work_open : FACT = 0 uncertainty inf;
belief alarm : FACT = 0 uncertainty inf;
belief fire : FACT = 0 uncertainty inf;
plan work {
  start: rotate(1 deg), rotate(2 deg) -> s1;
  s1: rotate(3 deg), rotate(4 deg) -> s2;
  s2: rotate(5 deg) -> done;
}
plan escape { start: translate(-1 m) -> s1; s1: rotate(180 deg) -> done; }
plan panic { start: rotate(-90 deg) -> done; }
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority 1 achieve escape when known(alarm);
goal g_fire priority 0 achieve panic when known(fire);
)";
void script_nested(FakePorts& ports) {
  ports.on_command = [](std::uint64_t, const Command& c, executor::BeliefView& v) {
    const double inf = std::numeric_limits<double>::infinity();
    if (is_rotate(c, 1)) set_uncertainty(v, "alarm", 0.0);
    if (is_translate(c, -1)) set_uncertainty(v, "fire", 0.0);
    if (is_rotate(c, -90)) set_uncertainty(v, "fire", inf);
    if (is_rotate(c, 180)) set_uncertainty(v, "alarm", inf);
    if (is_rotate(c, 5)) set_uncertainty(v, "work_open", 0.0);
  };
}

TEST(Preemption, APreemptingPlanCanBePreemptedInTurnAndTheyResumeLastFirst) {
  LOAD(p, load_text("preempt", kNestedPreemption));
  FakePorts ports(p.program);
  script_nested(ports);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
  // rotate(1 deg) raises the alarm (the work waits for s1), escape's translate the fire (escape waits in s1).
  EXPECT_EQ(actions(r), (Strings{"rotate(1.0 deg)", "rotate(2.0 deg)", "translate(-1.00 m)", "rotate(-90.0 deg)", "rotate(180.0 deg)",
                                 "rotate(3.0 deg)", "rotate(4.0 deg)", "rotate(5.0 deg)"}));
  EXPECT_EQ(goals(r), (Strings{"g_work", "g_work", "g_alarm", "g_fire", "g_alarm", "g_work", "g_work", "g_work"}));
  EXPECT_EQ(r.done, (Strings{"panic", "escape", "work"}));
  std::uint64_t at = 0;
  EXPECT_EQ(count_events(r, {"goal g_alarm preempts goal g_work (plan work, state s1)"}, &at), 1);
  EXPECT_EQ(at, 3u);
  EXPECT_EQ(count_events(r, {"goal g_fire preempts goal g_alarm (plan escape, state s1)"}, &at), 1);
  EXPECT_EQ(at, 4u);
  EXPECT_EQ(count_events(r, {"goal g_alarm resumes (", "state s1"}, &at), 1);
  EXPECT_EQ(at, 5u);
  EXPECT_EQ(count_events(r, {"goal g_work resumes (", "state s1"}, &at), 1);
  EXPECT_EQ(at, 6u);
}

// --- 8. queries in conditions ---------------------------------------------------------

wp::Cylinder cylinder(Eigen::Vector3d at, double radius_m) {
  wp::Cylinder c;
  c.axis_point = at;
  c.axis = Eigen::Vector3d::UnitZ();
  c.radius_m = radius_m;
  c.length_m = 1.0;
  c.rms_m = 0.01;
  c.support = 500;
  c.area_m2 = 1.0;
  return c;
}

TEST(Queries, ExistsCountAndNearestReachTheBeliefs) {
  // Over a real store: two posts (cylinders: e wr O wr R) seen in the first frame; the queries run
  // over the executor's copy of the store.
  LOAD(p, load_text("queries", import_symmbot() + R"(
query posts = e wr O wr R where radius < 0.5 m;
plan visit {
  start: take_data -> s0;
  s0: if exists(posts) rotate(1 deg) -> s1 else rotate(2 deg) -> s1;
  s1: if count(e wr O wr R where radius > 0 m) == 2 and count(posts) == 1 rotate(3 deg) -> s2 else rotate(4 deg) -> s2;
  s2: if exists(e wr O wr R where radius > 5 m) rotate(5 deg) -> s3 else rotate(6 deg) -> s3;
  s3: if distance_to(nearest(posts)) < 100 m rotate(7 deg) -> done else rotate(8 deg) -> done;
}
)"));
  FakePorts ports(p.program, /*real_store=*/true);
  ASSERT_EQ(ports.setup_error, "");
  wp::WpSet w = percept();
  w.cylinders.push_back(cylinder({0.0, 2.0, 0.5}, 0.3));
  w.cylinders.push_back(cylinder({3.0, 3.0, 0.5}, 2.0));
  ports.percepts.push_back(w);
  const RunLog r = run_all(p.plans, ports, forced("visit"));
  SCOPED_TRACE(dump(r));
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  EXPECT_EQ(actions(r), (Strings{"take_data", "rotate(1.0 deg)", "rotate(3.0 deg)", "rotate(6.0 deg)", "rotate(7.0 deg)"}));
}

// --- 9. saving and resuming -----------------------------------------------------------

// run_cut (fake_ports.hpp) resumes through JSON text; this one hands
// intention() to the fresh executor directly.
CutRun run_cut_direct(const lang::PlanProgram& plans, FakePorts& ports, executor::ExecutorOptions options, std::uint64_t cut) {
  CutRun r;
  std::uint64_t next = 0;
  executor::IntentionState saved;
  {
    executor::ExecutorOptions first = options;
    first.max_cycles = cut;
    auto brain = executor::Executor::create(plans, ports, first);
    if (!brain) return r.why = "create: " + brain.error().message, r;
    r.first = (*brain)->run([&](const CycleReport& c) { r.reports.push_back(c); });
    saved = (*brain)->intention();
    next = (*brain)->next_seq();
  }
  r.intention = saved;
  r.saved = executor::to_json(saved).dump();
  options.first_seq = next;
  auto brain = executor::Executor::create(plans, ports, options);
  if (!brain) return r.why = "create: " + brain.error().message, r;
  if (auto resumed = (*brain)->resume(saved); !resumed) return r.why = "resume: " + resumed.error().message, r;
  r.finish = (*brain)->run([&](const CycleReport& c) { r.reports.push_back(c); });
  r.why = (*brain)->why();
  r.done = (*brain)->plans_done();
  return r;
}

// A goal-driven run with a sub-plan with parameters, repeats, a timeout and
// a preemption (urgent or not); the fake flips the beliefs from what the
// robot did (so that both halves of a cut run see the same world).
std::string resume_program(bool urgent) {
  return std::string(kPreemptBeliefs) + fmt::format(R"(
plan inner(step: length = 1 m) {{
  start: translate(step), rotate(10 deg) -> s1;
  s1: repeat 2 {{ rotate(5 deg), translate(step / 2) }} -> done;
}}
plan work {{
  start: take_data, inner(0.5 m), rotate(20 deg) -> s1;
  s1: repeat 3 {{ rotate(30 deg) }} -> s2;
  s2: if known(alarm) -> done else rotate(45 deg), translate(0.25 m) -> s2 timeout 5 cycles -> s3;
  s3: inner(), set_plan_done() -> done;
}}
plan escape {{
  {}
  start: translate(-1 m), rotate(180 deg) -> done;
}}
goal g_work priority 2 achieve work when uncertain(work_open);
goal g_alarm priority 1 achieve escape when known(alarm);
)",
                                                    urgent ? "urgent;" : "");
}
void script_resume(FakePorts& ports) {
  FakePorts* self = &ports;
  ports.on_command = [self](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (self->received.size() == 2) set_uncertainty(v, "alarm", 0.0);  // after inner's translate: its rotate(10 deg) is queued
    if (is_translate(c, -1)) set_uncertainty(v, "alarm", std::numeric_limits<double>::infinity());
    if (c.kind == Kind::Store && c.store == beliefs::StoreCommand::SetPlanDone) set_uncertainty(v, "work_open", 0.0);
  };
}

TEST(ResumePlans, EveryCutOfARunWithSubPlansRepeatsTimeoutsAndPreemptionResumesToTheSameRun) {
  for (const bool urgent : {false, true}) {
    SCOPED_TRACE(urgent ? "urgent" : "at a state boundary");
    LOAD(p, load_text("resume", resume_program(urgent)));
    FakePorts whole_ports(p.program);
    script_resume(whole_ports);
    const RunLog whole = run_all(p.plans, whole_ports);
    ASSERT_EQ(whole.finish, Finish::NoGoal) << dump(whole);
    // The run itself, so that the cuts compare against what the spec says.
    Strings want_actions{"take_data", "translate(0.50 m)"};
    if (urgent) {
      // At once: inner's queued rotate(10 deg) is dropped; inner's start is entered again when work resumes.
      want_actions.insert(want_actions.end(), {"translate(-1.00 m)", "rotate(180.0 deg)", "translate(0.50 m)", "rotate(10.0 deg)"});
    } else {
      // At the next state boundary: inner enters s1.
      want_actions.insert(want_actions.end(), {"rotate(10.0 deg)", "translate(-1.00 m)", "rotate(180.0 deg)"});
    }
    want_actions.insert(want_actions.end(),
                        {// inner's s1, then work goes on after the call
                         "rotate(5.0 deg)", "translate(0.25 m)", "rotate(5.0 deg)", "translate(0.25 m)", "rotate(20.0 deg)",
                         "rotate(30.0 deg)", "rotate(30.0 deg)", "rotate(30.0 deg)",
                         // s2 times out after 5 cycles, in the middle of its third loop
                         "rotate(45.0 deg)", "translate(0.25 m)", "rotate(45.0 deg)", "translate(0.25 m)", "rotate(45.0 deg)",
                         // s3: inner() with its default step
                         "translate(1.00 m)", "rotate(10.0 deg)", "rotate(5.0 deg)", "translate(0.50 m)", "rotate(5.0 deg)",
                         "translate(0.50 m)", "set_plan_done"});
    EXPECT_EQ(actions(whole), want_actions) << dump(whole);
    EXPECT_EQ(whole.done, (Strings{"escape", "inner", "inner", "work"})) << dump(whole);
    EXPECT_EQ(count_events(whole, {urgent ? "goal g_alarm preempts goal g_work (plan inner, state start)"
                                          : "goal g_alarm preempts goal g_work (plan inner, state s1)"}),
              1)
        << dump(whole);
    EXPECT_EQ(count_events(whole, {"timed out after 5 cycles -> s3"}), 1) << dump(whole);
    EXPECT_EQ(count_events(whole, {"goal g_work resumes"}), 1) << dump(whole);
    const auto want = cycles_text(whole.reports);
    for (const bool via_json : {true, false}) {
      for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
        SCOPED_TRACE(fmt::format("cut after cycle {}{}", cut, via_json ? " (JSON)" : " (intention())"));
        FakePorts ports(p.program);
        script_resume(ports);
        const CutRun r = via_json ? run_cut(p.plans, ports, {}, cut) : run_cut_direct(p.plans, ports, {}, cut);
        EXPECT_EQ(r.first, Finish::MaxCycles);
        EXPECT_EQ(r.finish, Finish::NoGoal) << r.why << "\n" << r.saved;
        EXPECT_EQ(cycles_text(r.reports), want) << r.saved;
        EXPECT_EQ(r.done, whole.done);
        EXPECT_EQ(ports.commands(), whole_ports.commands());
      }
    }
  }
}

TEST(ResumePlans, TheIntentionListsEveryFrameOutermostFirstAndTheSuspendedOnes) {
  LOAD(p, load_text("resume", resume_program(false)));
  // Cut after cycle 4 (escape's translate): work waits, suspended, in inner's s1.
  FakePorts ports(p.program);
  script_resume(ports);
  const CutRun r = run_cut(p.plans, ports, {}, 4);
  ASSERT_EQ(r.first, Finish::MaxCycles);
  const auto j = nlohmann::json::parse(r.saved);
  SCOPED_TRACE(j.dump(2));
  EXPECT_EQ(r.intention.goal, "g_alarm");
  EXPECT_EQ(r.intention.plan, "escape");
  ASSERT_TRUE(r.intention.frames.is_array());
  ASSERT_EQ(r.intention.frames.size(), 1u);
  EXPECT_EQ(r.intention.frames[0]["plan"], "escape");
  ASSERT_TRUE(r.intention.suspended.is_array());
  ASSERT_EQ(r.intention.suspended.size(), 1u);
  const auto& s = r.intention.suspended[0];
  EXPECT_EQ(s["goal"], "g_work");
  ASSERT_EQ(s["frames"].size(), 2u);
  EXPECT_EQ(s["frames"][0]["plan"], "work");
  EXPECT_EQ(s["frames"][0]["state"], "start");
  EXPECT_EQ(s["frames"][0]["transition"], 0);
  EXPECT_EQ(s["frames"][0]["next_step"], 2);  // after the call: rotate(20 deg)
  EXPECT_EQ(s["frames"][1]["plan"], "inner");
  EXPECT_EQ(s["frames"][1]["state"], "s1");
  EXPECT_EQ(s["frames"][1]["params"]["step"], (nlohmann::json{{"length_m", 0.5}}));
  for (const char* key : {"plan", "state", "transition", "next_step", "params", "state_cycles", "state_seconds"})
    EXPECT_TRUE(s["frames"][1].contains(key)) << key;
  EXPECT_EQ(j.at("frames"), r.intention.frames);
  EXPECT_EQ(j.at("suspended"), r.intention.suspended);
  EXPECT_EQ(r.finish, Finish::NoGoal) << r.why;
}

TEST(ResumePlans, EveryCutOfAForcedRunWithABumpHandlerAndASecondsTimeoutResumesToTheSameRun) {
  LOAD(p, load_text("resume", import_symmbot() + R"(
plan leg(d: length = 1 m) { start: translate(d), rotate(90 deg) -> done; }
plan drive {
  on bump -> recover;
  start: leg(), leg(2 m), translate(3 m) -> s1;
  s1: translate(0.5 m) -> s1 timeout 5 s -> s2;
  s2: rotate(-90 deg) -> done;
  recover: rotate(45 deg), translate(0.4 m) -> s1;
}
)"));
  const auto o = forced("drive");
  FakePorts whole_ports(p.program);
  whole_ports.bumps = {false, true, false, false, true};
  const RunLog whole = run_all(p.plans, whole_ports, o);
  ASSERT_EQ(whole.finish, Finish::PlanDone) << dump(whole);
  // leg(2 m) bumps: the back-off, recover (leg's rotation and the rest of
  // start are dropped); s1's first 0.5 m bumps too: recover again; then
  // s1 from a fresh clock: 2 s a translation, out after the third (6 s).
  EXPECT_EQ(actions(whole), (Strings{"translate(1.00 m)", "rotate(90.0 deg)", "translate(2.00 m)", "translate(-0.30 m)", "rotate(45.0 deg)",
                                     "translate(0.40 m)", "translate(0.50 m)", "translate(-0.30 m)", "rotate(45.0 deg)", "translate(0.40 m)",
                                     "translate(0.50 m)", "translate(0.50 m)", "translate(0.50 m)", "rotate(-90.0 deg)"}))
      << dump(whole);
  EXPECT_EQ(count_events(whole, {"plan drive: bump -> recover"}), 2) << dump(whole);
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program);
    ports.bumps = {false, true, false, false, true};
    const CutRun r = run_cut(p.plans, ports, o, cut);
    EXPECT_EQ(r.finish, Finish::PlanDone) << r.why << "\n" << r.saved;
    EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports)) << r.saved;
    EXPECT_EQ(r.done, whole.done);
  }
}


TEST(ResumePlans, EveryCutOfANestedPreemptionResumesToTheSameRun) {
  LOAD(p, load_text("preempt", kNestedPreemption));
  FakePorts whole_ports(p.program);
  script_nested(whole_ports);
  const RunLog whole = run_all(p.plans, whole_ports);
  ASSERT_EQ(whole.finish, Finish::NoGoal) << dump(whole);
  ASSERT_EQ(whole.reports.size(), 8u) << dump(whole);
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program);
    script_nested(ports);
    const CutRun r = run_cut(p.plans, ports, {}, cut);
    EXPECT_EQ(r.finish, Finish::NoGoal) << r.why << "\n" << r.saved;
    EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports)) << r.saved;
    EXPECT_EQ(r.done, whole.done);
  }
}

TEST(ResumePlans, ACutRightAfterABumpThatEndedACalledPlanResumesToTheSameRun) {
  // The bumped translation is inner's last cycle: inner is done when the
  // cycle ends. Whatever the handlers then do, a resumed run must do the same.
  LOAD(p, load_text("resume", import_symmbot() + R"(
plan inner {
  on bump -> back;
  start: rotate(1 deg), translate(1 m) -> done;
  back: rotate(2 deg) -> done;
}
plan outer {
  on bump -> recover;
  start: inner(), rotate(3 deg) -> done;
  recover: rotate(4 deg) -> done;
}
)"));
  const auto o = forced("outer");
  FakePorts whole_ports(p.program);
  whole_ports.bumps = {true};
  const RunLog whole = run_all(p.plans, whole_ports, o);
  ASSERT_EQ(whole.finish, Finish::PlanDone) << dump(whole);
  ASSERT_GE(whole.reports.size(), 3u) << dump(whole);
  EXPECT_EQ(whole.reports[2].action, "translate(-0.30 m)");
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program);
    ports.bumps = {true};
    const CutRun r = run_cut(p.plans, ports, o, cut);
    EXPECT_EQ(r.finish, Finish::PlanDone) << r.why << "\n" << r.saved;
    EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports)) << dump(whole) << r.saved;
  }
}


TEST(ResumePlans, EveryCutOfACallWithParametersOfEveryTypeResumesToTheSameRun) {
  LOAD(p, load_text("resume", R"(
belief open : FACT = 0 uncertainty inf;
belief closed : FACT = 0 uncertainty 0;
plan step(d: length = 1 m, a: angle = 10 deg, n: number = 2, careful: bool = true, b: belief = open) {
  start: translate(d * n), rotate(a) -> s1;
  s1: if careful and uncertain(b) rotate(a / n), translate(-d) -> done else rotate(-a) -> done timeout 0.1 s -> done;
}
plan walk {
  start: step(), step(0.5 m, 30 deg, 3, false, closed) -> s1;
  s1: step(2 m, 5 deg, 1, true, closed), step(25 cm, 90 deg, 4, true, open) -> done;
}
)"));
  const auto o = forced("walk");
  FakePorts whole_ports(p.program);
  const RunLog whole = run_all(p.plans, whole_ports, o);
  ASSERT_EQ(whole.finish, Finish::PlanDone) << dump(whole);
  // s1's 0.1 s timeout: rotate(5 deg) takes 0.109 s, so the translation after it is dropped.
  EXPECT_EQ(actions(whole), (Strings{"translate(2.00 m)", "rotate(10.0 deg)", "rotate(5.0 deg)",   // step(): the timeout drops translate(-1 m)
                                     "translate(1.50 m)", "rotate(30.0 deg)", "rotate(-30.0 deg)",  // careful false
                                     "translate(2.00 m)", "rotate(5.0 deg)", "rotate(-5.0 deg)",    // closed
                                     "translate(1.00 m)", "rotate(90.0 deg)", "rotate(22.5 deg)"}))  // 4 x 25 cm; translate(-0.25 m) dropped
      << dump(whole);
  // Twice; the second one is followed by no cycle (the run ends), so no report carries its line.
  EXPECT_EQ(count_events(whole, {"plan step: state s1 timed out after"}), 1) << dump(whole);
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program);
    const CutRun r = run_cut(p.plans, ports, o, cut);
    EXPECT_EQ(r.finish, Finish::PlanDone) << r.why << "\n" << r.saved;
    EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports)) << r.saved;
    EXPECT_EQ(ports.commands(), whole_ports.commands()) << r.saved;
    EXPECT_EQ(r.done, whole.done);
  }
}

}  // namespace
