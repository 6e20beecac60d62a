// Assigning material points to ranks by their measured cost: pure functions of the costs and the rank
// speeds, the same on every rank (the pool, point_pool.h, calls them after a commit).
#pragma once

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <numeric>
#include <set>
#include <utility>
#include <vector>

namespace fe2dem::coupling
{
  /// Longest-processing-time-first assignment of points with the given costs to n ranks (Graham 1969,
  /// SIAM J. Appl. Math. 17(2): within 4/3 of the optimal makespan), each point to the rank that
  /// would finish it first; `slowness[r]` (default 1) scales the time rank r takes for a cost (the
  /// uniform-machines variant, Gonzalez, Ibarra & Sahni 1977, SIAM J. Comput. 6(1)). Ties go to the
  /// lower index, so every rank computes the same owners from the same costs.
  inline std::vector<int> balance_by_cost(const std::vector<double> &cost, int n_ranks,
                                          std::vector<double> slowness = {})
  {
    slowness.resize(n_ranks, 1.0);
    std::vector<std::size_t> order(cost.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
    std::vector<double> load(n_ranks, 0.0);
    std::vector<int>    owner(cost.size(), 0);
    for (const std::size_t k : order)
      {
        int best = 0;
        for (int r = 1; r < n_ranks; ++r)
          if (load[r] + cost[k] * slowness[r] < load[best] + cost[k] * slowness[best])
            best = r;
        owner[k] = best;
        load[best] += cost[k] * slowness[best];
      }
    return owner;
  }

  /// Improves an assignment by moves from the slowest to the fastest rank, each the single move that
  /// most lowers the slower of the two, while one does: few points migrate when few must (the
  /// refinement phase of the load balancers of Hendrickson & Devine 2000, Comput. Methods Appl.
  /// Mech. Eng. 184). Deterministic: ties go to the lower index.
  inline std::vector<int> refine_assignment(const std::vector<double> &cost, std::vector<int> owner, int n_ranks,
                                            std::vector<double> slowness = {})
  {
    slowness.resize(n_ranks, 1.0);
    // Each rank's points ordered by cost: the best move is the point whose cost is nearest to the
    // one that equalises the two ranks, found by bisection (O(log n) a move).
    std::vector<std::set<std::pair<double, std::size_t>>> points(n_ranks);
    std::vector<double>                                   time(n_ranks, 0.0);
    for (std::size_t k = 0; k < cost.size(); ++k)
      {
        time[owner[k]] += cost[k] * slowness[owner[k]];
        if (cost[k] > 0)
          points[owner[k]].insert({cost[k], k});
      }
    for (std::size_t move = 0; move < cost.size(); ++move)
      {
        const int    slow  = static_cast<int>(std::max_element(time.begin(), time.end()) - time.begin());
        const int    fast  = static_cast<int>(std::min_element(time.begin(), time.end()) - time.begin());
        const double ideal = (time[slow] - time[fast]) / (slowness[slow] + slowness[fast]);
        auto makespan = [&](double c) { return std::max(time[slow] - c * slowness[slow], time[fast] + c * slowness[fast]); };
        const auto above = points[slow].lower_bound({ideal, 0});
        auto       best  = points[slow].end();
        if (above != points[slow].end())
          best = above;
        if (above != points[slow].begin() && (best == points[slow].end() || makespan(std::prev(above)->first) <= makespan(best->first)))
          best = std::prev(above);
        if (best == points[slow].end() || !(makespan(best->first) < time[slow] * (1 - 1e-12)))
          break;
        const auto [c, k] = *best;
        points[slow].erase(best);
        points[fast].insert({c, k});
        time[slow] -= c * slowness[slow];
        time[fast] += c * slowness[fast];
        owner[k] = fast;
      }
    return owner;
  }

  /// Slowest rank over the mean of the times `owner` gives the n ranks for points of the given costs.
  inline double predicted_imbalance(const std::vector<double> &cost, const std::vector<int> &owner,
                                    const std::vector<double> &slowness, int n_ranks)
  {
    std::vector<double> load(n_ranks, 0.0);
    for (std::size_t k = 0; k < cost.size(); ++k)
      load[owner[k]] += cost[k] * slowness[owner[k]];
    const double total = std::accumulate(load.begin(), load.end(), 0.0);
    return total > 0 ? *std::max_element(load.begin(), load.end()) * n_ranks / total : 1.0;
  }
} // namespace fe2dem::coupling
