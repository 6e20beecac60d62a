// The pool of material points over MPI (run at 1 and 2 ranks by ctest): routing to owners that do
// not depend on the partition, commit/rollback, diagnostics, statistics, and the finite-difference
// tangent against the exact algorithmic tangent of von Mises plasticity at the expected order in h.
#include "../micro/test_helpers.h"

#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/coupling/dem_rve_material.h>
#include <fe2dem/coupling/point_pool.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

using namespace fe2dem::coupling;

namespace
{
  int rank() { int r; MPI_Comm_rank(MPI_COMM_WORLD, &r); return r; }
  int n_ranks() { int n; MPI_Comm_size(MPI_COMM_WORLD, &n); return n; }

  const VonMisesParameters steel{200e9, 0.3, 250e6, 2e9};

  template <int dim>
  Tensor2<dim> plastic_strain(double scale)
  {
    Tensor2<dim> e{};
    e[index2<dim>(0, 0)] = 4e-3 * scale;
    e[index2<dim>(1, 1)] = -1.5e-3 * scale;
    e[index2<dim>(0, 1)] = e[index2<dim>(1, 0)] = 1e-3 * scale;
    if constexpr (dim == 3)
      e[index2<dim>(2, 2)] = -5e-4 * scale, e[index2<dim>(1, 2)] = e[index2<dim>(2, 1)] = 7e-4 * scale;
    return e;
  }

  /// Points of this rank: ids interleaved over the ranks, so that owners (contiguous ranges of the
  /// sorted ids) differ from the registering ranks.
  std::vector<MaterialPointId> local_ids(int n_per_rank)
  {
    std::vector<MaterialPointId> ids;
    for (int k = 0; k < n_per_rank; ++k)
      ids.push_back(MaterialPointId{static_cast<std::uint64_t>(k * n_ranks() + rank()), static_cast<std::uint32_t>(k % 4)});
    return ids;
  }

  /// Over all ranks, the lowest and highest value of each of two groups: {{low 0, high 0}, {low 1, high 1}}.
  std::array<std::array<double, 2>, 2> global_ranges(const std::vector<std::pair<int, double>> &grouped_values)
  {
    std::array<std::array<double, 2>, 2> local{{{1e300, -1e300}, {1e300, -1e300}}}, global{};
    for (const auto &[group, value] : grouped_values)
      local[group][0] = std::min(local[group][0], value), local[group][1] = std::max(local[group][1], value);
    for (int group : {0, 1})
      {
        MPI_Allreduce(&local[group][0], &global[group][0], 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
        MPI_Allreduce(&local[group][1], &global[group][1], 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      }
    return global;
  }

  template <int dim>
  PointPool<dim, VonMisesPoint<dim>> von_mises_pool(const VonMisesModel<dim> &material, const PoolParameters &p)
  {
    return PointPool<dim, VonMisesPoint<dim>>(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<dim>(material); },
                                              p, "von mises (pool)");
  }

  template <int dim>
  std::vector<MaterialRequest<dim>> plastic_requests(const std::vector<MaterialPointId> &ids, double scale)
  {
    std::vector<MaterialRequest<dim>> requests;
    for (const auto &id : ids)
      requests.push_back({id, plastic_strain<dim>(scale)});
    return requests;
  }

  /// One of the figures of step_statistics().
  double statistic(const std::vector<std::pair<std::string, double>> &stats, const std::string &name)
  {
    for (const auto &[n, v] : stats)
      if (n == name)
        return v;
    ADD_FAILURE() << "no statistic " << name;
    return -1.0;
  }

  PointPool<2, VonMisesPoint<2>> von_mises_pool(const VonMisesModel<2> &material)
  {
    return PointPool<2, VonMisesPoint<2>>(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<2>(material); },
                                          PoolParameters{}, "von mises (pool)");
  }

  /// Every point to the rank "opposite" the first owners' (all move when there are 2 ranks).
  std::vector<int> opposite_owners(std::size_t n_points)
  {
    std::vector<int> next(n_points);
    for (std::size_t k = 0; k < n_points; ++k)
      next[k] = static_cast<int>((k * n_ranks() / n_points + 1) % n_ranks());
    return next;
  }

  template <int dim>
  double tangent_error(FiniteDifference scheme, double h)
  {
    VonMisesModel<dim> material(steel);
    PoolParameters        p;
    p.scheme     = scheme;
    p.probe_size = h;
    PointPool<dim, VonMisesPoint<dim>> pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<dim>(material); },
                                            p, "von mises (pool)");
    const auto ids = local_ids(3);
    pool.setup(ids);
    std::vector<MaterialRequest<dim>> requests;
    for (const auto &id : ids)
      requests.push_back({id, plastic_strain<dim>(1.0 + 0.1 * id.cell)});
    std::vector<MaterialResponse<dim>> responses;
    pool.evaluate(requests, true, responses);
    double worst = 0;
    for (std::size_t k = 0; k < ids.size(); ++k)
      {
        const Tensor4<dim> exact = VonMisesPoint<dim>(material).algorithmic_tangent(requests[k].strain);
        worst                    = std::max(worst, relative_difference<dim>(responses[k].tangent, exact));
      }
    double global;
    MPI_Allreduce(&worst, &global, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return global;
  }

  /// A pool's step statistics by name (the call resets them).
  template <class Pool>
  std::map<std::string, double> statistics(Pool &pool)
  {
    std::map<std::string, double> s;
    for (const auto &[name, value] : pool.step_statistics())
      s[name] = value;
    return s;
  }
} // namespace

TEST(PointPool, FiniteDifferenceTangentConvergesAtTheExpectedOrder)
{
  // Forward differences: error O(h); central: O(h^2) (Taylor expansion of the smooth plastic branch).
  for (int d = 2; d <= 3; ++d)
    {
      const double f1 = d == 2 ? tangent_error<2>(FiniteDifference::forward, 1e-5) : tangent_error<3>(FiniteDifference::forward, 1e-5);
      const double f2 = d == 2 ? tangent_error<2>(FiniteDifference::forward, 1e-6) : tangent_error<3>(FiniteDifference::forward, 1e-6);
      const double c1 = d == 2 ? tangent_error<2>(FiniteDifference::central, 1e-5) : tangent_error<3>(FiniteDifference::central, 1e-5);
      const double c2 = d == 2 ? tangent_error<2>(FiniteDifference::central, 1e-6) : tangent_error<3>(FiniteDifference::central, 1e-6);
      EXPECT_NEAR(std::log10(f1 / f2), 1.0, 0.15) << d << "D forward " << f1 << " " << f2;
      EXPECT_NEAR(std::log10(c1 / c2), 2.0, 0.3) << d << "D central " << c1 << " " << c2;
      EXPECT_LT(c1, f1);
      EXPECT_LT(f1, 1e-2);
    }
}

