// The eigenvalue floor of finite-difference tangents (fd_tangent.h): checked in tensor components
// through the quadratic form eps : C : eps, independently of the Mandel matrix the code uses.
#include <fe2dem/coupling/fd_tangent.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fe2dem::coupling;

namespace
{
  template <int dim>
  double contract(const Tensor2<dim> &a, const Tensor4<dim> &C, const Tensor2<dim> &b)
  {
    double s = 0;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int k = 0; k < dim; ++k)
          for (int l = 0; l < dim; ++l)
            s += a[index2<dim>(i, j)] * C[index4<dim>(i, j, k, l)] * b[index2<dim>(k, l)];
    return s;
  }

  template <int dim>
  double dot(const Tensor2<dim> &a, const Tensor2<dim> &b)
  {
    double s = 0;
    for (int k = 0; k < dim * dim; ++k)
      s += a[k] * b[k];
    return s;
  }

  /// An orthonormal basis (Frobenius product) of symmetric tensors, rotated by Gram-Schmidt of random ones.
  template <int dim>
  std::vector<Tensor2<dim>> random_symmetric_basis(std::mt19937 &rng)
  {
    std::normal_distribution<double> gauss;
    std::vector<Tensor2<dim>>        basis;
    while (basis.size() < strain_directions<dim>().size())
      {
        Tensor2<dim> t{};
        for (int i = 0; i < dim; ++i)
          for (int j = i; j < dim; ++j)
            t[index2<dim>(i, j)] = t[index2<dim>(j, i)] = gauss(rng);
        for (const auto &b : basis)
          t = add<dim>(t, b, -dot<dim>(t, b));
        const double n = std::sqrt(dot<dim>(t, t));
        for (double &x : t)
          x /= n;
        basis.push_back(t);
      }
    return basis;
  }

  /// C = sum_a lambda_a N_a (x) N_a + w (N_0 (x) N_1 - N_1 (x) N_0): symmetric part with the given
  /// eigenvalues and eigentensors, and a skew part.
  template <int dim>
  Tensor4<dim> tangent_with(const std::vector<Tensor2<dim>> &N, const std::vector<double> &lambda, double w)
  {
    Tensor4<dim> C{};
    for (int i = 0; i < dim * dim; ++i)
      for (int k = 0; k < dim * dim; ++k)
        {
          double c = w * (N[0][i] * N[1][k] - N[1][i] * N[0][k]);
          for (std::size_t a = 0; a < N.size(); ++a)
            c += lambda[a] * N[a][i] * N[a][k];
          C[i * dim * dim + k] = c;
        }
    return C;
  }

  template <int dim>
  void check_floor(const std::vector<double> &lambda)
  {
    std::mt19937     rng(7);
    const auto       N     = random_symmetric_basis<dim>(rng);
    const double     ratio = 0.02, largest = 10, floor = ratio * largest, w = 1.5;
    Tensor4<dim>     C = tangent_with<dim>(N, lambda, w), raised = C;
    ASSERT_TRUE(floor_tangent_eigenvalues<dim>(raised, ratio));
    for (std::size_t a = 0; a < N.size(); ++a)
      {
        // the eigentensors are kept, the small and negative eigenvalues raised to the floor
        EXPECT_NEAR(contract<dim>(N[a], raised, N[a]), std::max(lambda[a], floor), 1e-12 * largest) << a;
        for (std::size_t b = 0; b < a; ++b)
          EXPECT_NEAR(contract<dim>(N[a], raised, N[b]) + contract<dim>(N[b], raised, N[a]), 0, 1e-12 * largest);
      }
    // the skew part is untouched
    EXPECT_NEAR(contract<dim>(N[0], raised, N[1]) - contract<dim>(N[1], raised, N[0]), 2 * w, 1e-12 * largest);
    // minor symmetries kept; raised >= C for every strain (Loewner order) and positive real
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int k = 0; k < dim; ++k)
          for (int l = 0; l < dim; ++l)
            {
              EXPECT_EQ(raised[index4<dim>(i, j, k, l)], raised[index4<dim>(j, i, k, l)]);
              EXPECT_EQ(raised[index4<dim>(i, j, k, l)], raised[index4<dim>(i, j, l, k)]);
            }
    std::normal_distribution<double> gauss;
    for (int trial = 0; trial < 200; ++trial)
      {
        Tensor2<dim> e{};
        for (int i = 0; i < dim; ++i)
          for (int j = i; j < dim; ++j)
            e[index2<dim>(i, j)] = e[index2<dim>(j, i)] = gauss(rng);
        const double ee = dot<dim>(e, e);
        EXPECT_GE(contract<dim>(e, raised, e), contract<dim>(e, C, e) - 1e-12 * largest * ee);
        EXPECT_GE(contract<dim>(e, raised, e), floor * ee * (1 - 1e-12));
      }
  }
} // namespace

