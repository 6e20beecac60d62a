// Periodic cell: H has the cell vectors as columns, positions live in reduced coordinates s, x = H s.
#pragma once

#include <fe2dem/micro/types.h>

#include <Eigen/LU>

#include <array>
#include <cmath>
#include <vector>

namespace fe2dem::micro
{
  /// Image shifts n in {-1,0,1}^dim, encoded as code = sum_k (n_k + 1) 3^k.
  template <int dim>
  struct ImageCode
  {
    static constexpr int n_codes = dim == 2 ? 9 : 27;
    static constexpr int zero    = (n_codes - 1) / 2;
    static int encode(const Eigen::Matrix<int, dim, 1> &n)
    {
      int code = 0, base = 1;
      for (int k = 0; k < dim; ++k, base *= 3)
        code += (n[k] + 1) * base;
      return code;
    }
    static Eigen::Matrix<int, dim, 1> decode(int code)
    {
      Eigen::Matrix<int, dim, 1> n;
      for (int k = 0; k < dim; ++k, code /= 3)
        n[k] = code % 3 - 1;
      return n;
    }
    static bool in_range(const Eigen::Matrix<int, dim, 1> &n)
    {
      for (int k = 0; k < dim; ++k)
        if (n[k] < -1 || n[k] > 1)
          return false;
      return true;
    }
    static int negate(int code) { return n_codes - 1 - code; }
  };

  template <int dim>
  class PeriodicCell
  {
  public:
    PeriodicCell() : PeriodicCell(Mat<dim>::Identity()) {}
    explicit PeriodicCell(const Mat<dim> &reference_matrix) { reset_reference(reference_matrix); }

    /// Makes H0 = H the reference (F = I), e.g. after preparation.
    void reset_reference(const Mat<dim> &reference_matrix);

    /// H = F H0, evaluated from the deformation path (lecture, "Strain and stress-control – boundary
    /// motion": a' = F a), never accumulated, so a prescribed path is followed to round-off.
    void set_deformation(const Mat<dim> &F);
    /// Sets H directly (servo control: H' = (I + eps_dot dt) H, lecture), F = H H0^{-1}.
    void set_matrix(const Mat<dim> &H);

    /// Restores a saved cell exactly (reference, deformation and matrix as they were).
    void restore(const Mat<dim> &reference, const Mat<dim> &deformation, const Mat<dim> &H)
    {
      reset_reference(reference);
      set_matrix(H);
      F_ = deformation;
    }

    const Mat<dim> &matrix() const { return H_; }
    const Mat<dim> &inverse() const { return H_inv_; }
    const Mat<dim> &reference_matrix() const { return H0_; }
    const Mat<dim> &deformation() const { return F_; }
    double          volume() const { return volume_; }

    /// Small-strain tensor of the cell relative to the reference: sym(F) - I.
    Mat<dim> small_strain() const { return 0.5 * (F_ + F_.transpose()) - Mat<dim>::Identity(); }

    /// Distance between the lattice planes spanned by all cell vectors but a_k: V / |cofactor_k|,
    /// equal to 1 / |row k of H^{-1}|.
    Vec<dim> perpendicular_widths() const;

    Vec<dim> to_real(const Vec<dim> &s) const { return H_ * s; }
    Vec<dim> to_reduced(const Vec<dim> &x) const { return H_inv_ * x; }

    /// Real-space offsets H n of the 3^dim image shifts, indexed by ImageCode.
    std::array<Vec<dim>, ImageCode<dim>::n_codes> image_offsets() const;

    /// Shortest real-space vector among all periodic images of the reduced difference ds, for any cell
    /// shape: after rounding, every candidate image with |ds_k + n_k| <= d0 / w_k is tested.
    Vec<dim> minimum_image(const Vec<dim> &ds) const;

    /// Every periodic image l = H (ds + n) with |l| < cutoff (exact for any cell shape).
    template <class Visitor>
    void for_each_image_within(const Vec<dim> &ds, double cutoff, Visitor &&visit) const;

  private:
    /// volume_ and H_inv_ from H_, by one piece of code for every way H_ is set, so that a restored
    /// cell has them bitwise as they were (no inline copy contracts the arithmetic otherwise).
    void derive_from_matrix();
    Mat<dim> H0_, F_, H_, H_inv_;
    double   volume_ = 1.0;
  };

  template <int dim>
  template <class Visitor>
  void PeriodicCell<dim>::for_each_image_within(const Vec<dim> &ds, double cutoff, Visitor &&visit) const
  {
    // |l| < c implies |s_k| = |row_k(H^{-1}) . l| < c / w_k.
    const Vec<dim> w = perpendicular_widths();
    Eigen::Matrix<int, dim, 1> lo, hi, n;
    for (int k = 0; k < dim; ++k)
      {
        lo[k] = static_cast<int>(std::ceil(-cutoff / w[k] - ds[k]));
        hi[k] = static_cast<int>(std::floor(cutoff / w[k] - ds[k]));
      }
    n = lo;
    while (true)
      {
        if ((lo.array() <= hi.array()).all())
          {
            const Vec<dim> l = H_ * (ds + n.template cast<double>());
            if (l.squaredNorm() < cutoff * cutoff)
              visit(l, n);
          }
        int k = 0;
        for (; k < dim; ++k)
          {
            if (++n[k] <= hi[k])
              break;
            n[k] = lo[k];
          }
        if (k == dim)
          break;
      }
  }
} // namespace fe2dem::micro
