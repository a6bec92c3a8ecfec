// Formation library: letter shapes, optimal assignment against brute force, and the separation
// rule in a kinematic simulation of e-pucks (simulator/kinematics: GoToPoint + IntegrateWheels).
#include "agents/formation/formation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

#include "agents/formation/assignment.hpp"
#include "agents/formation/letters.hpp"
#include "agents/formation/separation.hpp"
#include "idl/core/random_stream.hpp"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::formation {
namespace {

constexpr double kArenaW = 2200;
constexpr double kArenaH = 1800;
constexpr double kBodyRadius = 35;

const std::vector<Letter> kAll{Letter::kG, Letter::kI, Letter::kS, Letter::kT};

// ---------------------------------------------------------------- letters

TEST(Letters, ParseAndName) {
  EXPECT_EQ(ParseLetter('g'), Letter::kG);
  EXPECT_EQ(ParseLetter('T'), Letter::kT);
  EXPECT_EQ(ParseLetter('x'), std::nullopt);
  EXPECT_EQ(ParseLetters("GIST"), kAll);
  for (Letter l : kAll) EXPECT_EQ(ParseLetter(LetterChar(l)), l);
  try {
    ParseLetters("GIXT");
    FAIL() << "accepted X";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'X'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseLetters(""), std::invalid_argument);
}

TEST(Letters, RightCountInsideTheArenaAndSpacedForTenRobots) {
  const LetterBox box = BoxInArena(kArenaW, kArenaH, 2.0 / 3.0, 2 * kBodyRadius);
  EXPECT_NEAR(box.height_mm, 1200, 1e-9);
  for (Letter l : kAll) {
    for (std::size_t n : {1u, 2u, 5u, 10u, 17u, 30u}) {
      const auto pts = LetterPoints(l, n, box);
      ASSERT_EQ(pts.size(), n) << LetterChar(l);
      for (const Vec2& p : pts) {
        EXPECT_GE(p.x(), kBodyRadius) << LetterChar(l) << " n=" << n;
        EXPECT_LE(p.x(), kArenaW - kBodyRadius) << LetterChar(l) << " n=" << n;
        EXPECT_GE(p.y(), kBodyRadius) << LetterChar(l) << " n=" << n;
        EXPECT_LE(p.y(), kArenaH - kBodyRadius) << LetterChar(l) << " n=" << n;
        // Inside the letter's own box.
        EXPECT_LE(std::abs(p.x() - box.center.x()), kLetterAspect * box.height_mm / 2 + 1e-9);
        EXPECT_LE(std::abs(p.y() - box.center.y()), box.height_mm / 2 + 1e-9);
      }
    }
    // Ten robots: every two points far more apart than the separation rule needs.
    const SeparationParams sep;
    const double gap = MinPairwiseDistance(LetterPoints(l, 10, box));
    EXPECT_GE(gap, sep.clearance_mm + sep.margin_mm + 2 * sep.lookahead_mm) << LetterChar(l);
  }
  EXPECT_THROW(LetterPoints(Letter::kG, 0, box), std::invalid_argument);
  EXPECT_THROW(BoxInArena(100, 100, 0.5, 60), std::invalid_argument);
}

TEST(Letters, ShapesDiffer) {
  // A wrong stroke table (two letters the same) would pass the counts above.
  const LetterBox box;
  for (std::size_t a = 0; a < kAll.size(); ++a) {
    for (std::size_t b = a + 1; b < kAll.size(); ++b) {
      const auto pa = LetterPoints(kAll[a], 10, box);
      const auto pb = LetterPoints(kAll[b], 10, box);
      const double cost = AssignmentCost(
          [&] {
            Eigen::MatrixXd c(10, 10);
            for (int i = 0; i < 10; ++i)
              for (int j = 0; j < 10; ++j) c(i, j) = (pa[i] - pb[j]).norm();
            return c;
          }(),
          AssignRobots(pa, pb));
      EXPECT_GT(cost / 10, 50) << LetterChar(kAll[a]) << " vs " << LetterChar(kAll[b]);
    }
  }
  // I and T are symmetric about their vertical axis; the stem of both is at the centre.
  const auto t = LetterPoints(Letter::kT, 10, box);
  EXPECT_EQ(std::count_if(t.begin(), t.end(),
                          [&](const Vec2& p) { return std::abs(p.x() - box.center.x()) < 1e-6; }),
            5);
}

// ---------------------------------------------------------------- assignment

double BruteForce(const Eigen::MatrixXd& c) {
  std::vector<std::size_t> perm(static_cast<std::size_t>(c.rows()));
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    best = std::min(best, AssignmentCost(c, perm));
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Assignment, OptimalAgainstBruteForce) {
  RandomStream rng(7, "assignment-test");
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(rng.Index(7));  // 1..7
    Eigen::MatrixXd c(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        // Integer costs with many ties, real costs, and negative costs.
        c(i, j) = trial % 3 == 0   ? static_cast<double>(rng.Index(4))
                  : trial % 3 == 1 ? rng.Uniform(0, 1000)
                                   : rng.Uniform(-50, 50);
      }
    }
    const auto a = SolveAssignment(c);
    ASSERT_EQ(a.size(), static_cast<std::size_t>(n));
    std::vector<std::size_t> sorted = a;
    std::sort(sorted.begin(), sorted.end());
    for (int k = 0; k < n; ++k)
      ASSERT_EQ(sorted[static_cast<std::size_t>(k)], k) << "not a permutation";
    EXPECT_NEAR(AssignmentCost(c, a), BruteForce(c), 1e-9) << "trial " << trial << "\n" << c;
  }
}