TEST(TangentFloor, RaisesANegativeAndASmallEigenvalue2D) { check_floor<2>({10, -0.5, 0.05}); }

TEST(TangentFloor, RaisesNegativeAndSmallEigenvalues3D) { check_floor<3>({10, 5, -1, 3, 0.1, -0.01}); }

TEST(TangentFloor, LeavesAWellConditionedTangentAndAZeroRatioAlone)
{
  std::mt19937       rng(3);
  const auto         N = random_symmetric_basis<3>(rng);
  const Tensor4<3>   C = tangent_with<3>(N, {10, 5, 4, 3, 2, 0.5}, 0.7);
  Tensor4<3>         copy = C;
  EXPECT_FALSE(floor_tangent_eigenvalues<3>(copy, 0.02));
  EXPECT_EQ(copy, C);
  Tensor4<3> indefinite = tangent_with<3>(N, {10, 5, 4, 3, 2, -1}, 0);
  copy                  = indefinite;
  EXPECT_FALSE(floor_tangent_eigenvalues<3>(copy, 0.0));
  EXPECT_EQ(copy, indefinite);
  // nothing positive to scale a floor by: left to the caller
  Tensor4<3> negative = tangent_with<3>(N, {-1, -2, -3, -4, -5, -6}, 0);
  copy                = negative;
  EXPECT_FALSE(floor_tangent_eigenvalues<3>(copy, 0.02));
  EXPECT_EQ(copy, negative);
}

namespace
{
  /// A linear elastic point sigma = C : eps whose probes fail where strain(0, 0) > fail_above (an RVE
  /// that comes apart under extension), for the probing driver alone.
  struct LinearProbePoint
  {
    Tensor4<2> C{};
    double     fail_above = 1.0;
    Tensor4<2> affine{};

    PointAnswer<2> probe(const Tensor2<2> &strain) const
    {
      PointAnswer<2> a;
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 4; ++k)
          a.stress[i] += C[i * 4 + k] * strain[k];
      a.work = 10;
      if (strain[0] > fail_above)
        a.status = MaterialStatus::failed;
      return a;
    }
    Tensor4<2> affine_tangent() const { return affine; }
  };

  LinearProbePoint isotropic_point(double lambda, double mu)
  {
    LinearProbePoint p;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k)
          for (int l = 0; l < 2; ++l)
            p.C[index4<2>(i, j, k, l)] = lambda * (i == j) * (k == l) + mu * ((i == k) * (j == l) + (i == l) * (j == k));
    p.affine = p.C;
    for (double &c : p.affine)
      c *= 2.0;
    return p;
  }
} // namespace

