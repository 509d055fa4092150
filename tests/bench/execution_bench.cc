// Execution benchmarks (issue 6): how much faster than real time a planned
// climb runs in the true scene, against bare physics stepping of the same
// scene for the same simulated time (the baseline, measured in this run).
//   BM_ExecuteClimb/<scenario>  sim::ExecuteClimb of the scenario's plan on
//                               its true truss: servos, gravity feed-forward,
//                               contact/limit/tracking monitoring, captures
//   BM_ExecuteClimbClosedLoop/<scenario>  the same with every step re-planned
//                               from the measured joints (StepReplanner, as
//                               `climbsim run` does)
//   BM_Climb/<scenario>/look:0|1  scenarios::Climb on the true truss as
//                               `climbsim run` executes it (closed loop),
//                               look:1 with the hand camera's look before
//                               each grasp (render 3 frames, refit the
//                               target, re-plan the approach), look:0 the
//                               baseline without; counters execute_s (wall
//                               seconds of the execution) and, per step,
//                               look_s (rendering, refit and re-planning)
//                               and added_s (execute_s over look:0's / steps)
//   BM_BareStepping/<scenario>  mj_step only (World::Step), the robot held,
//                               for the simulated time of that climb
//   BM_CollisionUpdate/<scenario>/prefilter:1  World::UpdateCollisions
//                               (kinematics + contacts) at 1000 random joint
//                               configurations from the start grasp, the
//                               robot–truss check the planner makes;
//                               prefilter:0 turns the bounding-capsule
//                               test off (the baseline: MuJoCo alone)
// Counters: simulated seconds per iteration and real_time_factor
// (simulated / wall seconds); s_per_update and contacts per update.
//
//   build/tests/bench/execution_bench --benchmark_out=execution_bench.json
//     --benchmark_out_format=json

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "planner/motion.h"
#include "scenarios/climb.h"
#include "scenarios/scenario.h"
#include "sim/execution.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace climb {
namespace {

struct Climb {
  scenarios::Scenario sc;
  planner::PlanResult plan;
  std::vector<sim::ExecutionStep> steps;
};

// the scenario and its plan on the true truss, made once per process
const Climb& Planned(const std::string& name) {
  static std::map<std::string, Climb> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    planner::SeedOmpl(1);
    Climb c;
    c.sc = scenarios::LoadScenario(std::string(CLIMB_SOURCE_DIR) +
                                   "/scenarios/" + name + ".yaml");
    planner::PlannerOptions o;
    c.plan = planner::PlanClimb(c.sc.truss, c.sc.start, c.sc.goal.point,
                                c.sc.goal.tolerance, {}, o);
    c.steps = scenarios::ExecutionSteps(c.plan);
    it = cache.emplace(name, std::move(c)).first;
  }
  return it->second;
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

void ExecuteClimb(benchmark::State& state, const std::string& name,
                  bool closed_loop) {
  const Climb& c = Planned(name);
  double simulated = 0, wall = 0, replan = 0;
  bool success = true;
  for (auto _ : state) {
    state.PauseTiming();
    sim::World world(sim::BuildScene(c.sc.truss, c.sc.start));
    std::optional<scenarios::StepReplanner> replanner;
    sim::ExecutionOptions options;
    if (closed_loop) {
      replanner.emplace(c.sc.truss, c.sc.start, c.plan, models::ClimbotParams{},
                        planner::PlannerOptions{});
      options.before_step = [&](size_t k, const sim::World& w,
                                std::vector<sim::ExecutionStep>* steps) {
        return (*replanner)(k, w, steps);
      };
    }
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    const sim::ExecutionResult r =
        sim::ExecuteClimb(world, c.sc.truss, c.steps, c.sc.goal.point,
                          c.sc.goal.tolerance, {}, options);
    wall += Seconds(t0);
    simulated += r.simulated_seconds;
    replan += r.replan_seconds;
    success = success && r.success;
  }
  state.counters["simulated_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kAvgIterations);
  state.counters["real_time_factor"] = simulated / wall;
  state.counters["success"] = success ? 1 : 0;
  state.counters["steps"] = static_cast<double>(c.steps.size());
  // wall seconds per climb spent re-planning (closed loop only)
  state.counters["replan_s"] =
      benchmark::Counter(replan, benchmark::Counter::kAvgIterations);
}

void BM_ExecuteClimb(benchmark::State& state, const std::string& name) {
  ExecuteClimb(state, name, false);
}

void BM_ExecuteClimbClosedLoop(benchmark::State& state,
                               const std::string& name) {
  ExecuteClimb(state, name, true);
}

// execute_s of the last look:0 run per scenario, the baseline of added_s
std::map<std::string, double>& ClimbBaseline() {
  static std::map<std::string, double> baseline;
  return baseline;
}

void BM_Climb(benchmark::State& state, const std::string& name) {
  const Climb& c = Planned(name);
  const bool look = state.range(0) != 0;
  scenarios::ClimbOptions options;
  options.planner.motion.planning_time = 30;  // budgets, not the clock
  if (look) options.look.emplace().seed = 1;
  double execute = 0, look_seconds = 0, steps = 0;
  bool success = true;
  for (auto _ : state) {
    planner::SeedOmpl(1);
    const scenarios::ClimbResult r =
        scenarios::Climb(c.sc.truss, c.sc.truss, c.sc.start, c.sc.goal.point,
                         c.sc.goal.tolerance, {}, options);
    execute += r.execute_seconds;
    for (const scenarios::LookRecord& l : r.looks) look_seconds += l.seconds;
    steps += r.execution ? static_cast<double>(r.execution->steps.size()) : 0;
    success = success && r.outcome == "success";
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["execute_s"] = execute / n;
  state.counters["look_s"] = look_seconds / std::max(steps, 1.0);
  state.counters["success"] = success ? 1 : 0;
  if (!look) {
    ClimbBaseline()[name] = execute / n;
  } else if (ClimbBaseline().count(name)) {
    state.counters["added_s"] =
        (execute / n - ClimbBaseline()[name]) / std::max(steps / n, 1.0);
  }
}

void BM_BareStepping(benchmark::State& state, const std::string& name) {
  const Climb& c = Planned(name);
  // the simulated time of one execution of the climb
  double duration = 0;
  {
    sim::World world(sim::BuildScene(c.sc.truss, c.sc.start));
    duration = sim::ExecuteClimb(world, c.sc.truss, c.steps, c.sc.goal.point,
                                 c.sc.goal.tolerance)
                   .simulated_seconds;
  }
  double simulated = 0, wall = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::World world(sim::BuildScene(c.sc.truss, c.sc.start));
    const int n = static_cast<int>(duration / world.timestep());
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    world.Step(n);
    wall += Seconds(t0);
    simulated += n * world.timestep();
  }
  state.counters["simulated_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kAvgIterations);
  state.counters["real_time_factor"] = simulated / wall;
}

void BM_CollisionUpdate(benchmark::State& state, const std::string& name) {
  const scenarios::Scenario sc = scenarios::LoadScenario(
      std::string(CLIMB_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  sim::World world(sim::BuildScene(sc.truss, sc.start));
  world.SetCapsulePrefilter(state.range(0) != 0);
  const models::ClimbotParams p;
  std::mt19937 rng(1);
  std::vector<models::JointVector> qs(1000);
  for (auto& q : qs) {
    for (int j = 0; j < 5; ++j) {
      q[j] = std::uniform_real_distribution<double>(p.limits[j].lower,
                                                    p.limits[j].upper)(rng);
    }
  }
  double contacts = 0;
  for (auto _ : state) {
    for (const auto& q : qs) {
      world.SetJointPositions(q);
      world.UpdateCollisions();
      contacts += world.RobotTrussContacts().size();
    }
  }
  const double updates = static_cast<double>(state.iterations() * qs.size());
  state.counters["s_per_update"] = benchmark::Counter(
      updates, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["contacts"] = contacts / updates;
}

BENCHMARK_CAPTURE(BM_CollisionUpdate, exp1, std::string("exp1"))
    ->ArgName("prefilter")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CollisionUpdate, random, std::string("random"))
    ->ArgName("prefilter")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ExecuteClimb, exp1, std::string("exp1"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ExecuteClimbClosedLoop, exp1, std::string("exp1"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_BareStepping, exp1, std::string("exp1"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ExecuteClimb, ladder, std::string("ladder"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ExecuteClimbClosedLoop, ladder, std::string("ladder"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_BareStepping, ladder, std::string("ladder"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
// look:0 first: it is look:1's baseline
BENCHMARK_CAPTURE(BM_Climb, exp1, std::string("exp1"))
    ->ArgName("look")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Climb, ladder, std::string("ladder"))
    ->ArgName("look")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace climb

BENCHMARK_MAIN();
