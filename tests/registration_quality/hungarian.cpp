#include "hungarian.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

namespace swarm::test {

// Rows are added one at a time. For each new row, Dijkstra-like growth over the columns on
// reduced costs cost - u_row - v_col (kept >= 0) finds the cheapest augmenting path from the
// row to a free column; the potentials are raised by the path lengths so that the matched
// edges keep reduced cost 0, and the matching is flipped along the path.
std::vector<int> hungarian(const std::vector<double>& cost, int n) {
  const double inf = std::numeric_limits<double>::infinity();
  // Column index n is a virtual column holding the row being inserted.
  std::vector<double> u(static_cast<size_t>(n) + 1, 0.0), v(static_cast<size_t>(n) + 1, 0.0);
  std::vector<int> row_of_col(static_cast<size_t>(n) + 1, -1);
  std::vector<int> prev_col(static_cast<size_t>(n) + 1, n);
  for (int row = 0; row < n; ++row) {
    row_of_col[static_cast<size_t>(n)] = row;
    int col = n;
    std::vector<double> dist(static_cast<size_t>(n) + 1, inf);
    std::vector<char> done(static_cast<size_t>(n) + 1, 0);
    while (row_of_col[static_cast<size_t>(col)] != -1) {
      done[static_cast<size_t>(col)] = 1;
      const int r = row_of_col[static_cast<size_t>(col)];
      double delta = inf;
      int next = -1;
      for (int j = 0; j < n; ++j) {
        if (done[static_cast<size_t>(j)]) continue;
        const double reduced =
            cost[static_cast<size_t>(r) * static_cast<size_t>(n) + static_cast<size_t>(j)] -
            u[static_cast<size_t>(r)] - v[static_cast<size_t>(j)];
        if (reduced < dist[static_cast<size_t>(j)]) {
          dist[static_cast<size_t>(j)] = reduced;
          prev_col[static_cast<size_t>(j)] = col;
        }
        if (dist[static_cast<size_t>(j)] < delta) {
          delta = dist[static_cast<size_t>(j)];
          next = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (done[static_cast<size_t>(j)]) {
          u[static_cast<size_t>(row_of_col[static_cast<size_t>(j)])] += delta;
          v[static_cast<size_t>(j)] -= delta;
        } else {
          dist[static_cast<size_t>(j)] -= delta;
        }
      }
      col = next;
    }
    // Flip the matching along the path back to the virtual column.
    while (col != n) {
      const int before = prev_col[static_cast<size_t>(col)];
      row_of_col[static_cast<size_t>(col)] = row_of_col[static_cast<size_t>(before)];
      col = before;
    }
  }
  std::vector<int> col_of_row(static_cast<size_t>(n), -1);
  for (int j = 0; j < n; ++j)
    col_of_row[static_cast<size_t>(row_of_col[static_cast<size_t>(j)])] = j;
  return col_of_row;
}

std::vector<int> brute_force_assignment(const std::vector<double>& cost, int n) {
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::vector<int> best = perm;
  double best_cost = assignment_cost(cost, n, perm);
  while (std::next_permutation(perm.begin(), perm.end())) {
    const double c = assignment_cost(cost, n, perm);
    if (c < best_cost) {
      best_cost = c;
      best = perm;
    }
  }
  return best;
}

double assignment_cost(const std::vector<double>& cost, int n, const std::vector<int>& col_of_row) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += cost[static_cast<size_t>(i) * static_cast<size_t>(n) +
                static_cast<size_t>(col_of_row[static_cast<size_t>(i)])];
  }
  return sum;
}

}  // namespace swarm::test