TEST(PointPool, AnswersEqualTheDirectEvaluationAndOwnersIgnoreThePartition)
{
  VonMisesModel<2>                 material(steel);
  PointPool<2, VonMisesPoint<2>>      pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<2>(material); },
                                           PoolParameters{}, "von mises (pool)");
  const auto ids = local_ids(5);
  pool.setup(ids);
  EXPECT_EQ(pool.n_points(), 5u * n_ranks());
  std::size_t owned = pool.n_owned(), total;
  MPI_Allreduce(&owned, &total, 1, MPI_UNSIGNED_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(total, pool.n_points());
  EXPECT_EQ(pool.n_owned(), 5u); // contiguous ranges of equal size

  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<2>(0.5 + 0.2 * id.cell)});
  std::vector<MaterialResponse<2>> responses;
  pool.evaluate(requests, false, responses);
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      VonMisesPoint<2> direct(material);
      EXPECT_EQ(responses[k].stress, direct.apply(requests[k].strain).stress) << "point " << ids[k].cell; // bitwise
    }

  // Rollback forgets the trial; commit keeps it; diagnostics come back from the owners.
  std::vector<double> values;
  pool.rollback();
  pool.diagnostics(ids, values);
  for (double v : values)
    EXPECT_EQ(v, 0.0);
  pool.evaluate(requests, false, responses);
  pool.commit();
  pool.diagnostics(ids, values);
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      VonMisesPoint<2> direct(material);
      direct.apply(requests[k].strain);
      direct.commit();
      const std::size_t   n = VonMisesPoint<2>::diagnostic_names().size();
      std::vector<double> expected(n);
      direct.diagnostics(expected.data());
      EXPECT_GT(values[n * k], 0.0);
      EXPECT_EQ(std::vector<double>(values.begin() + n * k, values.begin() + n * (k + 1)), expected);
    }
}

TEST(PointPool, ModifiedNewtonProbesOncePerStepAndStatisticsCountTheWork)
{
  VonMisesModel<3> material(steel);
  PoolParameters      p;
  p.strategy = TangentStrategy::modified_newton;
  p.scheme   = FiniteDifference::central;
  PointPool<3, VonMisesPoint<3>> pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<3>(material); }, p,
                                      "von mises (pool)");
  const auto ids = local_ids(2);
  pool.setup(ids);
  std::vector<MaterialRequest<3>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<3>(1.0)});
  std::vector<MaterialResponse<3>> first, second;
  pool.evaluate(requests, true, first);
  for (auto &r : requests)
    r.strain[0] *= 1.01;
  pool.evaluate(requests, true, second);
  EXPECT_EQ(first[0].tangent, second[0].tangent); // reused within the step
  auto stats = pool.step_statistics();
  auto get   = [&](const std::string &name) {
    for (const auto &[n, v] : stats)
      if (n == name)
        return v;
    ADD_FAILURE() << "no statistic " << name;
    return -1.0;
  };
  const double n = 2.0 * n_ranks();
  EXPECT_EQ(get("tangent_probes"), 12 * n); // 6 directions x 2 (central), once
  EXPECT_EQ(get("point_evaluations"), 2 * n);
  EXPECT_GT(get("tangent_forward_backward_max"), 0.0);
  EXPECT_LT(get("tangent_asymmetry_max"), 1e-3); // associated plasticity: a symmetric tangent
  pool.commit();
  stats = pool.step_statistics();
  EXPECT_EQ(get("tangent_probes"), 0.0); // the counters restart after each call
  // After a commit the next tangent request probes again, from the new converged state.
  pool.evaluate(requests, true, second);
  stats = pool.step_statistics();
  EXPECT_EQ(get("tangent_probes"), 12 * n);
  // The committed strain is answered by the committed state: no evaluation, no work.
  pool.rollback();
  pool.evaluate(requests, false, second);
  stats = pool.step_statistics();
  EXPECT_EQ(get("point_evaluations"), 0.0);
}

TEST(PointPool, RefreshedTangentsAreProbedAtTheRequestedStrainAndTheTrialIsNotEvaluatedAgain)
{
  VonMisesModel<3> material(steel);
  PoolParameters      p;
  p.strategy = TangentStrategy::modified_newton;
  auto       pool = von_mises_pool<3>(material, p);
  const auto ids  = local_ids(2);
  pool.setup(ids);
  std::vector<MaterialResponse<3>> start, later, refreshed, again, expected;
  pool.evaluate(plastic_requests<3>(ids, 1.0), true, start);
  // further into the plastic range: another tangent
  const auto requests = plastic_requests<3>(ids, 1.5);
  pool.evaluate(requests, true, later);
  EXPECT_EQ(later[0].tangent, start[0].tangent); // modified Newton: the step's first tangent
  const double n = 2.0 * n_ranks();
  auto         stats = pool.step_statistics();
  EXPECT_EQ(statistic(stats, "tangent_probes"), 6 * n);
  EXPECT_EQ(statistic(stats, "point_evaluations"), 2 * n);
  // Refreshed at the same trial strains: new probes there, the trial answered from its state.
  pool.refresh_tangents();
  pool.evaluate(requests, true, refreshed);
  stats = pool.step_statistics();
  EXPECT_EQ(statistic(stats, "tangent_probes"), 6 * n);
  EXPECT_EQ(statistic(stats, "point_evaluations"), 0.0);
  // the tangent a full-Newton pool probes at 1.5x the strain from the same (initial) state
  PoolParameters full = p;
  full.strategy       = TangentStrategy::full_newton;
  auto reference      = von_mises_pool<3>(material, full);
  reference.setup(ids);
  reference.evaluate(requests, true, expected);
  for (std::size_t k = 0; k < requests.size(); ++k)
    {
      EXPECT_EQ(refreshed[k].stress, later[k].stress);
      EXPECT_NE(refreshed[k].tangent, start[k].tangent);
      EXPECT_EQ(refreshed[k].tangent, expected[k].tangent);
    }
  // The refresh is spent on one request: the next one reuses the refreshed tangent.
  pool.evaluate(requests, true, again);
  EXPECT_EQ(statistic(pool.step_statistics(), "tangent_probes"), 0.0);
  EXPECT_EQ(again[0].tangent, refreshed[0].tangent);
}

