// The leapfrog's linearized stability limit (time_step_limit.h). Central differences on
// M q'' + C q' + K q = 0 are stable for dt < 2/omega (sqrt(1 + zeta^2) - zeta) in every mode (Belytschko,
// Liu & Moran 2000, eq. 6.3.14), with zeta its modal damping ratio. K = sum_c B_c^T diag(k_n, k_t, k_r) B_c, B_c the contact's
// relative normal, tangential (at the contact point, arms r - overlap/2 as the force pass) and rolling
// motions in the dofs of its two particles.
#include <fe2dem/micro/time_step_limit.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fe2dem::micro
{
  template <int dim, class Law>
  double linearized_critical_time_step(const DemSystem<dim, Law> &s)
  {
    constexpr int         nr = dim == 3 ? 3 : 1, nd = dim + nr;
    const auto           &p  = s.particles();
    const auto           &law = s.law_parameters();
    const std::size_t     N  = p.size();
    Eigen::MatrixXd       K  = Eigen::MatrixXd::Zero(nd * N, nd * N), C = K;
    const auto            offsets = s.cell().image_offsets();
    const auto           &pairs   = s.pairs();
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        const uint32_t i = pairs.i[c], j = pairs.j[c];
        const Vec<dim> l = p.x[j] - p.x[i] + offsets[pairs.image[c]];
        const double   sumr = p.radius[i] + p.radius[j], dist = l.norm();
        if (dist >= sumr)
          continue;
        const double   overlap = sumr - dist, r_eff = p.radius[i] * p.radius[j] / sumr;
        const Vec<dim> n  = l / dist;
        const double   kn = Law::normal_stiffness(law, r_eff, overlap);
        const double   kt = Law::has_tangential(law) ? Law::tangential_stiffness(law, r_eff, overlap) : 0.0;
        const double   kr = Law::has_rolling(law) ? law.rolling.k_r(kn, r_eff) : 0.0;
        const double   ai = p.radius[i] - 0.5 * overlap, aj = p.radius[j] - 0.5 * overlap;
        // rows: relative motions at the contact (normal, tangential, rolling), columns: the dofs of i, j
        const int      nt = dim == 3 ? 3 : 1;
        Eigen::MatrixXd B = Eigen::MatrixXd::Zero(1 + 2 * nt, 2 * nd);
        Eigen::VectorXd D(1 + 2 * nt);
        B.block(0, 0, 1, dim) = -n.transpose(), B.block(0, nd, 1, dim) = n.transpose();
        D[0] = kn;
        if constexpr (dim == 2)
          {
            const Vec<2> t(-n[1], n[0]);
            B.block(1, 0, 1, 2) = -t.transpose(), B(1, 2) = -ai, B.block(1, nd, 1, 2) = t.transpose(), B(1, nd + 2) = -aj;
            B(2, 2) = -1, B(2, nd + 2) = 1;
          }
        else
          {
            const Mat<3> Pt = Mat<3>::Identity() - n * n.transpose();
            Mat<3>       nx;
            nx << 0, -n[2], n[1], n[2], 0, -n[0], -n[1], n[0], 0;
            B.block(1, 0, 3, 3) = -Pt, B.block(1, 3, 3, 3) = ai * nx, B.block(1, nd, 3, 3) = Pt, B.block(1, nd + 3, 3, 3) = aj * nx;
            B.block(4, 3, 3, 3) = -Pt, B.block(4, nd + 3, 3, 3) = Pt;
          }
        D.segment(1, nt).setConstant(kt), D.segment(1 + nt, nt).setConstant(kr);
        const Eigen::MatrixXd Kc = B.transpose() * D.asDiagonal() * B;
        // the normal dashpot c_n = 2 beta sqrt(m* k_n) (contact_law.h)
        const double cn = 2.0 * law.damping_ratio * std::sqrt(kn * p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]));
        const Eigen::MatrixXd Cc = cn * B.row(0).transpose() * B.row(0);
        const std::size_t     at[2] = {nd * i, nd * j};
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 2; ++b)
            {
              K.block(at[a], at[b], nd, nd) += Kc.block(nd * a, nd * b, nd, nd);
              C.block(at[a], at[b], nd, nd) += Cc.block(nd * a, nd * b, nd, nd);
            }
      }
    Eigen::VectorXd scale(nd * N);
    for (std::size_t i = 0; i < N; ++i)
      for (int a = 0; a < nd; ++a)
        scale[nd * i + a] = std::sqrt(a < dim ? p.inv_mass[i] : p.inv_inertia[i]);
    if (N == 0)
      return std::numeric_limits<double>::infinity();
    const Eigen::MatrixXd A  = scale.asDiagonal() * K * scale.asDiagonal();
    const Eigen::MatrixXd Cs = scale.asDiagonal() * C * scale.asDiagonal();
    // every mode with its modal damping zeta = v^T C~ v / (2 omega) (the dashpots couple modes a little)
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
    double critical = std::numeric_limits<double>::infinity();
    for (Eigen::Index m = 0; m < A.rows(); ++m)
      if (const double omega2 = eig.eigenvalues()[m]; omega2 > 1e-12 * eig.eigenvalues().maxCoeff())
        {
          const double zeta = eig.eigenvectors().col(m).dot(Cs * eig.eigenvectors().col(m)) / (2.0 * std::sqrt(omega2));
          critical = std::min(critical, 2.0 / std::sqrt(omega2) * (std::sqrt(1.0 + zeta * zeta) - zeta));
        }
    return critical;
  }


#define FE2DEM_INSTANTIATE(dim, Law) template double linearized_critical_time_step(const DemSystem<dim, Law> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
