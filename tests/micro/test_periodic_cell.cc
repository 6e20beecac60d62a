// Periodic cell and contact detection against hand results and an all-pairs search.
#include "test_helpers.h"

#include <fe2dem/micro/neighbor_list.h>

#include <gtest/gtest.h>

#include <iostream>
#include <random>

using namespace fe2dem::micro;

TEST(PeriodicCell, WidthsOfShearedSquare)
{
  // H = [[1, g],[0, 1]]: the width across the sheared vector a_1 = (g, 1) is 1/sqrt(1 + g^2).
  Mat<2> H;
  H << 1, 1, 0, 1;
  PeriodicCell<2> cell(H);
  const Vec<2>    w = cell.perpendicular_widths();
  EXPECT_NEAR(w[0], 1.0 / std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(w[1], 1.0, 1e-14);
}

TEST(PeriodicCell, MinimumImageInStronglyShearedCell)
{
  // In a cell sheared by g = 3 the nearest image is not the rounded reduced difference: compare with
  // an exhaustive search over images |n_k| <= 6.
  Mat<2> H;
  H << 1, 3, 0, 1;
  PeriodicCell<2> cell(H);
  Random          rng(7);
  for (int trial = 0; trial < 2000; ++trial)
    {
      const Vec<2> ds(rng.uniform(-2, 2), rng.uniform(-2, 2));
      double       best = 1e300;
      for (int a = -6; a <= 6; ++a)
        for (int b = -6; b <= 6; ++b)
          best = std::min(best, (H * (ds + Vec<2>(a, b))).norm());
      EXPECT_NEAR(cell.minimum_image(ds).norm(), best, 1e-12) << "trial " << trial;
    }
}

TEST(PeriodicCell, RejectsInvertedCell)
{
  Mat<3> H = Mat<3>::Identity();
  H(2, 2)  = -1.0;
  EXPECT_THROW(PeriodicCell<3> cell(H), InputError);
}

namespace
{
  template <int dim>
  void compare_with_brute_force(const Mat<dim> &H, std::size_t n, double r_min, double r_max, uint64_t seed)
  {
    PeriodicCell<dim>     cell(H);
    Random                rng(seed);
    std::vector<Vec<dim>> s(n);
    std::vector<double>   r(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        for (int k = 0; k < dim; ++k)
          s[i][k] = rng.uniform();
        r[i] = rng.uniform(r_min, r_max);
      }
    const double skin = 0.3 * r_min;
    PairList     fast, slow;
    LinkedCells<dim>(cell, 2.0 * r_max + skin).build_pairs(cell, s, r, skin, fast);
    brute_force_pairs(cell, s, r, skin, slow);
    ASSERT_GT(slow.size(), n / 2) << "the configuration should be dense enough to test something";
    ASSERT_EQ(fast.size(), slow.size());
    for (std::size_t c = 0; c < fast.size(); ++c)
      {
        ASSERT_EQ(fast.i[c], slow.i[c]) << c;
        ASSERT_EQ(fast.j[c], slow.j[c]) << c;
        ASSERT_EQ(fast.image[c], slow.image[c]) << c;
      }
  }
} // namespace

TEST(LinkedCells, EqualsAllPairsInShearedCells2D)
{
  // simple shear of 45 degrees (g = 1) and 63 degrees (g = 2), and a general triclinic cell
  for (const double g : {0.0, 1.0, 2.0})
    {
      Mat<2> H;
      H << 0.05, g * 0.05, 0.0, 0.05;
      compare_with_brute_force<2>(H, 400, 0.4e-3, 1.0e-3, 11 + static_cast<uint64_t>(g));
    }
  Mat<2> H;
  H << 0.04, 0.03, -0.01, 0.05;
  compare_with_brute_force<2>(H, 400, 0.4e-3, 1.0e-3, 5);
}

TEST(LinkedCells, EqualsAllPairsInShearedCells3D)
{
  for (const double g : {0.0, 1.0, 1.5})
    {
      Mat<3> H = 0.03 * Mat<3>::Identity();
      H(0, 1)  = g * 0.03;
      H(1, 2)  = 0.5 * g * 0.03;
      compare_with_brute_force<3>(H, 1500, 0.9e-3, 1.1e-3, 21 + static_cast<uint64_t>(g));
    }
}

TEST(LinkedCells, SmallCellsWithFewerThanThreeBinsKeepEveryImage)
{
  // cells only one or two bins wide: one neighbour bin is reached through several images
  Mat<3> H = Mat<3>::Identity() * 5.5e-3;
  H(0, 1)  = 2e-3;
  compare_with_brute_force<3>(H, 40, 0.9e-3, 1.1e-3, 3);
  Mat<2> H2;
  H2 << 3.0e-3, 1.0e-3, 0.0, 7e-3;
  compare_with_brute_force<2>(H2, 12, 0.6e-3, 0.7e-3, 4);
}

TEST(LinkedCells, RefusesACellThinnerThanTheCutoff)
{
  Mat<2> H;
  H << 1e-3, 0, 0, 1e-2;
  try
    {
      LinkedCells<2> grid(PeriodicCell<2>(H), 2.5e-3);
      FAIL();
    }
  catch (const SimulationError &e)
    {
      EXPECT_NE(std::string(e.what()).find("too thin"), std::string::npos);
    }
}

TEST(PeriodicCell, ARestoredCellHasTheVolumeItHadBitwise)
{
  // Cells moved along a prescribed path (H = F H0) or by their matrix (the servo's), restored from
  // (H0, F, H) as states are loaded: the restore went through F' = H H0^-1 and took det(F' H0) for the
  // volume, which is not det(F H0) in the last bits, so a moved RVE's packing fraction changed
  // (fe2dem_restart.sh's rebalancing check, once history.csv held round-trip digits).
  std::mt19937_64                        rng(5);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int k = 0; k < 200; ++k)
    {
      Mat<3> H0, F;
      H0 << 1 + u(rng), u(rng), u(rng), u(rng), 1 + u(rng), u(rng), u(rng), u(rng), 1 + u(rng);
      F = Mat<3>::Identity();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          F(a, b) += 0.01 * u(rng);
      PeriodicCell<3> by_path(H0), by_matrix(H0);
      by_path.set_deformation(F);
      by_matrix.set_matrix(F * H0);
      for (const auto *cell : {&by_path, &by_matrix})
        {
          PeriodicCell<3> restored(Mat<3>::Identity());
          restored.restore(cell->reference_matrix(), cell->deformation(), cell->matrix());
          ASSERT_EQ(restored.volume(), cell->volume()) << "cell " << k;
          ASSERT_EQ(restored.matrix(), cell->matrix()) << "cell " << k;
          ASSERT_EQ(restored.inverse(), cell->inverse()) << "cell " << k;
        }
    }
}