TEST(PointPool, MigratedPointsAnswerBitwiseAsIfTheyHadStayed)
{
  VonMisesModel<2> material(steel);
  auto                make = [&] { return von_mises_pool(material); };
  auto moving = make(), staying = make();
  const auto ids = local_ids(4);
  moving.setup(ids);
  staying.setup(ids);
  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<2>(0.8 + 0.1 * id.cell)});
  std::vector<MaterialResponse<2>> a, b;
  for (auto *pool : {&moving, &staying})
    {
      pool->evaluate(requests, false, a);
      pool->commit();
    }
  moving.reassign(opposite_owners(moving.n_points()));
  for (auto &r : requests)
    r.strain[0] *= 1.2;
  moving.evaluate(requests, true, a);
  staying.evaluate(requests, true, b);
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      EXPECT_EQ(a[k].stress, b[k].stress);
      EXPECT_EQ(a[k].tangent, b[k].tangent);
    }
  std::vector<double> da, db;
  moving.diagnostics(ids, da);
  staying.diagnostics(ids, db);
  EXPECT_EQ(da, db);
  std::size_t owned = moving.n_owned(), total;
  MPI_Allreduce(&owned, &total, 1, MPI_UNSIGNED_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(total, moving.n_points());
}

namespace
{
  /// Every rank's (id, saved state) on every rank: what a checkpoint file gives a restarted run.
  template <int dim>
  std::map<MaterialPointId, std::vector<char>> all_saved_states(const MaterialEvaluator<dim> &material)
  {
    std::vector<char> mine;
    for (const auto &id : material.held_points())
      {
        const auto        state = material.save_point(id);
        const std::size_t n     = state.size();
        mine.insert(mine.end(), reinterpret_cast<const char *>(&id), reinterpret_cast<const char *>(&id) + sizeof id);
        mine.insert(mine.end(), reinterpret_cast<const char *>(&n), reinterpret_cast<const char *>(&n) + sizeof n);
        mine.insert(mine.end(), state.begin(), state.end());
      }
    int              size = static_cast<int>(mine.size());
    std::vector<int> sizes(n_ranks()), offsets(n_ranks(), 0);
    MPI_Allgather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
    for (int r = 1; r < n_ranks(); ++r)
      offsets[r] = offsets[r - 1] + sizes[r - 1];
    std::vector<char> all(offsets.back() + sizes.back());
    MPI_Allgatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD);
    std::map<MaterialPointId, std::vector<char>> states;
    for (std::size_t at = 0; at < all.size();)
      {
        MaterialPointId id;
        std::size_t     n;
        std::memcpy(&id, all.data() + at, sizeof id), at += sizeof id;
        std::memcpy(&n, all.data() + at, sizeof n), at += sizeof n;
        states[id] = std::vector<char>(all.begin() + at, all.begin() + at + n), at += n;
      }
    return states;
  }
} // namespace

TEST(PointPool, SavedStatesLoadIntoAFreshPoolAndAnswerBitwise)
{
  VonMisesModel<2> material(steel);
  auto                make = [&] { return von_mises_pool(material); };
  auto       original = make(), restarted = make();
  const auto ids      = local_ids(4);
  original.setup(ids);
  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<2>(0.8 + 0.1 * id.cell)});
  std::vector<MaterialResponse<2>> a, b;
  original.evaluate(requests, false, a);
  original.commit();
  // Owners of the saving pool differ from those of the loading one (as after a rebalance).
  original.reassign(opposite_owners(original.n_points()));
  const auto states = all_saved_states<2>(original);
  ASSERT_EQ(states.size(), original.n_points());

  restarted.setup(ids);
  for (const auto &id : restarted.held_points())
    restarted.load_point(id, states.at(id));
  for (auto &r : requests)
    r.strain[0] *= 1.2;
  original.evaluate(requests, true, a);
  restarted.evaluate(requests, true, b);
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      EXPECT_EQ(a[k].stress, b[k].stress);
      EXPECT_EQ(a[k].tangent, b[k].tangent);
    }
  // A state does not load into another point.
  if (!restarted.held_points().empty() && states.size() > 1)
    {
      const auto mine  = restarted.held_points().front();
      const auto other = std::find_if(states.begin(), states.end(), [&](const auto &s) { return !(s.first == mine); });
      EXPECT_THROW(restarted.load_point(mine, other->second), std::runtime_error);
    }
}

TEST(VonMisesMaterial, SavedStatesLoadBack)
{
  VonMisesMaterial<3> original(steel), restarted(steel);
  const auto          ids = local_ids(3);
  original.setup(ids);
  restarted.setup(ids);
  std::vector<MaterialRequest<3>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<3>(1.0 + 0.2 * id.cell)});
  std::vector<MaterialResponse<3>> a, b;
  original.evaluate(requests, false, a);
  original.commit();
  ASSERT_EQ(original.held_points().size(), ids.size());
  for (const auto &id : original.held_points())
    restarted.load_point(id, original.save_point(id));
  std::vector<double> da, db;
  original.diagnostics(ids, da);
  restarted.diagnostics(ids, db);
  EXPECT_EQ(da, db);
  EXPECT_GT(da[0], 0.0); // plastic: the state is not the initial one
  for (auto &r : requests)
    r.strain[1] += 1e-3;
  original.evaluate(requests, true, a);
  restarted.evaluate(requests, true, b);
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      EXPECT_EQ(a[k].stress, b[k].stress);
      EXPECT_EQ(a[k].tangent, b[k].tangent);
    }
  EXPECT_THROW(restarted.load_point(ids[0], std::vector<char>(5)), std::runtime_error);
}

TEST(DemPoint, APackingWithoutALoadBearingNetworkHasComeApart)
{
  // A dense packing at 100 kPa carries its load through a network (Z_m above d + 1 = 3); opened by 1 %
  // it is a gas with none or a few collisions left (Z_m below 3), and the point fails
  // (tests/micro/test_rve.cc).
  auto packing = fe2dem::micro::testing::dense_packing<2>(100, 1e5, 0.5, 7);
  packing.compute_forces();
  const auto jammed = packing.diagnostics();
  EXPECT_GT(jammed.mechanical_coordination, 3.0);
  EXPECT_FALSE(fe2dem::micro::came_apart<2>(jammed));
  using Point = DemPoint<2, fe2dem::micro::LinearSpringDashpot>;
  Point        point(fe2dem::micro::Rve<2, fe2dem::micro::LinearSpringDashpot>(packing, fe2dem::micro::RveParameters{}));
  Tensor2<2>   opened{};
  opened[index2<2>(0, 0)] = opened[index2<2>(1, 1)] = 0.01;
  const auto answer = point.apply(opened);
  EXPECT_EQ(answer.status, MaterialStatus::failed);
  EXPECT_NE(answer.message.find("came apart"), std::string::npos) << answer.message;
}

