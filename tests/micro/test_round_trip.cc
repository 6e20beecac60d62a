// Numbers written to the CSV outputs read back bitwise (base::round_trip; issue 27, 4).
#include <fe2dem/base/errors.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>

TEST(RoundTrip, EveryDoubleReadsBackBitwise)
{
  std::mt19937_64 rng(27);
  std::vector<double> values = {0.0, -0.0, 0.1, 1.0 / 3.0, 1e-310, std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::min(), std::numeric_limits<double>::denorm_min()};
  for (int k = 0; k < 100000; ++k)
    {
      std::uint64_t bits = rng();
      double        x;
      std::memcpy(&x, &bits, sizeof x);
      if (std::isfinite(x))
        values.push_back(x);
    }
  std::size_t rewritten = 0;
  for (const double x : values)
    {
      std::ostringstream s;
      s << fe2dem::base::round_trip(x);
      const double back = std::strtod(s.str().c_str(), nullptr);
      ASSERT_EQ(std::memcmp(&back, &x, sizeof x), 0) << s.str();
      rewritten += s.str() != fe2dem::base::round_trip_string(back) ? 1 : 0;
    }
  EXPECT_EQ(rewritten, 0u); // writing a value read back gives the same text
  std::ostringstream short_one;
  short_one << fe2dem::base::round_trip(0.1);
  EXPECT_EQ(short_one.str(), "0.1"); // the fewest digits, not 17
}
