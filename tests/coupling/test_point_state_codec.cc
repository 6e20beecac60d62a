// The bytes of a material point's committed state (coupling/point_state_codec.h): what moves points
// between ranks and what checkpoints store.
#include <fe2dem/coupling/point_state_codec.h>

#include <gtest/gtest.h>

using namespace fe2dem::coupling;

namespace
{
  PointStateRecord<3> sample(std::uint64_t cell, std::size_t n_bytes)
  {
    PointStateRecord<3> r;
    r.id = {cell, 5};
    for (int k = 0; k < 9; ++k)
      r.committed_strain[k] = 1e-3 * (k + 1), r.committed_stress[k] = -1e5 * (k + 2), r.tangent_strain[k] = 0.5 * k;
    for (int k = 0; k < 81; ++k)
      r.tangent[k] = 1e7 + k;
    r.committed_status = MaterialStatus::not_converged;
    r.committed_work   = 4321;
    r.tangent_valid    = true;
    r.cost             = 0.125;
    r.apart            = cell % 2 == 1; // one record apart, one not
    r.quiet            = true;
    for (std::size_t k = 0; k < n_bytes; ++k)
      r.point_bytes.push_back(static_cast<char>(k * 7));
    return r;
  }

  void expect_equal(const PointStateRecord<3> &a, const PointStateRecord<3> &b)
  {
    EXPECT_TRUE(a.id == b.id);
    EXPECT_EQ(a.committed_strain, b.committed_strain);
    EXPECT_EQ(a.committed_stress, b.committed_stress);
    EXPECT_EQ(a.committed_status, b.committed_status);
    EXPECT_EQ(a.committed_work, b.committed_work);
    EXPECT_EQ(a.tangent_valid, b.tangent_valid);
    EXPECT_EQ(a.tangent_strain, b.tangent_strain);
    EXPECT_EQ(a.tangent, b.tangent);
    EXPECT_EQ(a.cost, b.cost);
    EXPECT_EQ(a.quiet, b.quiet);
    EXPECT_EQ(a.apart, b.apart);
    EXPECT_EQ(a.point_bytes, b.point_bytes);
  }
} // namespace

TEST(PointStateCodec, RecordsRoundTripBitForBitOneAfterAnother)
{
  // Two records in one buffer, as a migration sends them: each read back bit for bit, the second
  // found where the first ends.
  const auto        a = sample(11, 37), b = sample(12, 0);
  std::vector<char> bytes = encode_point_state<3>(a);
  const auto        second = encode_point_state<3>(b);
  bytes.insert(bytes.end(), second.begin(), second.end());
  std::size_t at = 0;
  expect_equal(decode_point_state<3>(bytes, at, &at), a);
  expect_equal(decode_point_state<3>(bytes, at, &at), b);
  EXPECT_EQ(at, bytes.size());
}

TEST(PointStateCodec, TruncatedBytesAreRefused)
{
  const auto bytes = encode_point_state<3>(sample(3, 100));
  for (std::size_t keep : {std::size_t(0), std::size_t(5), bytes.size() - 100, bytes.size() - 1})
    EXPECT_THROW(decode_point_state<3>(std::vector<char>(bytes.begin(), bytes.begin() + keep)), std::runtime_error)
      << "kept " << keep << " of " << bytes.size() << " bytes";
  EXPECT_NO_THROW(decode_point_state<3>(bytes));
}