TEST(PointPool, APackingThatCameApartAnswersStressFreeWhereTheRuleSaysSoAndIsCounted)
{
  // `when the packing comes apart = stress free`: the opened packing answers sigma = 0, converged, with
  // a zero tangent and no probes, counted as points_apart, and the pool commits it; by default the
  // same request fails (the step is cut back)
  using Law    = fe2dem::micro::LinearSpringDashpot;
  auto packing = fe2dem::micro::testing::dense_packing<2>(100, 1e5, 0.5, 7);
  packing.compute_forces();
  const fe2dem::micro::Rve<2, Law> rve(packing, fe2dem::micro::RveParameters{});
  auto make_pool = [&](ApartRule rule) {
    PoolParameters p;
    p.strategy = TangentStrategy::full_newton;
    auto pool  = std::make_unique<PointPool<2, DemPoint<2, Law>>>(
      MPI_COMM_WORLD, [&, rule](const MaterialPointId &) { return DemPoint<2, Law>(rve, rule); }, p,
      "dem rve (pool)");
    pool->setup(local_ids(1));
    return pool;
  };
  const auto                      ids = local_ids(1);
  const Tensor2<2>                opened{0.01, 0, 0, 0.01};
  std::vector<MaterialRequest<2>> requests{{ids[0], opened}};
  std::vector<MaterialResponse<2>> answers;
  auto strict = make_pool(ApartRule::cut_back);
  strict->evaluate(requests, true, answers);
  EXPECT_EQ(answers[0].status, MaterialStatus::failed);
  EXPECT_NE(answers[0].message.find("came apart"), std::string::npos) << answers[0].message;
  EXPECT_EQ(statistics(*strict).at("points_apart"), 0.0);
  auto free = make_pool(ApartRule::stress_free);
  free->evaluate(requests, true, answers);
  ASSERT_EQ(answers[0].status, MaterialStatus::converged) << answers[0].message;
  for (double v : answers[0].stress)
    EXPECT_EQ(v, 0.0);
  for (double v : answers[0].tangent)
    EXPECT_EQ(v, 0.0);
  const auto s = statistics(*free);
  EXPECT_EQ(s.at("points_apart"), n_ranks());
  EXPECT_EQ(s.at("tangent_probes"), 0.0);
  free->commit(); // the gas is the committed state
  free->evaluate(requests, false, answers);
  EXPECT_EQ(answers[0].status, MaterialStatus::converged);
}

TEST(PointPool, APackingThatCameApartAnswersTheStressItsContactsCarryWhereTheRuleSaysSo)
{
  // `when the packing comes apart = relaxed stress`: the opened packing answers the stress of the
  // contacts it has left (the DemPoint's own answer, not failed), counted as points_apart, and the pool
  // commits it; across the threshold the stress goes on falling to 0 as it did before it (continuous):
  // isotropic opening of a 100-disk packing at 100 kPa, apart between 3.6e-3 and 4e-3
  using Law    = fe2dem::micro::LinearSpringDashpot;
  auto packing = fe2dem::micro::testing::dense_packing<2>(100, 1e5, 0.5, 7);
  packing.compute_forces();
  const fe2dem::micro::Rve<2, Law> rve(packing, fe2dem::micro::RveParameters{});
  auto answer_at = [&](double e) { return DemPoint<2, Law>(rve, ApartRule::relaxed_stress).apply(Tensor2<2>{e, 0, 0, e}); };
  const auto before = answer_at(3.3e-3), jammed = answer_at(3.6e-3), opened = answer_at(4e-3);
  EXPECT_FALSE(jammed.apart);
  ASSERT_TRUE(opened.apart);
  ASSERT_NE(opened.status, MaterialStatus::failed) << opened.message;
  EXPECT_FALSE(opened.stress_free);
  EXPECT_LT(std::abs(opened.stress[0] - jammed.stress[0]), std::abs(jammed.stress[0] - before.stress[0]));
  EXPECT_LT(std::abs(opened.stress[0]), 1e-3 * 1e5);
  EXPECT_LT(opened.stress[0], 0.0); // what is left is compressive, not a zero put in
  PoolParameters p;
  PointPool<2, DemPoint<2, Law>> pool(
    MPI_COMM_WORLD, [&](const MaterialPointId &) { return DemPoint<2, Law>(rve, ApartRule::relaxed_stress); }, p,
    "dem rve (pool)");
  const auto ids = local_ids(1);
  pool.setup(ids);
  std::vector<MaterialRequest<2>>  requests{{ids[0], Tensor2<2>{4e-3, 0, 0, 4e-3}}};
  std::vector<MaterialResponse<2>> answers;
  pool.evaluate(requests, true, answers);
  ASSERT_NE(answers[0].status, MaterialStatus::failed) << answers[0].message;
  EXPECT_EQ(answers[0].stress, opened.stress);
  const auto s = statistics(pool); // one call: it starts the next step's counts
  EXPECT_EQ(s.at("points_apart"), n_ranks());
  EXPECT_EQ(s.at("tangent_probes"), 0.0); // a gas's tangent: the affine one of its contacts
  EXPECT_EQ(s.at("points_apart_committed"), 0.0);
  pool.commit();
  EXPECT_EQ(statistics(pool).at("points_apart_committed"), n_ranks()); // the state: apart until it jams again
}

TEST(DemPoint, AStateMovedAsBytesContinuesBitwise)
{
  using Point = DemPoint<2, fe2dem::micro::LinearSpringDashpot>;
  const auto                     packing = fe2dem::micro::testing::dense_packing<2>(120, 1e5, 0.5, 7);
  const fe2dem::micro::Rve<2, fe2dem::micro::LinearSpringDashpot> rve(packing, fe2dem::micro::RveParameters{});
  Point                          a(rve), b(rve);
  Tensor2<2>                     e{-1e-3, 5e-4, 5e-4, 4e-4};
  ASSERT_NE(a.apply(e).status, MaterialStatus::failed);
  a.commit();
  b.load(a.save()); // b was built from the prepared packing: everything comes from the bytes
  for (double &x : e)
    x *= 2;
  const auto from_a = a.apply(e), from_b = b.apply(e);
  EXPECT_EQ(from_a.stress, from_b.stress);
  EXPECT_EQ(from_a.work, from_b.work);
  std::vector<double> da(Point::diagnostic_names().size()), db(da.size());
  a.diagnostics(da.data());
  b.diagnostics(db.data());
  EXPECT_EQ(da, db);
}

