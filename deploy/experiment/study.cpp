#include "deploy/experiment/study.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <numbers>
#include <thread>

#include "agents/learning/learner.hpp"
#include "agents/learning/state_space.hpp"
#include "deploy/runner/episode_runner.hpp"
#include "idl/core/random_stream.hpp"
#include "simulator/world/world.hpp"

namespace brids::deploy {
namespace {

double WrapPi(double a) {
  while (a > std::numbers::pi) a -= 2.0 * std::numbers::pi;
  while (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

Vec2 Unit(double a) { return {std::cos(a), std::sin(a)}; }

// Runs 'work(i)' for i in [0, n) on 'jobs' threads; every i is independent and writes only its
// own slot. The first exception (lowest index) is rethrown after all threads have finished.
template <typename Work>
void ParallelFor(std::size_t n, unsigned jobs, const Work& work) {
  std::vector<std::exception_ptr> errors(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        work(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const unsigned threads = std::max(1u, std::min<unsigned>(jobs, static_cast<unsigned>(n)));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

config::LoadedConfig WithOverrides(const config::LoadedConfig& base, const Arm& arm) {
  config::LoadedConfig cfg = base;
  try {
    for (const auto& o : arm.overrides) config::ApplyOverride(cfg.config, o);
    config::CheckConfig(cfg.config, cfg.file.string(), config::Deployment::kInProcess);
    agents::CheckStepReachable(cfg);  // before any run, so the error names the arm
  } catch (const config::ConfigError& e) {
    throw config::ConfigError("arm '" + arm.name + "': " + e.what());
  }
  return cfg;
}

// Mean over seeds of per-iteration traces, summed in seed order (deterministic).
DistanceTrace MeanTrace(const std::vector<DistanceTrace>& traces) {
  if (traces.empty()) return {};
  DistanceTrace mean = traces.front();
  for (auto& ep : mean) std::fill(ep.begin(), ep.end(), 0.0);
  for (const auto& t : traces) {
    for (std::size_t e = 0; e < mean.size() && e < t.size(); ++e) {
      for (std::size_t k = 0; k < mean[e].size() && k < t[e].size(); ++k) mean[e][k] += t[e][k];
    }
  }
  for (auto& ep : mean) {
    for (double& v : ep) v /= static_cast<double>(traces.size());
  }
  return mean;
}

// The herder's target for robot 'i' of 'n' (Stroembom et al. 2014 "driving"): a point
// 'standoff' behind the insect on the goal line, robots spread on an arc; a robot on the wrong
// side orbits the insect outside its reaction radius instead of pushing it the wrong way.
Vec2 HerderTarget(const sim::WorldState& w, std::size_t i, std::size_t n, const Vec2& goal,
                  const config::World& world) {
  const Vec2 insect = w.insect.position;
  const Vec2 robot = w.robots[i].position;
  const double contact = world.robot().body_radius_mm() + world.insect().body_radius_mm();
  const double reaction = world.insect().reaction_radius_mm();
  const double standoff = std::max(contact + 8.0, 0.5 * (contact + reaction));
  // Arc spacing: neighbouring robots' standoff points a body diameter (+ margin) apart.
  const double chord = 2.0 * world.robot().body_radius_mm() + 6.0;
  const double spacing = 2.0 * std::asin(std::min(1.0, chord / (2.0 * standoff)));
  const Vec2 away = insect - goal;
  const double behind = std::atan2(away.y(), away.x());
  const double offset = (static_cast<double>(i) - 0.5 * static_cast<double>(n - 1)) * spacing;
  const double desired = behind + offset;
  const Vec2 rel = robot - insect;
  const double current = std::atan2(rel.y(), rel.x());
  const double delta = WrapPi(desired - current);
  constexpr double kAligned = std::numbers::pi / 6.0;
  if (std::abs(delta) <= kAligned) return insect + standoff * Unit(desired);
  const double orbit = reaction + 30.0;
  const double turn = std::clamp(delta, -std::numbers::pi / 4.0, std::numbers::pi / 4.0);
  return insect + orbit * Unit(current + turn);
}

// Between the odor follow gap and the odor range: the beetle keeps walking at full speed.
double LeadDistance(const config::World& world) {
  return 0.5 * (world.insect().odor_follow_gap_mm() + world.insect().odor_range_mm());
}

// The leader's target for sprayer 'i' (ODOR model): a point ahead of the insect on its line to
// the goal, 'lead' from the insect (between the follow gap and the odor range, so the beetle
// keeps walking at full speed). A sprayer that is not ahead circles the insect toward the
// front; the beetle follows it all the while.
Vec2 LeaderTarget(const sim::WorldState& w, std::size_t i, const Vec2& goal,
                  const config::World& world) {
  const Vec2 insect = w.insect.position;
  const Vec2 rel = w.robots[i].position - insect;
  const double contact = world.robot().body_radius_mm() + world.insect().body_radius_mm();
  const double lead = std::max(contact + 8.0, LeadDistance(world));
  const Vec2 ahead = goal - insect;
  const double desired = std::atan2(ahead.y(), ahead.x());
  const double current = std::atan2(rel.y(), rel.x());
  const double delta = WrapPi(desired - current);
  if (std::abs(delta) <= std::numbers::pi / 6.0) return insect + lead * Unit(desired);
  const double turn = std::clamp(delta, -std::numbers::pi / 4.0, std::numbers::pi / 4.0);
  return insect + std::max(contact + 20.0, rel.norm()) * Unit(current + turn);
}

// A robot that is not leading keeps clear: while it is within 'clear' of the insect it moves
// sideways away from the insect's line to the goal (out of the beetle's and the leader's way),
// else it stays.
sim::RobotCommand KeepClear(const sim::WorldState& w, std::size_t i, const Vec2& goal,
                            double clear) {
  const Vec2 robot = w.robots[i].position;
  const Vec2 rel = robot - w.insect.position;
  const Vec2 line = goal - w.insect.position;
  if (rel.norm() >= clear || line.norm() == 0.0) return {robot, true, false};
  const Vec2 u = line.normalized();
  Vec2 side = rel - rel.dot(u) * u;
  if (side.norm() < 1e-9) side = Vec2(-u.y(), u.x());
  return {robot + clear * side.normalized(), false, false};
}

std::vector<EpisodeOutcome> BoundRun(const std::vector<EpisodeOutcome>& herder,
                                     const config::World& world, std::uint32_t iterations,
                                     DistanceTrace* trace) {
  std::vector<EpisodeOutcome> out;
  const double v = world.insect().speed_mm();
  const double radius = world.goal().arrival_radius_mm();
  for (const auto& h : herder) {
    EpisodeOutcome o;
    o.start_goal_distance_mm = h.start_goal_distance_mm;
    const std::uint32_t bound = StraightLineBound(h.start_goal_distance_mm, world);
    if (bound <= iterations) o.arrival = bound;
    std::vector<double> t(iterations);
    double sum = 0.0;
    for (std::uint32_t k = 0; k < iterations; ++k) {
      // Straight at full speed to the arrival circle, then resting there.
      t[k] = std::max(h.start_goal_distance_mm - v * (k + 1),
                      std::min(radius, h.start_goal_distance_mm));
      sum += t[k];
    }
    o.mean_goal_distance_mm = sum / iterations;
    if (trace) trace->push_back(std::move(t));
    out.push_back(o);
  }
  return out;
}

}  // namespace

std::vector<Arm> DefaultArms() {
  const std::vector<std::pair<std::string, std::vector<std::string>>> strategies = {
      {"none", {"sharing.strategy=none"}},
      {"equal", {"sharing.strategy=equal"}},
      {"score_weighted", {"sharing.strategy=score_weighted"}},
      {"wss_normal", {"sharing.strategy=wss", "sharing.wss_expertness=NORMAL"}},
      {"wss_certainty", {"sharing.strategy=wss", "sharing.wss_expertness=CERTAINTY"}},
      {"visit_weighted", {"sharing.strategy=visit_weighted"}},
  };
  std::vector<Arm> arms;
  for (const char* reward : {"FUZZY", "NORMAL"}) {
    for (const auto& [name, o] : strategies) {
      Arm a;
      a.name = name + (std::string(reward) == "FUZZY" ? "/fuzzy" : "/normal");
      a.overrides = o;
      a.overrides.push_back(std::string("learning.reward.kind=") + reward);
      arms.push_back(std::move(a));
    }
  }
  return arms;
}

Variant ParseVariant(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0) {
    throw config::ConfigError("--variant '" + text +
                              "': expected NAME:dotted.path=value[;dotted.path=value...]");
  }
  Variant v;
  v.name = text.substr(0, colon);
  std::string rest = text.substr(colon + 1);
  std::size_t start = 0;
  while (start <= rest.size()) {
    const auto end = rest.find(';', start);
    const std::string o = rest.substr(start, end == std::string::npos ? end : end - start);
    if (!o.empty()) v.overrides.push_back(o);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return v;
}

std::vector<Arm> CrossVariants(const std::vector<Arm>& arms, const std::vector<Variant>& variants) {
  if (variants.empty()) return arms;
  std::vector<Arm> out;
  for (const auto& v : variants) {
    for (const auto& a : arms) {
      Arm x = a;
      x.name += "+" + v.name;
      x.overrides.insert(x.overrides.end(), v.overrides.begin(), v.overrides.end());
      out.push_back(std::move(x));
    }
  }
  return out;
}

ReferencePolicy HandCodedReference(const config::World& world) {
  return world.insect().kind() == config::InsectModel::ODOR ? ReferencePolicy::kLeader
                                                            : ReferencePolicy::kHerder;
}

const char* ReferenceName(ReferencePolicy policy) {
  switch (policy) {
    case ReferencePolicy::kRandom:
      return "random";
    case ReferencePolicy::kHerder:
      return "herder";
    case ReferencePolicy::kLeader:
      return "leader";
  }
  return "?";
}

std::uint32_t StraightLineBound(double start_goal_distance_mm, const config::World& world) {
  const double gap = start_goal_distance_mm - world.goal().arrival_radius_mm();
  if (gap <= 0.0) return 0;
  const double v = world.insect().speed_mm();
  if (v <= 0.0) return std::numeric_limits<std::uint32_t>::max();
  return static_cast<std::uint32_t>(std::ceil(gap / v - 1e-9));
}

EpisodeOutcome RunReferenceEpisode(const config::LoadedConfig& cfg, ReferencePolicy policy,
                                   std::uint64_t episode_seed, std::vector<double>* trace) {
  const config::Config& c = cfg.config;
  const std::size_t n = c.episode().agents();
  const Vec2 goal(c.world().goal().x_mm(), c.world().goal().y_mm());
  sim::Simulator sim(c.world(), n);
  sim.Reset(episode_seed);
  const agents::ActionSet actions(c.learning().actions());
  std::vector<RandomStream> rng;
  for (std::size_t i = 0; i < n; ++i) {
    rng.emplace_back(episode_seed, "reference_random", static_cast<std::uint32_t>(i + 1));
  }
  std::vector<sim::RobotCommand> commands(n);
  const double clear = c.world().insect().odor_range_mm() > 0.0 ? LeadDistance(c.world()) : 0.0;
  EpisodeOutcome out;
  out.start_goal_distance_mm = sim.InsectGoalDistance();
  if (trace) trace->clear();
  double sum = 0.0;
  const std::uint32_t iterations = c.episode().iterations();
  std::uint32_t run = 0;
  for (std::uint32_t k = 0; k < iterations; ++k) {
    const sim::WorldState& w = sim.state();
    for (std::size_t i = 0; i < n; ++i) {
      switch (policy) {
        case ReferencePolicy::kRandom:
          commands[i] = {actions.Target(w.robots[i].position, rng[i].Index(8), 0.0), false, false};
          break;
        case ReferencePolicy::kHerder:
          commands[i] = {HerderTarget(w, i, n, goal, c.world()), false, false};
          break;
        case ReferencePolicy::kLeader:
          commands[i] = sim.CarriesSprayer(i)
                            ? sim::RobotCommand{LeaderTarget(w, i, goal, c.world()), false, false}
                            : KeepClear(w, i, goal, clear);
          break;
      }
    }
    sim.Step(commands);
    const double d = sim.InsectGoalDistance();
    sum += d;
    run = k + 1;
    if (trace) trace->push_back(d);
    if (!out.arrival && sim.InsectArrived()) out.arrival = k + 1;
    if (out.arrival && c.episode().end_on_arrival()) break;
  }
  out.mean_goal_distance_mm = run > 0 ? sum / run : out.start_goal_distance_mm;
  return out;
}

StudyResult RunStudy(const config::LoadedConfig& base, const std::vector<Arm>& arms,
                     const StudyOptions& options) {
  StudyResult result;
  result.episodes = base.config.episode().episodes();
  result.iterations = base.config.episode().iterations();
  const std::size_t seeds = options.seeds.size();

  std::vector<config::LoadedConfig> configs;
  for (const auto& a : arms) configs.push_back(WithOverrides(base, a));

  // Learned arms: one task per (arm, seed).
  const std::size_t tasks = arms.size() * seeds;
  std::vector<std::vector<EpisodeOutcome>> outcomes(tasks), greedy(tasks);
  std::vector<DistanceTrace> traces(tasks), greedy_traces(tasks);
  ParallelFor(tasks, options.jobs, [&](std::size_t t) {
    const std::size_t a = t / seeds;
    config::LoadedConfig cfg = configs[a];
    cfg.config.mutable_run()->set_seed(options.seeds[t % seeds]);
    InProcessRun run(cfg);
    DistanceTrace& trace = traces[t];
    trace.assign(result.episodes, {});
    DistanceTrace& gtrace = greedy_traces[t];
    if (cfg.config.learning().evaluation().greedy_after_episode()) {
      gtrace.assign(result.episodes, {});
    }
    const RunResult r = run.Run(
        [&](const FrameSample& f) { trace[f.episode - 1].push_back(f.goal_distance_mm); }, {},
        [&](const FrameSample& f) { gtrace[f.episode - 1].push_back(f.goal_distance_mm); });
    // The start layout of an episode is the simulator's Reset(episode seed).
    sim::Simulator start(cfg.config.world(), cfg.config.episode().agents());
    auto outcome = [&](const coordinator::EpisodeRecord& e) {
      EpisodeOutcome o;
      o.arrival = e.arrival_iteration;
      o.mean_goal_distance_mm = e.mean_goal_distance_mm;
      start.Reset(e.seed);
      o.start_goal_distance_mm = start.InsectGoalDistance();
      o.shared = e.shared;
      for (const auto& g : e.agents) {
        o.agents.push_back({g.agent_id, g.score, g.weight, g.stats.average_reward(),
                            g.stats.positive_fraction(), g.stats.abs_average_reward()});
      }
      return o;
    };
    for (const auto& e : r.episodes) outcomes[t].push_back(outcome(e));
    for (const auto& e : r.evaluations) greedy[t].push_back(outcome(e));
  });
  for (std::size_t a = 0; a < arms.size(); ++a) {
    for (const bool evaluation : {false, true}) {
      if (evaluation && !configs[a].config.learning().evaluation().greedy_after_episode()) {
        continue;
      }
      ArmRuns ar;
      ar.arm = arms[a];
      if (evaluation) ar.arm.name += kGreedySuffix;
      std::vector<DistanceTrace> arm_traces;
      for (std::size_t s = 0; s < seeds; ++s) {
        ar.runs.push_back(std::move((evaluation ? greedy : outcomes)[a * seeds + s]));
        arm_traces.push_back(std::move((evaluation ? greedy_traces : traces)[a * seeds + s]));
      }
      ar.mean_distance = MeanTrace(arm_traces);
      result.arms.push_back(std::move(ar));
    }
  }
  if (!options.with_references) return result;

  // References: one task per (policy, seed), every episode seed of that run seed.
  const ReferencePolicy policies[] = {ReferencePolicy::kRandom,
                                      HandCodedReference(base.config.world())};
  const std::size_t ref_tasks = 2 * seeds;
  std::vector<std::vector<EpisodeOutcome>> ref_out(ref_tasks);
  std::vector<DistanceTrace> ref_traces(ref_tasks);
  ParallelFor(ref_tasks, options.jobs, [&](std::size_t t) {
    const std::uint64_t seed = options.seeds[t % seeds];
    for (std::uint32_t e = 1; e <= result.episodes; ++e) {
      ref_traces[t].emplace_back();
      ref_out[t].push_back(RunReferenceEpisode(base, policies[t / seeds], EpisodeSeed(seed, e),
                                               &ref_traces[t].back()));
    }
  });
  ArmRuns bound;
  bound.arm = {"bound", {}, true};
  std::vector<DistanceTrace> bound_traces;
  for (std::size_t p = 0; p < 2; ++p) {
    ArmRuns ar;
    ar.arm = {ReferenceName(policies[p]), {}, true};
    std::vector<DistanceTrace> arm_traces;
    for (std::size_t s = 0; s < seeds; ++s) {
      if (p == 1) {
        bound_traces.emplace_back();
        bound.runs.push_back(BoundRun(ref_out[p * seeds + s], base.config.world(),
                                      result.iterations, &bound_traces.back()));
      }
      ar.runs.push_back(std::move(ref_out[p * seeds + s]));
      arm_traces.push_back(std::move(ref_traces[p * seeds + s]));
    }
    ar.mean_distance = MeanTrace(arm_traces);
    result.arms.push_back(std::move(ar));
  }
  bound.mean_distance = MeanTrace(bound_traces);
  result.arms.push_back(std::move(bound));
  return result;
}

double ArrivalOrCap(const EpisodeOutcome& o, std::uint32_t cap) {
  return o.arrival ? static_cast<double>(*o.arrival) : static_cast<double>(cap);
}

std::vector<EpisodeSummary> Summarize(const ArmRuns& arm, std::uint32_t cap) {
  std::vector<EpisodeSummary> out;
  const std::size_t episodes = arm.runs.empty() ? 0 : arm.runs.front().size();
  for (std::size_t e = 0; e < episodes; ++e) {
    std::vector<double> arrival, distance;
    std::size_t success = 0;
    for (const auto& run : arm.runs) {
      if (e >= run.size()) continue;
      arrival.push_back(ArrivalOrCap(run[e], cap));
      distance.push_back(run[e].mean_goal_distance_mm);
      if (run[e].arrival && *run[e].arrival <= cap) ++success;
    }
    EpisodeSummary s;
    s.arrival = MeanInterval(arrival);
    s.distance = MeanInterval(distance);
    s.success_rate = arrival.empty() ? 0.0 : static_cast<double>(success) / arrival.size();
    out.push_back(s);
  }
  return out;
}

PairedComparison Compare(const ArmRuns& a, const ArmRuns& b, std::uint32_t episode,
                         std::uint32_t cap) {
  if (a.runs.size() != b.runs.size()) {
    throw std::invalid_argument("Compare: arms '" + a.arm.name + "' and '" + b.arm.name +
                                "' have different seed counts");
  }
  std::vector<double> aa, ba, ad, bd;
  for (std::size_t s = 0; s < a.runs.size(); ++s) {
    if (episode == 0 || episode > a.runs[s].size() || episode > b.runs[s].size()) {
      throw std::invalid_argument("Compare: episode " + std::to_string(episode) + " out of range");
    }
    aa.push_back(ArrivalOrCap(a.runs[s][episode - 1], cap));
    ba.push_back(ArrivalOrCap(b.runs[s][episode - 1], cap));
    ad.push_back(a.runs[s][episode - 1].mean_goal_distance_mm);
    bd.push_back(b.runs[s][episode - 1].mean_goal_distance_mm);
  }
  PairedComparison c;
  c.a = a.arm.name;
  c.b = b.arm.name;
  c.episode = episode;
  c.arrival_diff = PairedDifference(aa, ba);
  c.arrival_test = WilcoxonSignedRank(aa, ba);
  c.distance_diff = PairedDifference(ad, bd);
  c.distance_test = WilcoxonSignedRank(ad, bd);
  return c;
}

std::vector<std::uint64_t> SeedRange(std::uint64_t first, std::uint64_t count) {
  std::vector<std::uint64_t> s;
  for (std::uint64_t i = 0; i < count; ++i) s.push_back(first + i);
  return s;
}

}  // namespace brids::deploy
