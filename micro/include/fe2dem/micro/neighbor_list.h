// Contact detection: linked cells in reduced coordinates sized from the perpendicular widths of the
// cell (exact for any cell shape), feeding a Verlet list with a skin (lecture, "Linked cell, Verlet").
#pragma once

#include <fe2dem/micro/periodic_cell.h>

#include <cstdint>
#include <vector>

namespace fe2dem::micro
{
  /// Sorted rows (i < j, image code): the potential contacts within r_i + r_j + skin.
  struct PairList
  {
    std::vector<uint32_t> i, j;
    std::vector<uint8_t>  image;
    std::size_t           size() const { return i.size(); }
    void                  clear() { i.clear(), j.clear(), image.clear(); }
  };

  template <int dim>
  class LinkedCells
  {
  public:
    /// Grid of n_k = floor(w_k / cutoff) cells along reduced axis k (at least 1). Two points closer than
    /// the cutoff differ by at most |ds_k| <= cutoff / w_k <= 1 / n_k, so the 3^dim stencil is exact.
    /// Throws SimulationError if a perpendicular width is below the cutoff.
    LinkedCells(const PeriodicCell<dim> &cell, double cutoff);

    /// Linear cell index of a wrapped reduced position.
    uint32_t cell_of(const Vec<dim> &s) const;
    uint32_t n_cells() const { return n_total_; }

    /// Order of the particles by the Morton (Z-order) key of their cell: memory order follows space.
    std::vector<uint32_t> spatial_order(const std::vector<Vec<dim>> &s) const;

    /// Every pair (i < j, image) with |x_j + H n - x_i| < r_i + r_j + skin. s must be wrapped into [0,1).
    void build_pairs(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &s, const std::vector<double> &radius,
                     double skin, PairList &pairs) const;

  private:
    Eigen::Matrix<int, dim, 1> n_;
    uint32_t                   n_total_;
    double                     cutoff_;
  };

  /// All-pairs reference search over every periodic image (tests only: O(N^2)).
  template <int dim>
  void brute_force_pairs(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &s,
                         const std::vector<double> &radius, double skin, PairList &pairs);
} // namespace fe2dem::micro
