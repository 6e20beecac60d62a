// The fe2dem text packing format (version 1), read and written:
//
//   # any number of comment lines starting with '#'
//   fe2dem packing 1
//   dim 3
//   cell                       followed by dim lines, one cell vector a_k per line (columns of H)
//   0.02 0 0
//   0 0.02 0
//   0 0 0.02
//   particles 2                followed by one line per particle: real position (dim numbers), radius
//   0.005 0.005 0.005 0.001
//   0.0072 0.005 0.005 0.0011
//
// Lengths in metres. A file is rejected with its line number and the reason: wrong header or column
// count, radius <= 0, a particle outside the cell, or two particles overlapping by more than the
// tolerance (overlap / R*).
#pragma once

#include <fe2dem/micro/packing.h>

#include <string>

namespace fe2dem::micro
{
  template <int dim>
  void write_packing(const std::string &path, const Packing<dim> &packing);

  template <int dim>
  Packing<dim> read_packing(const std::string &path, double overlap_tolerance = 0.05);
} // namespace fe2dem::micro