TEST(PointPool, AffineStrategyReturnsThePointsAffineTangentWithoutProbes)
{
  VonMisesModel<2> material(steel);
  PoolParameters      p;
  p.strategy = TangentStrategy::affine;
  PointPool<2, VonMisesPoint<2>> pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return VonMisesPoint<2>(material); }, p,
                                      "von mises (pool)");
  const auto ids = local_ids(2);
  pool.setup(ids);
  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, plastic_strain<2>(1.0)});
  std::vector<MaterialResponse<2>> r;
  pool.evaluate(requests, true, r);
  EXPECT_EQ(r[0].tangent, VonMisesPoint<2>(material).affine_tangent());
  double probes = -1;
  for (const auto &[name, value] : pool.step_statistics())
    probes = name == "tangent_probes" ? value : probes;
  EXPECT_EQ(probes, 0.0);
}

namespace
{
  /// The tangent a DemPoint pool gives for a small elastic trial, and the pool's statistics by name.
  std::pair<Tensor4<2>, std::map<std::string, double>>
  dem_pool_tangent(const fe2dem::micro::DemSystem<2, fe2dem::micro::LinearSpringDashpot> &packing, PoolParameters p,
                   Kinematics kinematics = Kinematics::small_strain, Tensor2<2> trial = {-1e-6, 0, 0, 0})
  {
    using Law = fe2dem::micro::LinearSpringDashpot;
    fe2dem::micro::RveParameters rp;
    rp.loading_steps = 200, rp.unbalanced_tolerance = 1e-10, rp.kinetic_ratio_tolerance = 1e-16;
    rp.max_relaxation_steps = 400000;
    const fe2dem::micro::Rve<2, Law> rve(packing, rp);
    PointPool<2, DemPoint<2, Law>> pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return DemPoint<2, Law>(rve); }, p,
                                        "dem rve (pool)");
    const auto ids = local_ids(1);
    pool.set_kinematics(kinematics);
    pool.setup(ids);
    std::vector<MaterialRequest<2>> requests{{ids[0], trial}};
    std::vector<MaterialResponse<2>> r;
    pool.evaluate(requests, true, r);
    EXPECT_EQ(r[0].status, MaterialStatus::converged) << r[0].message;
    std::map<std::string, double> statistics;
    for (const auto &[name, value] : pool.step_statistics())
      statistics[name] = value;
    return {r[0].tangent, statistics};
  }
} // namespace

TEST(PointPool, RelaxedStrategyAnswersTheNetworkTangentOfTheTrialWithoutProbes)
{
  // A packing whose contacts do not slide (mu = 10) in a small elastic trial: the relaxed network tangent
  // (micro/network_tangent.h) equals the central-difference tangent of the same point, and costs no probe.
  const auto packing = fe2dem::micro::testing::dense_packing<2>(60, 1e5, 10.0, 7);
  PoolParameters relaxed, probed;
  relaxed.strategy = TangentStrategy::relaxed;
  probed.scheme = FiniteDifference::central, probed.probe_size = 1e-6;
  const auto [C, relaxed_statistics] = dem_pool_tangent(packing, relaxed);
  const auto [C_fd, probed_statistics] = dem_pool_tangent(packing, probed);
  double largest = 0, worst = 0;
  for (std::size_t k = 0; k < C.size(); ++k)
    largest = std::max(largest, std::abs(C_fd[k])), worst = std::max(worst, std::abs(C[k] - C_fd[k]));
  EXPECT_LT(worst, 1e-6 * largest);
  EXPECT_EQ(relaxed_statistics.at("tangent_probes"), 0.0);
  EXPECT_EQ(relaxed_statistics.at("relaxed_tangents"), n_ranks());
  EXPECT_EQ(relaxed_statistics.at("relaxed_tangent_fallbacks"), 0.0);
  EXPECT_GT(probed_statistics.at("tangent_probes"), 0.0);
  // With rolling resistance the network tangent has no answer: the point is probed instead, and counted.
  auto rolling = packing;
  auto law     = rolling.law_parameters();
  law.rolling.mu_r = 0.1;
  rolling.set_law_parameters(law);
  const auto [C_rolling, rolling_statistics] = dem_pool_tangent(rolling, relaxed);
  EXPECT_EQ(rolling_statistics.at("relaxed_tangent_fallbacks"), n_ranks());
  EXPECT_GT(rolling_statistics.at("tangent_probes"), 0.0);
}

TEST(PointPool, RelaxedStrategyWithFiniteStrainGivesTheProbedFirstPiolaTangent)
{
  // The same with finite strain: the trial H (a stretch, a shear and a spin of 1e-6) answers P, and the
  // relaxed tangent with its geometric terms (coupling/finite_strain.h) equals central differences of
  // P over the 4 components of F, rotations included.
  const auto packing = fe2dem::micro::testing::dense_packing<2>(60, 1e5, 10.0, 7);
  PoolParameters relaxed, probed;
  relaxed.strategy = TangentStrategy::relaxed;
  probed.scheme = FiniteDifference::central, probed.probe_size = 1e-6;
  const Tensor2<2> H{-1e-6, 3e-7, -5e-7, 2e-7};
  const auto [A, relaxed_statistics] = dem_pool_tangent(packing, relaxed, Kinematics::finite_strain, H);
  const auto [A_fd, probed_statistics] = dem_pool_tangent(packing, probed, Kinematics::finite_strain, H);
  double largest = 0, worst = 0, spin = 0;
  for (std::size_t k = 0; k < A.size(); ++k)
    largest = std::max(largest, std::abs(A_fd[k])), worst = std::max(worst, std::abs(A[k] - A_fd[k]));
  EXPECT_LT(worst, 1e-6 * largest);
  EXPECT_EQ(relaxed_statistics.at("tangent_probes"), 0.0);
  EXPECT_EQ(relaxed_statistics.at("relaxed_tangents"), n_ranks());
  EXPECT_EQ(probed_statistics.at("tangent_probes"), 8 * n_ranks()); // 2 x 4 components of F
  // the spin column A : (e_x e_y^T - e_y e_x^T) is W sigma, of the order of the stress, not zero
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      spin = std::max(spin, std::abs(A[index4<2>(i, j, 0, 1)] - A[index4<2>(i, j, 1, 0)]));
  EXPECT_GT(spin, 1e-3 * largest);
  std::printf("finite strain: relaxed against central differences %.3g of the largest entry, spin column %.3g\n",
              worst / largest, spin / largest);
}

