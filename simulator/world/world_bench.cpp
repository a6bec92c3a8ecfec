// Times Simulator::Step for 3 and 30 robots (REPEL model, robots circling the insect).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "simulator/world/world.hpp"

namespace {

void BM_Step(benchmark::State& bench) {
  const auto robots = static_cast<std::size_t>(bench.range(0));
  brids::config::World world;
  world.mutable_start()->set_robot_ring_max_mm(robots > 10 ? 700 : 350);
  brids::sim::Simulator sim(world, robots);
  sim.Reset(1);
  std::vector<brids::sim::RobotCommand> commands(robots);
  std::uint64_t episode = 1;
  for (auto _ : bench) {
    const auto& s = sim.state();
    for (std::size_t i = 0; i < robots; ++i) {
      // Step toward a point just behind the insect, rotated per robot.
      const double a = 0.4 * static_cast<double>(i) + 0.01 * s.iteration;
      commands[i].target = s.insect.position + 80.0 * brids::Vec2(std::cos(a), std::sin(a));
    }
    sim.Step(commands);
    if (s.iteration >= 500) {
      bench.PauseTiming();
      sim.Reset(++episode);
      bench.ResumeTiming();
    }
  }
  bench.SetItemsProcessed(bench.iterations());
}
BENCHMARK(BM_Step)->Arg(3)->Arg(30);

}  // namespace

BENCHMARK_MAIN();
