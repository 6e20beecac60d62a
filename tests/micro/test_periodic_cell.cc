#include <fe2dem/micro/periodic_cell.h>

#include <gtest/gtest.h>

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