TEST(Assignment, RobotsToPointsAndBadInput) {
  // Robots already on the points, shuffled: the assignment puts each on its own point.
  const auto pts = LetterPoints(Letter::kS, 10, LetterBox{});
  std::vector<Vec2> robots(pts.rbegin(), pts.rend());
  const auto a = AssignRobots(robots, pts);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(a[i], 9 - i);
  EXPECT_THROW(AssignRobots(robots, std::vector<Vec2>(3)), std::invalid_argument);
  EXPECT_THROW(SolveAssignment(Eigen::MatrixXd(2, 3)), std::invalid_argument);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(2, 2);
  nan(1, 0) = std::nan("");
  EXPECT_THROW(SolveAssignment(nan), std::invalid_argument);
  EXPECT_TRUE(SolveAssignment(Eigen::MatrixXd(0, 0)).empty());
}

TEST(Assignment, LeastDistancePathsDoNotCross) {
  RandomStream rng(11, "crossing-test");
  const auto cross = [](Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
    const auto side = [](Vec2 p, Vec2 q, Vec2 r) {
      const Vec2 u = q - p, v = r - p;
      return u.x() * v.y() - u.y() * v.x();
    };
    return side(a, b, c) * side(a, b, d) < 0 && side(c, d, a) * side(c, d, b) < 0;
  };
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Vec2> robots(10);
    for (auto& r : robots) r = Vec2(rng.Uniform(0, kArenaW), rng.Uniform(0, kArenaH));
    const auto pts = LetterPoints(kAll[trial % 4], 10, LetterBox{});
    const auto a = AssignRobots(robots, pts);
    for (std::size_t i = 0; i < 10; ++i)
      for (std::size_t j = i + 1; j < 10; ++j)
        EXPECT_FALSE(cross(robots[i], pts[a[i]], robots[j], pts[a[j]])) << trial;
  }
}

// ---------------------------------------------------------------- separation

// E-pucks driven by GoToPoint + IntegrateWheels toward their commanded targets; commands are
// recomputed every 'period_s' from positions 'latency' periods old (0 = fresh).
struct KinematicWorld {
  explicit KinematicWorld(std::vector<Pose2> start, int late = 0)
      : robots(std::move(start)), latency(late) {}
  std::vector<Pose2> robots;
  int latency;
  sim::DiffDriveParams drive;
  double period_s = 0.1;
  int substeps = 10;
  double min_distance = std::numeric_limits<double>::infinity();
  std::deque<std::vector<Vec2>> history;

  std::vector<Vec2> Positions() const {
    std::vector<Vec2> p;
    for (const auto& r : robots) p.push_back(r.position);
    return p;
  }
  // The positions the controller sees this period.
  std::vector<Vec2> Observed() {
    history.push_back(Positions());
    while (history.size() > static_cast<std::size_t>(latency) + 1) history.pop_front();
    return history.front();
  }
  void Drive(const std::vector<Vec2>& targets) {
    for (int s = 0; s < substeps; ++s) {
      for (std::size_t i = 0; i < robots.size(); ++i) {
        robots[i] = sim::IntegrateWheels(robots[i], sim::GoToPoint(robots[i], targets[i], drive),
                                         period_s / substeps, drive);
      }
      for (std::size_t i = 0; i < robots.size(); ++i)
        for (std::size_t j = i + 1; j < robots.size(); ++j)
          min_distance = std::min(min_distance, (robots[i].position - robots[j].position).norm());
    }
  }
};

// 'n' seeded start poses in the arena, every two at least 'gap' apart.
std::vector<Pose2> Start(std::uint64_t seed, std::size_t n, double gap) {
  RandomStream rng(seed, "formation-start");
  std::vector<Pose2> out;
  while (out.size() < n) {
    Pose2 p{Vec2(rng.Uniform(100, kArenaW - 100), rng.Uniform(100, kArenaH - 100)),
            rng.Uniform(0, kTwoPi)};
    if (std::all_of(out.begin(), out.end(),
                    [&](const Pose2& q) { return (q.position - p.position).norm() >= gap; }))
      out.push_back(p);
  }
  return out;
}

TEST(Separation, HeadOnSwapPassesWithClearanceAndWithoutTheRuleCollides) {
  const SeparationParams sep;
  const std::vector<Vec2> goals{{1500, 900}, {700, 900}};
  for (bool rule : {true, false}) {
    KinematicWorld w({{Vec2(700, 900), 0}, {Vec2(1500, 900), std::numbers::pi}});
    for (int k = 0; k < 400; ++k) {
      const auto seen = w.Observed();
      w.Drive(rule ? SeparatedTargets(seen, goals, {}, sep) : goals);
    }
    if (rule) {
      EXPECT_GE(w.min_distance, sep.clearance_mm);
      EXPECT_LT((w.robots[0].position - goals[0]).norm(), 5);
      EXPECT_LT((w.robots[1].position - goals[1]).norm(), 5);
    } else {
      EXPECT_LT(w.min_distance, sep.clearance_mm);  // the check above can fail
    }
  }
}

