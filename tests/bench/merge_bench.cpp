// brids_merge_bench: the episode merge (coordinator/merge.*) on its own, for 3, 10 and 30
// learners and Q-tables of 640 x 9 and 6400 x 9 (10x larger), every strategy, against a
// baseline in the same run: copying the N input tables once (the least memory traffic any merge
// needs). Not a test: tests/bench/run_all.sh runs it.
//
// Every case runs twice in this process: first with glibc's default malloc settings (what the
// coordinator node has today), then with freed memory kept in the heap (M_TRIM_THRESHOLD and
// M_MMAP_THRESHOLD raised, as brids_study does): a merge returns N fresh tables, and with the
// defaults their pages are returned to the kernel and faulted in again on every merge.
// Prints one line per case, medians over repeats of CPU time (the machines are shared):
//   BENCH merge malloc=default strategy=score_weighted agents=30 states=640 actions=9
//         merge_us=... copy_us=... ratio=...
#include <malloc.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "coordinator/merge.hpp"
#include "idl/core/random_stream.hpp"

namespace {

using namespace brids;

double CpuMicros() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e6 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_nsec);
}

// Median CPU microseconds of one call of 'work', over 'repeats' timings of 'inner' calls each.
template <typename Work>
double MedianMicros(int repeats, int inner, const Work& work) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const double start = CpuMicros();
    for (int i = 0; i < inner; ++i) work();
    t.push_back((CpuMicros() - start) / inner);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void RunAll(const char* malloc_mode) {
  config::Sharing sharing;
  sharing.set_wss_expertness(config::Sharing::NORMAL);
  for (const std::uint32_t states : {640u, 6400u}) {
    for (const std::uint32_t n : {3u, 10u, 30u}) {
      // Tables with random values and visits, and stats that give distinct expertness.
      RandomStream rng(7, "merge_bench", n);
      std::vector<agents::QTable> tables;
      std::vector<coordinator::Contribution> in;
      for (std::uint32_t i = 0; i < n; ++i) {
        agents::QTable q(states, 9);
        agents::QTable::Values v(states, 9);
        agents::QTable::Visits visits(states, 9);
        for (Eigen::Index k = 0; k < v.size(); ++k) {
          v.data()[k] = rng.Uniform(-1.0, 1.0);
          visits.data()[k] = rng.Index(5);
        }
        q.SetValues(v);
        q.SetVisits(visits);
        tables.push_back(std::move(q));
      }
      for (std::uint32_t i = 0; i < n; ++i) {
        agents::EpisodeStats stats;
        for (int k = 0; k < 50; ++k) stats.Add(rng.Uniform(-0.5, 1.0));
        in.push_back({i + 1, &tables[i], stats, rng.Uniform(0.1, 1.0)});
      }
      // Enough inner calls for ~1 ms per timing.
      const int inner = std::max(1, static_cast<int>(300000 / (states * n)));
      std::vector<agents::QTable::Values> copies(n);
      const double copy_us = MedianMicros(9, inner, [&] {
        for (std::uint32_t i = 0; i < n; ++i) copies[i] = tables[i].values();
      });
      for (const std::string& name : coordinator::KnownStrategies()) {
        const auto strategy = coordinator::MakeMergeStrategy(name, sharing);
        std::size_t sink = 0;
        const double merge_us = MedianMicros(9, inner, [&] { sink += strategy->Merge(in).size(); });
        std::printf(
            "BENCH merge malloc=%s strategy=%s agents=%u states=%u actions=9 merge_us=%.1f "
            "copy_us=%.1f ratio=%.2f%s\n",
            malloc_mode, name.c_str(), n, states, merge_us, copy_us, merge_us / copy_us,
            sink == 0 ? " ?" : "");
      }
    }
  }
}

}  // namespace

int main() {
  RunAll("default");
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  RunAll("kept");
  return 0;
}
