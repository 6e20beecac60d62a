// Strain paths read from a table, for fe2dem-rve's strain-path program.
#pragma once

#include <fe2dem/micro/types.h>

#include <istream>
#include <string>
#include <vector>

namespace fe2dem::micro
{
  /// One row per increment: the dim x dim components of the total strain from the prepared state,
  /// row by row (xx, xy, yx, yy in 2D), separated by commas or blanks. '#' starts a comment; a first
  /// line that is not numeric is a header. Throws InputError naming the source and line.
  template <int dim>
  std::vector<Mat<dim>> read_strain_path(std::istream &in, const std::string &source);

  /// The same from a file; throws InputError if it cannot be opened.
  template <int dim>
  std::vector<Mat<dim>> read_strain_path_file(const std::string &path);

  /// A table of full deformation gradients F (H = F H0; not symmetrised), one row per increment in the
  /// layout of the strain table; each row finite with det F > 0.
  template <int dim>
  std::vector<Mat<dim>> read_deformation_path(std::istream &in, const std::string &source);
  template <int dim>
  std::vector<Mat<dim>> read_deformation_path_file(const std::string &path);
} // namespace fe2dem::micro