TEST(Separation, TargetsWithinReachAndBadInput) {
  const SeparationParams sep;
  const std::vector<Vec2> robots{{0, 0}, {1000, 0}};
  const std::vector<Vec2> goals{{500, 0}, {1000, 0.5}};
  const auto t = SeparatedTargets(robots, goals, {}, sep);
  EXPECT_NEAR((t[0] - robots[0]).norm(), sep.lookahead_mm, 1e-9);
  EXPECT_EQ(t[1], robots[1]);  // arrived: holds
  // A robot right next to the beetle does not advance toward it.
  const std::vector<Vec2> beetle{{40, 0}};
  const auto b = SeparatedTargets(robots, goals, beetle, sep);
  EXPECT_LE(b[0].x(), 1e-9);
  EXPECT_THROW(SeparatedTargets(robots, std::vector<Vec2>(1), {}, sep), std::invalid_argument);
  SeparationParams bad;
  bad.clearance_mm = -1;
  EXPECT_THROW(CheckSeparationParams(bad), std::invalid_argument);
  bad = {};
  bad.lookahead_mm = std::nan("");
  EXPECT_THROW(CheckSeparationParams(bad), std::invalid_argument);
}

// The whole demo on kinematic e-pucks: 10 robots form G, I, S, T (no timeout), and no two
// come closer than the clearance at any substep; with commands one period late too.
TEST(Formation, TenRobotsFormEveryLetterKeepingClearance) {
  for (int latency : {0, 1}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      FormationParams params;
      params.cycles = 1;
      params.box = BoxInArena(kArenaW, kArenaH, 2.0 / 3.0, 2 * kBodyRadius);
      FormationController ctl(params, 10);
      KinematicWorld w(Start(seed, 10, params.separation.clearance_mm + 1), latency);
      std::vector<Letter> formed;
      int timeouts = 0;
      bool finished = false;
      double now = 0;
      for (int k = 0; k < 20000 && !finished; ++k, now += w.period_s) {
        const auto seen = w.Observed();
        const Output out = ctl.Update(seen, {}, now);
        for (const Event& e : out.events) {
          if (e.kind == EventKind::kLetterFormed) {
            formed.push_back(e.letter);
            // Every point of the letter has its robot within the tolerance.
            for (std::size_t i = 0; i < 10; ++i)
              EXPECT_LE((seen[i] - ctl.goals()[i]).norm(), params.tolerance_mm);
          }
          timeouts += e.kind == EventKind::kLetterTimedOut ? 1 : 0;
        }
        finished = out.finished;
        w.Drive(out.targets);
      }
      EXPECT_TRUE(finished) << "seed " << seed << " latency " << latency;
      EXPECT_EQ(formed, kAll) << "seed " << seed << " latency " << latency;
      EXPECT_EQ(timeouts, 0) << "seed " << seed << " latency " << latency;
      EXPECT_GE(w.min_distance, params.separation.clearance_mm)
          << "seed " << seed << " latency " << latency;
      std::printf("seed %llu latency %d: formed in %.1f s, min distance %.1f mm\n",
                  static_cast<unsigned long long>(seed), latency, now, w.min_distance);
    }
  }
}

TEST(Formation, TimeoutMovesOnAndBadInput) {
  FormationParams params;
  params.letters = {Letter::kI, Letter::kT};
  params.timeout_s = 1;
  params.cycles = 1;
  FormationController ctl(params, 3);
  const std::vector<Vec2> stuck{{100, 100}, {300, 100}, {500, 100}};  // never move
  std::vector<EventKind> kinds;
  bool finished = false;
  for (int k = 0; k < 100 && !finished; ++k) {
    const auto out = ctl.Update(stuck, {}, 0.1 * k);
    for (const auto& e : out.events) kinds.push_back(e.kind);
    finished = out.finished;
  }
  EXPECT_TRUE(finished);
  EXPECT_EQ(kinds, (std::vector<EventKind>{EventKind::kLetterStarted, EventKind::kLetterTimedOut,
                                           EventKind::kLetterStarted, EventKind::kLetterTimedOut,
                                           EventKind::kFinished}));
  EXPECT_THROW(ctl.Update(std::vector<Vec2>(2), {}, 0), std::invalid_argument);
  const std::vector<Vec2> nan{{0, 0}, {std::nan(""), 0}, {1, 1}};
  EXPECT_THROW(ctl.Update(nan, {}, 0), std::invalid_argument);
  FormationParams bad;
  bad.letters.clear();
  EXPECT_THROW(FormationController(bad, 3), std::invalid_argument);
  EXPECT_THROW(FormationController(FormationParams{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace brids::formation
