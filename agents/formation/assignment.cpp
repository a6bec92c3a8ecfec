#include "agents/formation/assignment.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace brids::formation {

std::vector<std::size_t> SolveAssignment(const Eigen::MatrixXd& cost) {
  if (cost.rows() != cost.cols()) {
    throw std::invalid_argument("assignment needs a square cost matrix, got " +
                                std::to_string(cost.rows()) + " x " + std::to_string(cost.cols()));
  }
  const auto n = static_cast<std::size_t>(cost.rows());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!std::isfinite(cost(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)))) {
        throw std::invalid_argument("assignment cost (" + std::to_string(i) + ", " +
                                    std::to_string(j) + ") is not finite");
      }
    }
  }
  const auto c = [&](std::size_t row, std::size_t col) {
    return cost(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(col));
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);

  std::vector<double> row_potential(n, 0.0);
  std::vector<double> col_potential(n, 0.0);
  std::vector<std::size_t> row_of_col(n, kNone);  // the row assigned to each column

  // Scratch for the search of one new row.
  std::vector<double> dist(n);         // cheapest reduced cost of reaching each column
  std::vector<std::size_t> parent(n);  // the column whose row leads to it (kNone: the new row)
  std::vector<bool> done(n);           // columns whose distance is final
  for (std::size_t new_row = 0; new_row < n; ++new_row) {
    std::fill(dist.begin(), dist.end(), kInf);
    std::fill(parent.begin(), parent.end(), kNone);
    std::fill(done.begin(), done.end(), false);
    std::vector<std::size_t> finished;  // columns made final, in order
    std::size_t row = new_row;          // the row being expanded
    std::size_t via = kNone;            // the column that row came from
    double reached = 0;                 // distance of that column (0 for the new row)
    std::size_t free_col = kNone;
    while (free_col == kNone) {
      // Relax every column from 'row'.
      for (std::size_t j = 0; j < n; ++j) {
        if (done[j]) continue;
        const double d = reached + c(row, j) - row_potential[row] - col_potential[j];
        if (d < dist[j]) {
          dist[j] = d;
          parent[j] = via;
        }
      }
      // The nearest column not yet final.
      std::size_t next = kNone;
      for (std::size_t j = 0; j < n; ++j) {
        if (!done[j] && (next == kNone || dist[j] < dist[next])) next = j;
      }
      done[next] = true;
      finished.push_back(next);
      if (row_of_col[next] == kNone) {
        free_col = next;
      } else {
        row = row_of_col[next];
        via = next;
        reached = dist[next];
      }
    }
    // Potentials: keep reduced costs >= 0 and zero along the tree's assigned edges.
    const double total = dist[free_col];
    row_potential[new_row] += total;
    for (std::size_t j : finished) {
      if (j == free_col) continue;
      const double slack = total - dist[j];
      row_potential[row_of_col[j]] += slack;
      col_potential[j] -= slack;
    }
    // Augment: shift every row on the path one column along.
    for (std::size_t j = free_col; j != kNone;) {
      const std::size_t prev = parent[j];
      row_of_col[j] = prev == kNone ? new_row : row_of_col[prev];
      j = prev;
    }
  }
  std::vector<std::size_t> result(n);
  for (std::size_t j = 0; j < n; ++j) result[row_of_col[j]] = j;
  return result;
}

double AssignmentCost(const Eigen::MatrixXd& cost, const std::vector<std::size_t>& assignment) {
  double sum = 0;
  for (std::size_t i = 0; i < assignment.size(); ++i) {
    sum += cost(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(assignment[i]));
  }
  return sum;
}

std::vector<std::size_t> AssignRobots(const std::vector<Vec2>& robots,
                                      const std::vector<Vec2>& points) {
  if (robots.size() != points.size()) {
    throw std::invalid_argument("assignment of " + std::to_string(robots.size()) + " robots to " +
                                std::to_string(points.size()) + " points: the counts must match");
  }
  const auto n = static_cast<Eigen::Index>(robots.size());
  Eigen::MatrixXd cost(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      cost(i, j) =
          (robots[static_cast<std::size_t>(i)] - points[static_cast<std::size_t>(j)]).norm();
    }
  }
  return SolveAssignment(cost);
}

}  // namespace brids::formation
