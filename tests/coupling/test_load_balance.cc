// The pool's load balancing as pure functions of the costs (coupling/load_balance.h).
#include <fe2dem/coupling/load_balance.h>

#include <gtest/gtest.h>

#include <algorithm>

using namespace fe2dem::coupling;

TEST(LoadBalance, LongestProcessingTimeFirstBalancesUnevenCosts)
{
  // 2 expensive points and 30 cheap ones over 2 ranks: the cost of each rank within 4/3 of the mean
  // (Graham's bound); a contiguous split would put both expensive points on rank 0.
  std::vector<double> cost(32, 1.0);
  cost[0] = cost[1] = 20.0;
  const auto owner  = balance_by_cost(cost, 2);
  double     load[2] = {0, 0};
  for (std::size_t k = 0; k < cost.size(); ++k)
    load[owner[k]] += cost[k];
  EXPECT_NE(owner[0], owner[1]);
  EXPECT_LE(std::max(load[0], load[1]) / (0.5 * (load[0] + load[1])), 1.0 + 1e-12);
  EXPECT_EQ(owner, balance_by_cost(cost, 2)); // deterministic
}

TEST(LoadBalance, RefiningAnAssignmentMovesFewPoints)
{
  // 10 equal points all on rank 0: 5 move. Then one extra costly point on rank 1: one point moves
  // back, where a fresh assignment would reshuffle.
  std::vector<double> cost(10, 1.0);
  auto                owner = refine_assignment(cost, std::vector<int>(10, 0), 2);
  EXPECT_EQ(std::count(owner.begin(), owner.end(), 1), 5);
  cost.push_back(2.0);
  owner.push_back(1);
  const auto next  = refine_assignment(cost, owner, 2);
  int        moved = 0;
  double     load[2] = {0, 0};
  for (std::size_t k = 0; k < cost.size(); ++k)
    moved += next[k] != owner[k], load[next[k]] += cost[k];
  EXPECT_EQ(moved, 1);
  EXPECT_DOUBLE_EQ(std::max(load[0], load[1]), 6.0);
}

TEST(LoadBalance, ASlowerRankGetsLessWork)
{
  // 9 equal points, rank 1 takes twice as long for each: 6 and 3 make both ranks finish together.
  const std::vector<double> cost(9, 1.0);
  const auto                owner = balance_by_cost(cost, 2, {1.0, 2.0});
  EXPECT_EQ(std::count(owner.begin(), owner.end(), 0), 6);
  EXPECT_EQ(std::count(owner.begin(), owner.end(), 1), 3);
}

TEST(LoadBalance, PredictedImbalanceIsTheSlowestRankOverTheMean)
{
  // costs 3, 1, 2 on ranks 0, 1, 0 with rank 1 twice as slow: times 5 and 2, mean 3.5 -> 5 / 3.5;
  // no cost at all predicts a balanced 1.
  EXPECT_DOUBLE_EQ(predicted_imbalance({3.0, 1.0, 2.0}, {0, 1, 0}, {1.0, 2.0}, 2), 5.0 / 3.5);
  EXPECT_DOUBLE_EQ(predicted_imbalance({0.0, 0.0}, {0, 1}, {1.0, 1.0}, 2), 1.0);
}
