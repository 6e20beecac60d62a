// A material point's committed state as bytes: what moves it to another rank and what the checkpoints
// store (checkpoint.h). A fixed header (the point id, its committed strain and answer, the tangent probed
// there, its measured cost) followed by the point's own bytes (Point::save). Native layout and
// endianness: the bytes are read back by the same build.
#pragma once

#include <fe2dem/coupling/material.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace fe2dem::coupling
{
  template <int dim>
  struct PointStateRecord
  {
    MaterialPointId   id;
    Tensor2<dim>      committed_strain{};
    Tensor2<dim>      committed_stress{};
    MaterialStatus    committed_status = MaterialStatus::converged;
    double            committed_work   = 0;
    bool              tangent_valid    = false; ///< the tangent probed at the committed state travels with it
    Tensor2<dim>      tangent_strain{};
    Tensor4<dim>      tangent{};
    double            cost = 0; ///< the point's smoothed measured cost
    bool              quiet = false; ///< its last step was answered by its elastic network (point_pool.h)
    bool              apart = false; ///< its committed answer came apart (PointAnswer::apart)
    std::vector<char> point_bytes; ///< Point::save()
  };

  namespace internal
  {
    template <int dim>
    struct PointStateHeader
    {
      std::uint64_t cell;
      std::uint32_t q, flags; ///< flags: 1 = quiet, 2 = apart (0 in files written before them)
      std::uint64_t size;
      Tensor2<dim>  strain, stress;
      int           status, tangent_valid;
      double        work, cost;
      Tensor2<dim>  tangent_strain;
      Tensor4<dim>  tangent;
    };
  } // namespace internal

  template <int dim>
  std::vector<char> encode_point_state(const PointStateRecord<dim> &r)
  {
    internal::PointStateHeader<dim> h;
    std::memset(&h, 0, sizeof h); // no uninitialised padding in files
    h.cell           = r.id.cell;
    h.q              = r.id.q;
    h.size           = r.point_bytes.size();
    h.strain         = r.committed_strain;
    h.stress         = r.committed_stress;
    h.status         = static_cast<int>(r.committed_status);
    h.work           = r.committed_work;
    h.tangent_valid  = r.tangent_valid ? 1 : 0;
    h.tangent_strain = r.tangent_strain;
    h.tangent        = r.tangent;
    h.cost           = r.cost;
    h.flags          = (r.quiet ? 1u : 0u) | (r.apart ? 2u : 0u);
    std::vector<char> bytes;
    bytes.reserve(sizeof h + r.point_bytes.size());
    const char *header = reinterpret_cast<const char *>(&h);
    bytes.insert(bytes.end(), header, header + sizeof h);
    bytes.insert(bytes.end(), r.point_bytes.begin(), r.point_bytes.end());
    return bytes;
  }

  /// The state encoded at `at` in bytes; `next` (if given) is set to the position after it. Throws
  /// std::runtime_error for bytes too short for the header or for the point's bytes it announces.
  template <int dim>
  PointStateRecord<dim> decode_point_state(const std::vector<char> &bytes, std::size_t at = 0, std::size_t *next = nullptr)
  {
    internal::PointStateHeader<dim> h;
    if (at + sizeof h > bytes.size())
      throw std::runtime_error("a saved material point state ends early (corrupt?)");
    std::memcpy(&h, bytes.data() + at, sizeof h);
    at += sizeof h;
    if (at + h.size > bytes.size())
      throw std::runtime_error("a material point state ends early (corrupt?)");
    PointStateRecord<dim> r;
    r.id               = MaterialPointId{h.cell, h.q};
    r.committed_strain = h.strain;
    r.committed_stress = h.stress;
    r.committed_status = static_cast<MaterialStatus>(h.status);
    r.committed_work   = h.work;
    r.tangent_valid    = h.tangent_valid != 0;
    r.tangent_strain   = h.tangent_strain;
    r.tangent          = h.tangent;
    r.cost             = h.cost;
    r.quiet            = (h.flags & 1u) != 0;
    r.apart            = (h.flags & 2u) != 0;
    r.point_bytes.assign(bytes.begin() + at, bytes.begin() + at + h.size);
    if (next)
      *next = at + h.size;
    return r;
  }
} // namespace fe2dem::coupling