TEST(ProbedTangent, RecoversALinearTangentCountsProbesAndFallsBack)
{
  // Forward: dim (dim + 1) / 2 = 3 probes; central: 6, and the forward/backward difference of a linear
  // response is round-off. A failed forward probe in xx is replaced by the backward one (one-sided, still
  // exact); probes that fail on both sides at h, h/8 and h/64 give the affine tangent.
  const LinearProbePoint point = isotropic_point(2e6, 1e6);
  const Tensor2<2>       strain{1e-3, 2e-4, 2e-4, -5e-4};
  const auto             stress = point.probe(strain).stress;
  auto close = [](const Tensor4<2> &A, const Tensor4<2> &B) { return relative_difference<2>(A, B) < 1e-9; };

  ProbeStatistics forward;
  EXPECT_TRUE(close(probed_tangent<2>(point, strain, stress, 1e-4, FiniteDifference::forward, 0.0, forward), point.C));
  EXPECT_EQ(forward.probes, 3);
  EXPECT_EQ(forward.work, 30);
  EXPECT_EQ(forward.one_sided, 0);

  ProbeStatistics central;
  EXPECT_TRUE(close(probed_tangent<2>(point, strain, stress, 1e-4, FiniteDifference::central, 0.0, central), point.C));
  EXPECT_EQ(central.probes, 6);
  EXPECT_LT(central.forward_backward, 1e-9);

  LinearProbePoint extension_fails = point;
  extension_fails.fail_above       = strain[0]; // every probe that extends xx fails
  ProbeStatistics one_sided;
  EXPECT_TRUE(close(probed_tangent<2>(extension_fails, strain, stress, 1e-4, FiniteDifference::forward, 0.0, one_sided),
                    point.C));
  EXPECT_EQ(one_sided.one_sided, 1);

  LinearProbePoint all_fail = point;
  all_fail.fail_above       = -1.0; // every probe fails
  ProbeStatistics affine;
  EXPECT_EQ(probed_tangent<2>(all_fail, strain, stress, 1e-4, FiniteDifference::forward, 0.0, affine), point.affine);
  EXPECT_EQ(affine.probes, 6); // h, h/8, h/64 on both sides of the first direction
  EXPECT_EQ(affine.one_sided, 1);
}

TEST(ProbedTangent, ProbesOnlyTheDirectionsTheStrainExcites)
{
  // Issue 25, 3: with an excitation threshold, a uniaxial strain probes xx alone (1 probe, not 3); the xx
  // column is the probed one, the xy and yy columns the affine tangent's. At zero strain nothing is known
  // of the macro problem yet: every direction is probed.
  const LinearProbePoint point = isotropic_point(2e6, 1e6);
  const Tensor2<2>       uniaxial{-1e-3, 0.0, 0.0, 1e-9}; // yy below 1e-3 of xx: not excited
  const auto             stress = point.probe(uniaxial).stress;
  ProbeStatistics        stats;
  const Tensor4<2>       C = probed_tangent<2>(point, uniaxial, stress, 1e-4, FiniteDifference::forward, 0.0, stats,
                                               Kinematics::small_strain, 1e-3);
  EXPECT_EQ(stats.probes, 1);
  EXPECT_EQ(stats.skipped, 2);
  for (int ij = 0; ij < 4; ++ij)
    {
      EXPECT_NEAR(C[ij * 4 + 0], point.C[ij * 4 + 0], 1e-9 * 2e6) << ij; // probed
      for (const int kl : {1, 2, 3})
        EXPECT_EQ(C[ij * 4 + kl], point.affine[ij * 4 + kl]) << ij << ' ' << kl;
    }
  ProbeStatistics all;
  const Tensor4<2> full = probed_tangent<2>(point, Tensor2<2>{}, Tensor2<2>{}, 1e-4, FiniteDifference::forward, 0.0,
                                            all, Kinematics::small_strain, 1e-3);
  EXPECT_EQ(all.probes, 3);
  EXPECT_EQ(all.skipped, 0);
  EXPECT_LT(relative_difference<2>(full, point.C), 1e-9);
  ProbeStatistics shear; // a shear of 2e-4 next to 1e-3 is excited at 1e-3, not at 0.5
  probed_tangent<2>(point, Tensor2<2>{1e-3, 2e-4, 2e-4, 0.0}, stress, 1e-4, FiniteDifference::forward, 0.0, shear,
                    Kinematics::small_strain, 0.5);
  EXPECT_EQ(shear.probes, 1);
}
