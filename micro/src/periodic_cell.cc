#include <fe2dem/micro/periodic_cell.h>

#include <limits>
#include <sstream>

namespace fe2dem::micro
{
  template <int dim>
  void PeriodicCell<dim>::reset_reference(const Mat<dim> &reference_matrix)
  {
    const double det = reference_matrix.determinant();
    if (!(det > 0.0) || !std::isfinite(det))
      throw InputError("periodic cell: the cell vectors must be right-handed and linearly independent "
                       "(det H = " + std::to_string(det) + ")");
    H0_ = reference_matrix;
    set_deformation(Mat<dim>::Identity());
  }

  template <int dim>
  void PeriodicCell<dim>::set_deformation(const Mat<dim> &F)
  {
    F_ = F;
    H_ = F * H0_;
    derive_from_matrix();
  }

  template <int dim>
  __attribute__((noinline)) void PeriodicCell<dim>::derive_from_matrix()
  {
    const double volume = H_.determinant();
    if (!(volume > 0.0) || !std::isfinite(volume))
      throw SimulationError("periodic cell collapsed or inverted (det H = " + std::to_string(volume) + ")");
    volume_ = volume;
    H_inv_  = H_.inverse();
  }

  template <int dim>
  void PeriodicCell<dim>::set_matrix(const Mat<dim> &H)
  {
    F_ = H * H0_.inverse();
    H_ = H; // the given matrix bit for bit, and what is derived from it as set_deformation derives it
    derive_from_matrix();
  }

  template <int dim>
  Vec<dim> PeriodicCell<dim>::perpendicular_widths() const
  {
    Vec<dim> w;
    for (int k = 0; k < dim; ++k)
      w[k] = 1.0 / H_inv_.row(k).norm();
    return w;
  }

  template <int dim>
  std::array<Vec<dim>, ImageCode<dim>::n_codes> PeriodicCell<dim>::image_offsets() const
  {
    std::array<Vec<dim>, ImageCode<dim>::n_codes> offsets;
    for (int c = 0; c < ImageCode<dim>::n_codes; ++c)
      offsets[c] = H_ * ImageCode<dim>::decode(c).template cast<double>();
    return offsets;
  }

  template <int dim>
  Vec<dim> PeriodicCell<dim>::minimum_image(const Vec<dim> &ds) const
  {
    Vec<dim> rounded = ds;
    for (int k = 0; k < dim; ++k)
      rounded[k] -= std::round(rounded[k]);
    Vec<dim> best    = H_ * rounded;
    double   best_sq = best.squaredNorm();
    for_each_image_within(rounded, std::sqrt(best_sq) * (1.0 + 1e-12) + std::numeric_limits<double>::min(),
                          [&](const Vec<dim> &l, const auto &) {
                            if (l.squaredNorm() < best_sq)
                              {
                                best    = l;
                                best_sq = l.squaredNorm();
                              }
                          });
    return best;
  }

  template class PeriodicCell<2>;
  template class PeriodicCell<3>;
} // namespace fe2dem::micro