TEST(PointPool, AQuietPointIsAnsweredByItsNetworkAndRunOnceAtCommit)
{
  // A packing at rest (mu = 0.5, no contact near its limit) and a 1e-6 trial: with skip quiet points the
  // pool answers the network's sigma_c + C : d eps and its tangent, runs no DEM and no probe; at commit the
  // point runs once, and its state is the one the pool without the skip committed, to the bit. A 1e-2
  // shear is not quiet. A tolerance below the linearization's error counts the commit as a violation.
  using Law    = fe2dem::micro::LinearSpringDashpot;
  auto packing = fe2dem::micro::testing::dense_packing<2>(60, 1e5, 0.5, 7);
  fe2dem::micro::relax(packing, 1e-10, 400000); // at rest: what the network linearizes about
  packing.zero_velocities();
  fe2dem::micro::RveParameters rp;
  rp.loading_steps = 200, rp.unbalanced_tolerance = 1e-10, rp.kinetic_ratio_tolerance = 1e-16;
  rp.max_relaxation_steps = 400000;
  const fe2dem::micro::Rve<2, Law> rve(packing, rp);
  auto make_pool = [&](bool skip, double tolerance) {
    PoolParameters p;
    p.strategy          = TangentStrategy::modified_newton;
    p.skip_quiet_points = skip;
    p.quiet_tolerance   = tolerance;
    auto pool = std::make_unique<PointPool<2, DemPoint<2, Law>>>(
      MPI_COMM_WORLD, [&](const MaterialPointId &) { return DemPoint<2, Law>(rve); }, p, "dem rve (pool)");
    pool->setup(local_ids(1));
    return pool;
  };
  auto quiet = make_pool(true, 1e-2), plain = make_pool(false, 1e-2), strict = make_pool(true, 1e-12);
  const auto ids = local_ids(1);
  const Tensor2<2> small{-1e-6, 2e-7, 2e-7, 3e-7};
  std::vector<MaterialRequest<2>> requests{{ids[0], small}};
  std::vector<MaterialResponse<2>> rq, rp_, rs;
  quiet->evaluate(requests, true, rq);
  plain->evaluate(requests, true, rp_);
  strict->evaluate(requests, false, rs);
  ASSERT_EQ(rq[0].status, MaterialStatus::converged) << rq[0].message;
  auto s = statistics(*quiet);
  EXPECT_EQ(s.at("quiet_answers"), n_ranks());
  EXPECT_EQ(s.at("point_evaluations"), 0.0);
  EXPECT_EQ(s.at("tangent_probes"), 0.0);
  EXPECT_EQ(s.at("work"), 0.0);
  const auto committed = rve.committed().stress();
  double increment = 0, difference = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      increment += std::pow(rp_[0].stress[a * 2 + b] - committed(a, b), 2),
        difference += std::pow(rq[0].stress[a * 2 + b] - rp_[0].stress[a * 2 + b], 2);
  std::printf("quiet answer against the DEM's: %.3g of the stress increment\n", std::sqrt(difference / increment));
  EXPECT_LT(std::sqrt(difference), 1e-4 * std::sqrt(increment));
  // the tangent: the sticking network's (no sliding here), the probed one's within the probe's nonlinearity
  double largest = 0, tangent_difference = 0;
  for (std::size_t k = 0; k < rq[0].tangent.size(); ++k)
    largest = std::max(largest, std::abs(rp_[0].tangent[k])),
    tangent_difference = std::max(tangent_difference, std::abs(rq[0].tangent[k] - rp_[0].tangent[k]));
  EXPECT_LT(tangent_difference, 0.2 * largest);
  statistics(*plain);
  statistics(*strict);
  quiet->commit(), plain->commit(), strict->commit();
  s = statistics(*quiet);
  EXPECT_EQ(s.at("point_evaluations"), n_ranks()); // the deferred run
  EXPECT_GT(s.at("work"), 0.0);
  EXPECT_EQ(s.at("quiet_violations"), 0.0);
  EXPECT_EQ(statistics(*strict).at("quiet_violations"), n_ranks());
  // the committed states agree to the bit: the committed strain answers the committed stress, and the
  // point was quiet, so its tangent there is the network's, without probes
  std::vector<MaterialRequest<2>> at_committed{{ids[0], small}};
  quiet->evaluate(at_committed, true, rq);
  plain->evaluate(at_committed, false, rp_);
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(rq[0].stress[k], rp_[0].stress[k]) << k;
  EXPECT_EQ(statistics(*quiet).at("tangent_probes"), 0.0);
  // a large shear slides and opens contacts: the DEM runs
  const Tensor2<2> shear{0, 1e-2, 1e-2, 0};
  std::vector<MaterialRequest<2>> large{{ids[0], shear}};
  quiet->evaluate(large, false, rq);
  s = statistics(*quiet);
  EXPECT_EQ(s.at("quiet_answers"), 0.0);
  EXPECT_EQ(s.at("point_evaluations"), n_ranks());
}

