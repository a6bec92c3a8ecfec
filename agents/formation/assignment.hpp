// Optimal assignment of robots to formation points (the Hungarian method).
//
// SolveAssignment finds, for a square cost matrix C (n x n), a permutation a with row i
// assigned to column a[i] that minimises sum_i C(i, a[i]). It is the shortest-augmenting-path
// form of the Hungarian method with row and column potentials (O(n^3)): rows are added one
// at a time; for each, a Dijkstra search over reduced costs C(i,j) - u(i) - v(j) >= 0 finds
// the cheapest way to re-route the rows already assigned, and the potentials are updated so
// the reduced costs stay non-negative and are zero on every assigned pair (which is what
// makes the result optimal: u, v are a feasible dual solution of equal cost).
//
// With Euclidean distances as costs (AssignRobots), the straight paths of an optimal
// assignment never cross (swapping two crossing paths would be shorter, by the triangle
// inequality), which is what keeps the separation rule's work small.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::formation {

// Row i -> column result[i]. Throws std::invalid_argument for a non-square matrix or a
// non-finite cost (naming the row and column).
std::vector<std::size_t> SolveAssignment(const Eigen::MatrixXd& cost);

// sum_i cost(i, assignment[i]).
double AssignmentCost(const Eigen::MatrixXd& cost, const std::vector<std::size_t>& assignment);

// Robot i -> point result[i], minimising the total straight-line distance. robots.size()
// must equal points.size() (else std::invalid_argument).
std::vector<std::size_t> AssignRobots(const std::vector<Vec2>& robots,
                                      const std::vector<Vec2>& points);

}  // namespace brids::formation
