// The collective exchanges of the pool: every rank sends a bucket of plain records to every rank; one
// rank's error made every rank's, so that no rank waits in a collective for another that gave up.
#pragma once

#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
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

    /// Collective: the message of the lowest rank whose message is not empty (empty on every rank if none).
    inline std::string first_message(MPI_Comm comm, const std::string &local)
    {
      int rank = 0, n_ranks = 1;
      MPI_Comm_rank(comm, &rank);
      MPI_Comm_size(comm, &n_ranks);
      int mine = local.empty() ? n_ranks : rank, first = n_ranks;
      MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
      if (first == n_ranks)
        return {};
      unsigned long long size = local.size();
      MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, first, comm);
      std::string message = rank == first ? local : std::string(size, ' ');
      MPI_Bcast(message.data(), static_cast<int>(size), MPI_CHAR, first, comm);
      return message;
    }
  } // namespace detail

  /// For an error that escaped on this rank. Waits up to `seconds` for every rank of `verdict` (a
  /// communicator used for nothing else, duplicated while all ranks were well) to have one too: then the
  /// lowest rank's message (code in front) is returned on every rank and the run ends normally. If the
  /// others do not come, they wait for this rank in a collective of the solver: the message is printed
  /// here with the rank, and MPI_Abort ends every rank with `code` (issue 28, 4).
  inline std::pair<int, std::string> every_rank_error(MPI_Comm verdict, int code, const std::string &message,
                                                      double seconds = 10)
  {
    int n_ranks = 1, rank = 0;
    MPI_Comm_size(verdict, &n_ranks);
    MPI_Comm_rank(verdict, &rank);
    if (n_ranks == 1)
      return {code, message};
    MPI_Request request;
    MPI_Ibarrier(verdict, &request);
    int        arrived = 0;
    const auto until   = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (MPI_Test(&request, &arrived, MPI_STATUS_IGNORE), !arrived && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!arrived)
      {
        std::fprintf(stderr, "%s\n(raised on rank %d only: the other ranks are stopped by MPI_Abort, exit code %d)\n",
                     message.c_str(), rank, code);
        std::fflush(stderr);
        std::fflush(stdout);
        MPI_Abort(verdict, code);
      }
    const std::string first = detail::first_message(verdict, std::to_string(code) + ' ' + message);
    const auto        space = first.find(' ');
    return {std::stoi(first.substr(0, space)), first.substr(space + 1)};
  }
} // namespace fe2dem::coupling