TEST(PointPool, AQuietPointWithFiniteStrainAnswersTheFirstPiolaStressOfTheDEM)
{
  // The same with finite strain: a trial H with a stretch, a shear and a spin of 1e-6 answered quietly
  // is P = J sigma F^-T of the network's sigma, equal to the DEM's P to a small fraction of its change.
  using Law    = fe2dem::micro::LinearSpringDashpot;
  auto packing = fe2dem::micro::testing::dense_packing<2>(60, 1e5, 0.5, 7);
  fe2dem::micro::relax(packing, 1e-10, 400000);
  packing.zero_velocities();
  fe2dem::micro::RveParameters rp;
  rp.loading_steps = 200, rp.unbalanced_tolerance = 1e-10, rp.kinetic_ratio_tolerance = 1e-16;
  rp.max_relaxation_steps = 400000;
  const fe2dem::micro::Rve<2, Law> rve(packing, rp);
  std::vector<std::vector<MaterialResponse<2>>> answers;
  std::vector<double>                          quiet_answers;
  const auto ids = local_ids(1);
  const Tensor2<2> H{-1e-6, 3e-7, -5e-7, 2e-7};
  for (const bool skip : {true, false})
    {
      PoolParameters p;
      p.strategy          = TangentStrategy::modified_newton;
      p.skip_quiet_points = skip;
      PointPool<2, DemPoint<2, Law>> pool(MPI_COMM_WORLD, [&](const MaterialPointId &) { return DemPoint<2, Law>(rve); },
                                          p, "dem rve (pool)");
      pool.set_kinematics(Kinematics::finite_strain);
      pool.setup(ids);
      answers.emplace_back();
      pool.evaluate({{ids[0], H}}, false, answers.back());
      for (const auto &[name, value] : pool.step_statistics())
        if (name == "quiet_answers")
          quiet_answers.push_back(value);
    }
  ASSERT_EQ(quiet_answers.size(), 2u);
  EXPECT_EQ(quiet_answers[0], n_ranks());
  EXPECT_EQ(quiet_answers[1], 0.0);
  const auto sigma0 = rve.committed().stress(); // P = sigma at F = I
  double change = 0, difference = 0;
  for (int k = 0; k < 4; ++k)
    change += std::pow(answers[1][0].stress[k] - sigma0(k / 2, k % 2), 2),
      difference += std::pow(answers[0][0].stress[k] - answers[1][0].stress[k], 2);
  std::printf("finite strain: quiet P against the DEM's, %.3g of the change\n", std::sqrt(difference / change));
  EXPECT_LT(std::sqrt(difference), 1e-4 * std::sqrt(change));
}

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (rank() != 0)
    {
      auto &listeners = ::testing::UnitTest::GetInstance()->listeners();
      delete listeners.Release(listeners.default_result_printer());
    }
  const int result = RUN_ALL_TESTS();
  MPI_Finalize();
  return result;
}

namespace
{
  /// Elastic-plastic steel that "comes apart" (fails) when a probe moves a strain component more than
  /// `limit` from the trial strain it answered last: an RVE on the verge of losing its contacts.
  template <int dim>
  class FragilePoint : public VonMisesPoint<dim>
  {
  public:
    FragilePoint(const VonMisesModel<dim> &material, double limit) : VonMisesPoint<dim>(material), limit_(limit) {}
    PointAnswer<dim> apply(const Tensor2<dim> &strain)
    {
      trial_ = strain;
      return VonMisesPoint<dim>::apply(strain);
    }
    PointAnswer<dim> probe(const Tensor2<dim> &strain) const
    {
      double largest = 0;
      for (std::size_t k = 0; k < strain.size(); ++k)
        largest = std::max(largest, std::abs(strain[k] - trial_[k]));
      if (largest > limit_)
        {
          PointAnswer<dim> a;
          a.status  = MaterialStatus::failed;
          a.message = "the RVE lost all its contacts";
          return a;
        }
      return VonMisesPoint<dim>::probe(strain);
    }

  private:
    double       limit_;
    Tensor2<dim> trial_{};
  };
} // namespace

TEST(PointPool, ProbesFailingOnBothSidesAreRetriedSmallerThenTheTangentIsAffine)
{
  // Forward differences with h = 1e-3 at an elastic strain (the exact tangent is the elastic one).
  // limit 3e-4: +-h fail, +h/8 answers: 3 probes a direction. limit 0: +-h, +-h/8, +-h/64 fail in the
  // first direction and the affine (elastic) tangent is used: 6 probes. Neither fails the point.
  VonMisesModel<2> material(steel);
  const Tensor4<2>    elastic = VonMisesPoint<2>(material).affine_tangent();
  for (const double limit : {3e-4, 0.0})
    {
      PoolParameters p;
      p.strategy   = TangentStrategy::full_newton;
      p.scheme     = FiniteDifference::forward;
      p.probe_size = 1e-3;
      PointPool<2, FragilePoint<2>> pool(MPI_COMM_WORLD,
                                         [&](const MaterialPointId &) { return FragilePoint<2>(material, limit); }, p,
                                         "fragile (pool)");
      const auto ids = local_ids(2);
      pool.setup(ids);
      auto requests = plastic_requests<2>(ids, 0.1); // 4e-4 at most: elastic
      std::vector<MaterialResponse<2>> responses;
      pool.evaluate(requests, true, responses);
      for (const auto &r : responses)
        {
          EXPECT_NE(r.status, MaterialStatus::failed) << "limit " << limit << ": " << r.message;
          EXPECT_LT(relative_difference<2>(r.tangent, elastic), 1e-6) << "limit " << limit;
        }
      const auto   stats = pool.step_statistics();
      const double n     = 2.0 * n_ranks();
      EXPECT_EQ(statistic(stats, "tangent_probes"), (limit > 0 ? 9 : 6) * n) << "limit " << limit;
      EXPECT_EQ(statistic(stats, "one_sided_tangents"), n) << "limit " << limit;
    }
}


