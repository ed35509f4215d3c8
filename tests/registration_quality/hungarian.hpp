#pragma once
// Host-side test oracle: the optimal assignment (Hungarian method, shortest augmenting paths
// with dual potentials, O(n^3), doubles) and brute force over all permutations for checking it.
#include <vector>

namespace swarm::test {

// cost is n x n, row-major (cost[i * n + j]: row i assigned to column j). Returns col_of_row,
// a permutation minimising the sum of cost[i][col_of_row[i]].
std::vector<int> hungarian(const std::vector<double>& cost, int n);

// The same by trying every permutation (n <= 9 or so).
std::vector<int> brute_force_assignment(const std::vector<double>& cost, int n);

double assignment_cost(const std::vector<double>& cost, int n, const std::vector<int>& col_of_row);

}  // namespace swarm::test
