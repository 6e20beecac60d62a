// The text packing format: round trip, and every rejection names the line and the reason.
#include <fe2dem/micro/packing_file.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

using namespace fe2dem::micro;

namespace
{
  /// A file of the running test's own (ctest runs the tests of this file in parallel processes).
  std::string write_text(const std::string &name, const std::string &text)
  {
    const std::string path =
      ::testing::TempDir() + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
    std::ofstream(path) << text;
    return path;
  }

  /// The InputError message of reading the text as a 3D packing.
  std::string rejection(const std::string &text)
  {
    const std::string path = write_text("bad_packing.txt", text);
    try
      {
        read_packing<3>(path);
      }
    catch (const InputError &e)
      {
        return e.what();
      }
    return "accepted";
  }

  const std::string header = "fe2dem packing 1\ndim 3\ncell\n0.01 0 0\n0 0.01 0\n0 0 0.01\n";
} // namespace

TEST(PackingFile, RoundTripInAShearedCell)
{
  Packing<3> gas = lattice_gas<3>(64, 0.9e-3, 1.1e-3, 0.2, 3);
  Mat<3>     F   = Mat<3>::Identity();
  F(0, 1)        = 0.7;
  PeriodicCell<3> sheared(F * gas.cell.matrix());
  for (auto &x : gas.x)
    x = F * x; // affine map keeps the particles inside and apart
  gas.cell = sheared;
  const std::string path = ::testing::TempDir() + "packing3.txt";
  write_packing(path, gas);
  const Packing<3> back = read_packing<3>(path);
  ASSERT_EQ(back.x.size(), gas.x.size());
  EXPECT_EQ(back.cell.matrix(), gas.cell.matrix()); // 17 digits: bit for bit
  for (std::size_t i = 0; i < gas.x.size(); ++i)
    {
      EXPECT_EQ(back.x[i], gas.x[i]);
      EXPECT_EQ(back.radius[i], gas.radius[i]);
    }
}

TEST(PackingFile, RoundTrip2D)
{
  const Packing<2>  gas  = lattice_gas<2>(30, 0.9e-3, 1.1e-3, 0.3, 4, 2e-3);
  const std::string path = ::testing::TempDir() + "packing2.txt";
  write_packing(path, gas);
  EXPECT_EQ(read_packing<2>(path).x.size(), 30u);
  std::ifstream     in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(rejection(text).find("the file is 2D, the run is 3D"), std::string::npos);
}

TEST(PackingFile, RejectionsNameTheLineAndTheReason)
{
  EXPECT_NE(rejection("fe2dem packing 2\n").find(":1: format version 2"), std::string::npos);
  EXPECT_NE(rejection("hello\n").find(":1: expected the header"), std::string::npos);
  EXPECT_NE(rejection(header + "particles 1\n0.005 0.005 0.005 -0.001\n").find(":8: radius -0.001 is not positive"),
            std::string::npos);
  EXPECT_NE(rejection(header + "particles 1\n0.005 0.005 0.001\n").find(":8: a particle line needs 4 columns"),
            std::string::npos);
  EXPECT_NE(rejection(header + "particles 1\n0.005 0.015 0.005 0.001\n").find(":8: particle outside the cell"),
            std::string::npos);
  EXPECT_NE(rejection(header + "particles 1\n0.005 zero 0.005 0.001\n").find(":8: 'zero' is not a finite number"),
            std::string::npos);
  EXPECT_NE(rejection(header + "# comment\nparticles 2\n0.005 0.005 0.005 0.001\n0.0065 0.005 0.005 0.001\n")
              .find(":10: particles on lines 9 and 10 overlap by 1 R*"),
            std::string::npos);
  // across the periodic boundary too
  EXPECT_NE(rejection(header + "particles 2\n0.0005 0.005 0.005 0.001\n0.0095 0.005 0.005 0.001\n").find("overlap"),
            std::string::npos);
  EXPECT_NE(rejection(header + "particles 3\n0.005 0.005 0.005 0.001\n").find("file ends after 1 of 3"),
            std::string::npos);
  // a count of 1e15 is a claim, not an allocation (it was std::bad_alloc; issue 28, 8)
  EXPECT_NE(rejection(header + "particles 1e15\n0.005 0.005 0.005 0.001\n").find("file ends after 1 of 1000000000000000"),
            std::string::npos);
  EXPECT_EQ(rejection(header + "particles 2\n0.005 0.005 0.005 0.001\n0.00701 0.005 0.005 0.001\n"), "accepted");
  EXPECT_NE(rejection("fe2dem packing 1\ndim 3\ncell\n0.01 0 0\n0 0.01 0\n0 0 -0.01\n").find(":6: periodic cell"),
            std::string::npos);
}

TEST(RadiusDistribution, LognormalMedianAndTruncation)
{
  RadiusDistribution d;
  d.kind = RadiusDistribution::lognormal, d.median = 1e-3, d.sigma = 0.2, d.r_min = 0.5e-3, d.r_max = 1.3e-3;
  std::vector<double> r = draw_radii(20001, d, 5);
  for (double v : r)
    ASSERT_TRUE(v >= d.r_min && v <= d.r_max);
  std::nth_element(r.begin(), r.begin() + 10000, r.end());
  // the median of the truncated lognormal: Phi(z_m) = (Phi(a) + Phi(b)) / 2 with a, b the bounds of
  // ln(r / median) / sigma (here z_m = -0.119, r = 0.9765 mm); the sample median is within ~0.3 %
  auto       Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  const double a = std::log(d.r_min / d.median) / d.sigma, b = std::log(d.r_max / d.median) / d.sigma;
  double       lo = a, hi = b;
  for (int k = 0; k < 100; ++k)
    (Phi(0.5 * (lo + hi)) < 0.5 * (Phi(a) + Phi(b)) ? lo : hi) = 0.5 * (lo + hi);
  const double expected = d.median * std::exp(d.sigma * lo);
  EXPECT_NEAR(r[10000], expected, 0.006 * expected);
  EXPECT_EQ(draw_radii(50, d, 5), draw_radii(50, d, 5)); // reproducible from the seed
}

TEST(RadiusDistribution, ALognormalThatCannotBeSampledIsRefused)
{
  // bounds in mm with the median in m: no radius falls between them, and rejection sampling would not end
  RadiusDistribution d;
  d.kind = RadiusDistribution::lognormal, d.median = 1e-3, d.sigma = 0.2, d.r_min = 0.9, d.r_max = 1.1;
  try
    {
      draw_radii(10, d, 1);
      FAIL() << "accepted";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("minimum radius"), std::string::npos) << e.what();
    }
  d.sigma = 0.0; // a single radius outside the bounds
  d.r_min = 0.5e-3, d.r_max = 0.8e-3;
  EXPECT_THROW(draw_radii(10, d, 1), InputError);
  d.r_max = 1.2e-3; // inside: every radius is the median
  EXPECT_EQ(draw_radii(3, d, 1), (std::vector<double>(3, 1e-3)));
}

TEST(RadiusDistribution, ListIsRepeatedAndValidated)
{
  RadiusDistribution d;
  d.kind   = RadiusDistribution::list;
  d.values = {1e-3, 2e-3};
  EXPECT_EQ(draw_radii(5, d, 1), (std::vector<double>{1e-3, 2e-3, 1e-3, 2e-3, 1e-3}));
  d.values = {1e-3, -1.0};
  EXPECT_THROW(draw_radii(5, d, 1), InputError);
}
