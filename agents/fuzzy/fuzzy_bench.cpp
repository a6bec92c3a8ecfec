// Fuzzy inference cost: fuzzylite at resolution 100 (its default) and 10000, against the
// compiled evaluator (CompiledFis), on the same 1e5 seeded random inputs, for both shipped
// systems. Prints Google Benchmark's table, then a summary: ns per inference, the speed-up over
// fuzzylite@100 (goal >= 100x) and the max |compiled - fuzzylite@10000| over all 1e5 inputs
// (goal <= 1e-3), and one machine-readable "BENCH fuzzy ..." line per system.
//
// Usage: brids_fuzzy_bench [--fis_dir=<dir with reward.fis, expertise.fis>] [benchmark flags]
// The directory defaults to deploy/fuzzy (run from the repository root).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "agents/fuzzy/compiled_fis.hpp"
#include "agents/fuzzy/fuzzy_system.hpp"
#include "idl/core/random_stream.hpp"

namespace {

using brids::fuzzy::CompiledFis;
using brids::fuzzy::FuzzySystem;

constexpr std::size_t kInputs = 100000;
const std::array<const char*, 2> kFiles = {"reward.fis", "expertise.fis"};

struct Subject {
  std::string name;
  FuzzySystem fl100;
  FuzzySystem fl10000;
  CompiledFis compiled;
  std::vector<std::array<double, 3>> inputs;
};

std::vector<Subject>& Subjects() {
  static std::vector<Subject> subjects;
  return subjects;
}

// Uniform over each input's range, from a seeded stream: the same inputs every run.
std::vector<std::array<double, 3>> MakeInputs(const FuzzySystem& system, const std::string& name) {
  brids::RandomStream rng(1, "fuzzy_bench/" + name);
  std::vector<std::array<double, 3>> inputs(kInputs);
  for (auto& in : inputs) {
    for (std::size_t i = 0; i < 3; ++i)
      in[i] = rng.Uniform(system.input_min(i), system.input_max(i));
  }
  return inputs;
}

template <typename Evaluator>
void Run(benchmark::State& state, const Evaluator& evaluator, const Subject& subject) {
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(evaluator.Evaluate(subject.inputs[k]));
    if (++k == subject.inputs.size()) k = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// Records CPU ns per inference of every run by name (CPU time: the machines are shared).
class Recorder : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.iterations > 0) {
        std::string name = run.benchmark_name();
        if (const auto at = name.find("/min_time"); at != std::string::npos) name.erase(at);
        ns[name] = run.cpu_accumulated_time * 1e9 / static_cast<double>(run.iterations);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> ns;
};

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path dir = "deploy/fuzzy";
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--fis_dir=", 0) == 0) {
      dir = arg.substr(10);
    } else {
      args.push_back(argv[i]);
    }
  }
  int bench_argc = static_cast<int>(args.size());
  benchmark::Initialize(&bench_argc, args.data());

  try {
    for (const char* file : kFiles) {
      FuzzySystem fl100 = FuzzySystem::Load(dir / file);
      FuzzySystem fl10000 = fl100;
      fl10000.SetResolution(10000);
      CompiledFis compiled = CompiledFis::Compile(fl100);
      std::vector<std::array<double, 3>> inputs = MakeInputs(fl100, file);
      Subjects().push_back(
          {file, std::move(fl100), std::move(fl10000), std::move(compiled), std::move(inputs)});
    }
  } catch (const brids::fuzzy::FuzzyError& e) {
    std::fprintf(stderr, "brids_fuzzy_bench: %s (use --fis_dir=<dir>)\n", e.what());
    return 2;
  }
  for (const Subject& s : Subjects()) {
    benchmark::RegisterBenchmark(("fuzzylite@100/" + s.name).c_str(),
                                 [&s](benchmark::State& st) { Run(st, s.fl100, s); });
    benchmark::RegisterBenchmark(("fuzzylite@10000/" + s.name).c_str(), [&s](benchmark::State& st) {
      Run(st, s.fl10000, s);
    })->MinTime(0.5);
    benchmark::RegisterBenchmark(("compiled/" + s.name).c_str(),
                                 [&s](benchmark::State& st) { Run(st, s.compiled, s); });
  }
  Recorder recorder;
  benchmark::RunSpecifiedBenchmarks(&recorder);

  std::printf("\n%-14s %14s %16s %12s %10s %16s %16s\n", "system", "fl@100 ns", "fl@10000 ns",
              "compiled ns", "speed-up", "max|d| @10000", "max|d| @100");
  bool ok = true;
  for (const Subject& s : Subjects()) {
    double worst = 0.0;
    double worst100 = 0.0;
    for (const auto& in : s.inputs) {
      const double c = s.compiled.Evaluate(in);
      worst = std::max(worst, std::abs(c - s.fl10000.Evaluate(in)));
      worst100 = std::max(worst100, std::abs(c - s.fl100.Evaluate(in)));
    }
    const auto ns = [&](const std::string& what) {
      const auto it = recorder.ns.find(what + "/" + s.name);
      return it == recorder.ns.end() ? NAN : it->second;
    };
    const double speedup = ns("fuzzylite@100") / ns("compiled");
    std::printf("%-14s %14.1f %16.1f %12.1f %9.0fx %16.2e %16.2e\n", s.name.c_str(),
                ns("fuzzylite@100"), ns("fuzzylite@10000"), ns("compiled"), speedup, worst,
                worst100);
    // Machine-readable, for tests/bench/run_all.sh.
    std::printf(
        "BENCH fuzzy system=%s compiled_ns=%.1f fuzzylite100_ns=%.1f speedup=%.1f "
        "maxdiff10000=%.3e inputs=%zu\n",
        s.name.c_str(), ns("compiled"), ns("fuzzylite@100"), speedup, worst, s.inputs.size());
    ok = ok && worst <= 1e-3;
  }
  std::printf(
      "goal: speed-up >= 100x over fuzzylite@100; max|d| <= 1e-3 against fuzzylite@10000 "
      "over %zu inputs%s\n",
      kInputs, ok ? "" : "  ** ACCURACY GOAL MISSED **");
  benchmark::Shutdown();
  return 0;
}