TEST(DemRveMaterial, AFrictionFactorOfThePositionScalesThePointsFrictionWhereverThePointIsOwned)
{
  // `friction factor` (issue 26, 3): frictionless points at x < 0.5, the others the law's mu = 0.5; every
  // rank learns the positions in setup, so a migrated point and a restarted pool rebuild the same law.
  using Law = fe2dem::micro::LinearSpringDashpot;
  DemRveParameters p;
  p.n_particles            = 60;
  p.contact_law            = Law::Parameters{};
  p.rve.loading_steps      = 500;
  p.friction_factor        = "x < 0.5 ? 0 : 1";
  p.friction_factor_at     = [](const std::array<double, 3> &x) { return x[0] < 0.5 ? 0.0 : 1.0; };
  const auto ids           = local_ids(2);
  auto       position_of   = [](const MaterialPointId &id) { return std::array<double, 3>{id.cell % 2 ? 0.25 : 0.75, 0, 0}; };
  std::vector<std::array<double, 3>> positions;
  for (const auto &id : ids)
    positions.push_back(position_of(id));
  auto make = [&](bool placed) {
    auto m = make_dem_rve_material<2>(p, MPI_COMM_WORLD);
    if (placed)
      m->set_point_positions(positions);
    m->setup(ids);
    return m;
  };
  auto moving = make(true), staying = make(true);
  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, Tensor2<2>{1e-3, 0, 0, -1e-3}});
  std::vector<MaterialResponse<2>> a, b;
  for (auto *m : {moving.get(), staying.get()})
    {
      m->evaluate(requests, false, a);
      m->commit();
    }
  // One packing at every point: the deviatoric stress differs by the position alone.
  std::vector<std::pair<int, double>> q; // (frictional, |q|)
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      ASSERT_NE(a[k].status, MaterialStatus::failed) << a[k].message;
      q.emplace_back(position_of(ids[k])[0] >= 0.5, std::abs(a[k].stress[0] - a[k].stress[3]));
    }
  const auto range = global_ranges(q);
  EXPECT_EQ(range[0][0], range[0][1]);
  EXPECT_EQ(range[1][0], range[1][1]);
  EXPECT_LT(range[0][1], 0.8 * range[1][0]) << "frictionless " << range[0][1] << ", frictional " << range[1][0];

  auto &pool = dynamic_cast<PointPool<2, DemPoint<2, Law>> &>(*moving);
  pool.reassign(opposite_owners(pool.n_points()));
  EXPECT_EQ(moving->loaded_parameter_differences(), "");
  for (auto &r : requests)
    r.strain[0] *= 1.5;
  moving->evaluate(requests, false, a);
  staying->evaluate(requests, false, b);
  for (std::size_t k = 0; k < ids.size(); ++k)
    EXPECT_EQ(a[k].stress, b[k].stress);

  // A restart loads the states into points of the same law; without the positions the law differs and
  // the pool names the friction.
  const auto states = all_saved_states<2>(*staying);
  for (bool placed : {true, false})
    {
      auto restarted = make_dem_rve_material<2>(p, MPI_COMM_WORLD, PointStates::from_checkpoint);
      if (placed)
        restarted->set_point_positions(positions);
      restarted->setup(ids);
      for (const auto &id : restarted->held_points())
        restarted->load_point(id, states.at(id));
      const std::string d = restarted->loaded_parameter_differences();
      int               differs = !d.empty(), any;
      MPI_Allreduce(&differs, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
      if (placed)
        EXPECT_EQ(d, "");
      else
        {
          EXPECT_EQ(any, 1); // (0, 0, 0): every point frictionless, half the states are not
          if (!d.empty())
            EXPECT_NE(d.find("friction"), std::string::npos) << d;
        }
    }

  // A factor below 0 is refused by name on every rank.
  p.friction_factor_at = [](const std::array<double, 3> &x) { return x[0] < 0.5 ? -1.0 : 1.0; };
  try
    {
      make(true);
      ADD_FAILURE() << "a negative friction factor was accepted";
    }
  catch (const fe2dem::base::InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("Material/DEM RVE/friction factor"), std::string::npos) << e.what();
    }
}


TEST(DemRveMaterial, AnEnsembleByBlocksGivesThePointsOfABlockOnePackingWhateverTheirIds)
{
  // `ensemble block size` (issue 26, 3): the packing follows the position, so meshes h and h/2 sample
  // the same material; by the id (block size 0) it follows the numbering of the points.
  using Law = fe2dem::micro::LinearSpringDashpot;
  DemRveParameters p;
  p.initialisation      = "ensemble";
  p.ensemble_size       = 8;
  p.ensemble_block_size = 0.01;
  std::set<unsigned> members;
  bool               id_matters = false;
  for (int i = -10; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      {
        const std::array<double, 3> corner{0.01 * i + 0.0012, 0.01 * j + 0.0088, 0}, inside{0.01 * i + 0.0093, 0.01 * j + 0.0051, 0};
        const unsigned              m = ensemble_member(p, MaterialPointId{7, 1}, corner);
        EXPECT_EQ(ensemble_member(p, MaterialPointId{123456, 3}, inside), m) << i << ", " << j;
        members.insert(m);
        DemRveParameters by_id = p;
        by_id.ensemble_block_size = 0;
        id_matters |= ensemble_member(by_id, MaterialPointId{std::uint64_t(10 * (i + 10) + j), 0}, corner) !=
                      ensemble_member(by_id, MaterialPointId{std::uint64_t(10 * (i + 10) + j), 1}, corner);
      }
  EXPECT_EQ(members.size(), 8u);
  EXPECT_TRUE(id_matters);

  // A block size absurdly small against x saturates the block index at +-9e18 (no int64 overflow).
  DemRveParameters tiny = p, unit = p;
  tiny.ensemble_block_size = 1e-300;
  unit.ensemble_block_size = 1;
  for (double sign : {1.0, -1.0})
    {
      EXPECT_EQ(ensemble_member(tiny, {}, {sign * 0.02, 0, 0}), ensemble_member(unit, {}, {sign * 9e18, 0, 0}));
      EXPECT_EQ(ensemble_member(tiny, {}, {sign * 3.0, 0, 0}), ensemble_member(unit, {}, {sign * 9e18, 0, 0}));
    }

  // In the pool: two blocks of different packings, every point of a block answers its block's stress.
  p.n_particles         = 60;
  p.ensemble_size       = 3;
  p.ensemble_block_size = 0.5;
  p.contact_law         = Law::Parameters{};
  p.rve.loading_steps   = 500;
  double other = 0.75;
  for (int k = 0; k < 64 && ensemble_member(p, {}, {other, 0, 0}) == ensemble_member(p, {}, {0.25, 0, 0}); ++k)
    other += 0.5;
  ASSERT_NE(ensemble_member(p, {}, {other, 0, 0}), ensemble_member(p, {}, {0.25, 0, 0})) << "no block of another packing";
  const auto ids         = local_ids(4);
  auto       position_of = [&](const MaterialPointId &id) { return std::array<double, 3>{id.cell % 2 ? 0.25 : other, 0, 0}; };
  std::vector<std::array<double, 3>> positions;
  for (const auto &id : ids)
    positions.push_back(position_of(id));
  auto m = make_dem_rve_material<2>(p, MPI_COMM_WORLD);
  m->set_point_positions(positions);
  m->setup(ids);
  std::vector<MaterialRequest<2>> requests;
  for (const auto &id : ids)
    requests.push_back({id, Tensor2<2>{1e-3, 0, 0, -1e-3}});
  std::vector<MaterialResponse<2>> a;
  m->evaluate(requests, false, a);
  std::vector<std::pair<int, double>> q; // (in the block at 0.25, q)
  for (std::size_t k = 0; k < ids.size(); ++k)
    {
      ASSERT_NE(a[k].status, MaterialStatus::failed) << a[k].message;
      q.emplace_back(position_of(ids[k])[0] == 0.25, a[k].stress[0] - a[k].stress[3]);
    }
  const auto range = global_ranges(q);
  EXPECT_EQ(range[0][0], range[0][1]);
  EXPECT_EQ(range[1][0], range[1][1]);
  EXPECT_NE(range[0][0], range[1][0]);
}
