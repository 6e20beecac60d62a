// The one collective exchange of the pool: every rank sends a bucket of plain records to every rank.
#pragma once

#include <mpi.h>

#include <type_traits>
#include <vector>

namespace fe2dem::coupling
{
  namespace detail
  {
    /// Sends buckets[r] to rank r and returns what every rank sent here, in rank order, with the
    /// number of items from each rank. Collective.
    template <typename T>
    std::vector<T> exchange(MPI_Comm comm, const std::vector<std::vector<T>> &buckets, std::vector<int> &received_counts)
    {
      static_assert(std::is_trivially_copyable_v<T>);
      const int n_ranks = static_cast<int>(buckets.size());
      std::vector<int> send_bytes(n_ranks), recv_bytes(n_ranks), send_offsets(n_ranks), recv_offsets(n_ranks);
      std::vector<char> send;
      for (int r = 0; r < n_ranks; ++r)
        {
          send_offsets[r] = static_cast<int>(send.size());
          send_bytes[r]   = static_cast<int>(buckets[r].size() * sizeof(T));
          const char *p   = reinterpret_cast<const char *>(buckets[r].data());
          send.insert(send.end(), p, p + send_bytes[r]);
        }
      MPI_Alltoall(send_bytes.data(), 1, MPI_INT, recv_bytes.data(), 1, MPI_INT, comm);
      int total = 0;
      for (int r = 0; r < n_ranks; ++r)
        {
          recv_offsets[r] = total;
          total += recv_bytes[r];
        }
      std::vector<T> received(total / sizeof(T));
      MPI_Alltoallv(send.data(), send_bytes.data(), send_offsets.data(), MPI_BYTE, received.data(), recv_bytes.data(),
                    recv_offsets.data(), MPI_BYTE, comm);
      received_counts.resize(n_ranks);
      for (int r = 0; r < n_ranks; ++r)
        received_counts[r] = recv_bytes[r] / static_cast<int>(sizeof(T));
      return received;
    }
  } // namespace detail
} // namespace fe2dem::coupling
