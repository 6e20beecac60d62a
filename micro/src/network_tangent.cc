// The contact network's locked and relaxed tangents (network_tangent.h for the equations' sources).
#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/network_tangent.h>

#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

namespace fe2dem::micro
{
  namespace
  {
    constexpr int n_rot(int dim) { return dim == 2 ? 1 : 3; }

    /// X(a) b = a x b: the row [-a_y, a_x] in 2D (a scalar result), the cross-product matrix in 3D.
    template <int dim>
    Eigen::Matrix<double, n_rot(dim), dim> cross_matrix(const Vec<dim> &a)
    {
      Eigen::Matrix<double, n_rot(dim), dim> X;
      if constexpr (dim == 2)
        X << -a[1], a[0];
      else
        X << 0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0;
      return X;
    }

    /// The tangential force vector on j of a history (2D: the scalar along t = (-n_y, n_x)).
    inline Vec<2> tangential_vector(double h, const Vec<2> &n) { return {-h * n[1], h * n[0]}; }
    inline Vec<3> tangential_vector(const Vec<3> &h, const Vec<3> &) { return h; }

    /// One contact's linearization: the force on j, the torques on i and j, as linear maps of dl (the
    /// change of the branch vector), dw = a_i dtheta_i + a_j dtheta_j (the contact points' rotation) and
    /// dts = (dtheta_i + dtheta_j) / 2 (the twist of the contact frame, 3D).
    template <int dim>
    struct ContactJacobian
    {
      static constexpr int nr = n_rot(dim), rows = dim + 2 * nr;
      Eigen::Matrix<double, rows, dim> by_l;
      Eigen::Matrix<double, rows, nr>  by_w, by_twist;
      Vec<dim>                         force; ///< the force on j
    };

    /// d h of a sticking contact by dl, dw and dts: the tangential spring carried with the frame
    /// (projection -(h . dn) n, the twist (n . dts) n x h), plus -k_t P d(delta), d(delta) = dl - dw x n
    /// (the contact points' motion)
    template <int dim>
    std::tuple<Mat<dim>, Eigen::Matrix<double, dim, n_rot(dim)>, Eigen::Matrix<double, dim, n_rot(dim)>>
    sticking_jacobian(const Vec<dim> &l, const Vec<dim> &h, double kt)
    {
      constexpr int  nr = n_rot(dim);
      const double   d  = l.norm();
      const Vec<dim> n  = l / d;
      const Mat<dim> P  = Mat<dim>::Identity() - n * n.transpose();
      const auto     Xn = cross_matrix<dim>(n);
      Mat<dim>       A_l = -kt * P - n * h.transpose() * P / d;
      Eigen::Matrix<double, dim, nr> A_w = kt * Xn.transpose(); // -k_t P (-(dw x n)), dw x n = X(n)^T dw
      Eigen::Matrix<double, dim, nr> A_s = Eigen::Matrix<double, dim, nr>::Zero();
      if constexpr (dim == 3)
        A_s = (Xn * h) * n.transpose();
      return {A_l, A_w, A_s};
    }

    template <int dim>
    ContactJacobian<dim> contact_jacobian(const Vec<dim> &l, double fn, const Vec<dim> &h, double kn, double kt,
                                          double mu, bool sliding, double a_i, double a_j)
    {
      constexpr int nr = n_rot(dim);
      using Md         = Mat<dim>;
      const double   d = l.norm();
      const Vec<dim> n = l / d;
      const Md       P = Md::Identity() - n * n.transpose(); // dn = P dl / d
      const auto     Xn = cross_matrix<dim>(n);
      const auto [A_l, A_w, A_s] = sticking_jacobian<dim>(l, h, kt);
      // d f_n = k_n d(overlap) = -k_n n . dl
      const Eigen::Matrix<double, 1, dim> dfn = -kn * n.transpose();
      Md                             T_l = A_l;
      Eigen::Matrix<double, dim, nr> T_w = A_w, T_s = A_s;
      if (sliding) // h = mu f_n s: d h = mu d f_n s + (I - s s^T) d h_trial (Coulomb-consistent)
        {
          const Vec<dim> s = h / h.norm();
          const Md       Q = Md::Identity() - s * s.transpose();
          T_l              = mu * s * dfn + Q * A_l;
          T_w              = Q * A_w;
          T_s              = Q * A_s;
        }
      ContactJacobian<dim> J;
      J.force = fn * n + h;
      // df = d f_n n + f_n dn + dh
      const Md D_l = n * dfn + fn * P / d + T_l;
      J.by_l.template topRows<dim>()     = D_l;
      J.by_w.template topRows<dim>()     = T_w;
      J.by_twist.template topRows<dim>() = T_s;
      // torques -a n x h on i and on j: d = -da (n x h) - a (dn x h) - a n x dh, da = -d(overlap)/2 = n . dl / 2
      const auto                            Xh   = cross_matrix<dim>(h);
      const Eigen::Matrix<double, nr, 1>    nxh  = Xn * h;
      const double                          arm[2] = {a_i, a_j};
      for (int k = 0; k < 2; ++k) // dn x h = -h x dn = -X(h) P dl / d
        {
          J.by_l.template block<nr, dim>(dim + k * nr, 0)    = -0.5 * nxh * n.transpose() + arm[k] * (Xh * P / d) -
                                                            arm[k] * Xn * T_l;
          J.by_w.template block<nr, nr>(dim + k * nr, 0)     = -arm[k] * Xn * T_w;
          J.by_twist.template block<nr, nr>(dim + k * nr, 0) = -arm[k] * Xn * T_s;
        }
      return J;
    }
  } // namespace

  namespace
  {
  /// The tangents; with all_sticking every contact sticks, and `keep` (if given) gets what elastic_violation
  /// needs.
  template <int dim, class Law>
  NetworkTangent<dim> build_network(DemSystem<dim, Law> &system, bool all_sticking, ElasticNetwork<dim> *keep)
  {
    constexpr int          nr = n_rot(dim), n_e = dim * dim;
    NetworkTangent<dim>    out;
    const auto            &law = system.law_parameters();
    if (Law::has_rolling(law))
      {
        out.failure = "the network tangent does not include rolling resistance";
        return out;
      }
    system.compute_forces();
    const Particles<dim> &p        = system.particles();
    const PairList       &pairs    = system.pairs();
    const auto           &history  = system.histories();
    const auto            offsets  = system.cell().image_offsets();
    const bool            rotation = Law::has_tangential(law);
    const std::size_t     N        = p.size();

    struct Touching
    {
      uint32_t i, j;
      Vec<dim> l, h;
      double   fn, kn, kt, a_i, a_j;
      bool     sliding;
    };
    std::vector<Touching> contacts;
    std::vector<unsigned> count(N, 0);
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        const uint32_t i = pairs.i[c], j = pairs.j[c];
        const Vec<dim> l    = p.x[j] - p.x[i] + offsets[pairs.image[c]];
        const double   sumr = p.radius[i] + p.radius[j], dist = l.norm();
        if (!(dist < sumr))
          {
            if (keep)
              keep->gaps.push_back({i, j, l, dist - sumr});
            continue;
          }
        const double overlap = sumr - dist, r_eff = p.radius[i] * p.radius[j] / sumr;
        Touching     t{i, j, l, Vec<dim>::Zero(), Law::elastic_normal_force(law, r_eff, overlap),
                   Law::normal_stiffness(law, r_eff, overlap),
                   rotation ? Law::tangential_stiffness(law, r_eff, overlap) : 0.0, p.radius[i] - 0.5 * overlap,
                   p.radius[j] - 0.5 * overlap, false};
        if (rotation)
          {
            t.h             = tangential_vector(history[c].ft, l / dist);
            const double hn = t.h.norm(), limit = law.friction * std::max(t.fn, 0.0);
            t.sliding       = hn > 0.0 && hn >= limit * (1.0 - 1e-12);
            out.n_sliding += t.sliding;
            t.sliding = t.sliding && !all_sticking;
          }
        contacts.push_back(t);
        ++count[i], ++count[j];
      }
    out.n_contacts = contacts.size();
    if (contacts.empty())
      {
        out.failure = "no contacts";
        return out;
      }

    // Degrees of freedom: translations (but those of the first particle with contacts, held: the
    // packing's translation is no deformation) and rotations of the particles with contacts.
    const int         n_spins = rotation ? nr : 0;
    std::vector<long> first_translation(N, -1), first_spin(N, -1);
    long              n_dofs = 0;
    std::size_t       held   = N;
    for (std::size_t k = 0; k < N; ++k)
      {
        if (count[k] == 0)
          {
            ++out.n_free;
            continue;
          }
        if (held == N)
          held = k;
        else
          first_translation[k] = n_dofs, n_dofs += dim;
        if (rotation)
          first_spin[k] = n_dofs, n_dofs += n_spins;
      }
    out.n_dofs = static_cast<std::size_t>(n_dofs);
    auto translation = [&](uint32_t k, int a) -> long { return first_translation[k] < 0 ? -1 : first_translation[k] + a; };
    auto spin        = [&](uint32_t k, int a) -> long { return first_spin[k] < 0 ? -1 : first_spin[k] + a; };

    // K = -dR/dq (stiffness), B = dR/dE, S_q = d(sigma V)/dq, S_E = d(sigma V)/dE.
    std::vector<Eigen::Triplet<double>> K_entries;
    Eigen::MatrixXd                     B   = Eigen::MatrixXd::Zero(n_dofs, n_e);
    Eigen::MatrixXd                     S_q = Eigen::MatrixXd::Zero(n_e, n_dofs);
    Eigen::Matrix<double, n_e, n_e>     S_E = Eigen::Matrix<double, n_e, n_e>::Zero();
    constexpr int                       rows = ContactJacobian<dim>::rows;
    using Column                              = Eigen::Matrix<double, rows, 1>;
    for (const Touching &t : contacts)
      {
        const ContactJacobian<dim> J = contact_jacobian<dim>(t.l, t.fn, t.h, t.kn, t.kt, law.friction, t.sliding, t.a_i, t.a_j);
        // dR of one change d of the contact's outputs (force on j, torque on i, torque on j): the force on
        // j into u_j's rows, minus it into u_i's, the torques into the spins' rows
        auto scatter = [&](const Column &d, auto &&add) {
          for (int r = 0; r < dim; ++r)
            if (d[r] != 0.0)
              {
                if (const long row = translation(t.j, r); row >= 0)
                  add(row, d[r]);
                if (const long row = translation(t.i, r); row >= 0)
                  add(row, -d[r]);
              }
          for (int r = 0; r < n_spins; ++r)
            {
              if (const long row = spin(t.i, r); row >= 0 && d[dim + r] != 0.0)
                add(row, d[dim + r]);
              if (const long row = spin(t.j, r); row >= 0 && d[dim + nr + r] != 0.0)
                add(row, d[dim + nr + r]);
            }
        };
        // columns: u_j (dl = +du_j), u_i (dl = -du_i), theta_i (a_i dw + dts/2), theta_j
        std::array<std::pair<long, Column>, 2 * dim + 2 * nr> columns;
        int                                                   n_columns = 0;
        for (int a = 0; a < dim; ++a)
          {
            columns[n_columns++] = {translation(t.j, a), J.by_l.col(a)};
            columns[n_columns++] = {translation(t.i, a), -J.by_l.col(a)};
          }
        for (int a = 0; a < n_spins; ++a)
          {
            columns[n_columns++] = {spin(t.i, a), t.a_i * J.by_w.col(a) + 0.5 * J.by_twist.col(a)};
            columns[n_columns++] = {spin(t.j, a), t.a_j * J.by_w.col(a) + 0.5 * J.by_twist.col(a)};
          }
        for (int c = 0; c < n_columns; ++c)
          {
            const auto &[dof, d] = columns[c];
            if (dof < 0)
              continue;
            scatter(d, [&](long row, double v) { K_entries.emplace_back(row, dof, -v); });
            // stress: d(sigma V)_ab = -(df_a l_b + f_a dl_b); dl = +-du for the translations
            for (int a = 0; a < dim; ++a)
              for (int b = 0; b < dim; ++b)
                S_q(a * dim + b, dof) -= d[a] * t.l[b];
          }
        for (int a = 0; a < dim; ++a)
          for (int b = 0; b < dim; ++b)
            {
              if (const long dj = translation(t.j, b); dj >= 0)
                S_q(a * dim + b, dj) -= J.force[a];
              if (const long di = translation(t.i, b); di >= 0)
                S_q(a * dim + b, di) += J.force[a];
            }
        // dE: dl_e = dE_ef l_f
        for (int e = 0; e < dim; ++e)
          for (int f = 0; f < dim; ++f)
            {
              const Column d = J.by_l.col(e) * t.l[f];
              scatter(d, [&](long row, double v) { B(row, e * dim + f) += v; });
              for (int a = 0; a < dim; ++a)
                {
                  S_E(a * dim + e, e * dim + f) -= J.force[a] * t.l[f]; // f_a dl_b, b = e
                  for (int b = 0; b < dim; ++b)
                    S_E(a * dim + b, e * dim + f) -= d[a] * t.l[b];
                }
            }
      }
    // dV = V tr(dE): d sigma = d(sigma V) / V - sigma tr(dE)
    const double V     = system.rve_volume();
    Mat<dim>     sigma = Mat<dim>::Zero(); // the Love-Weber sum of the forces linearized
    for (const Touching &t : contacts)
      sigma -= (t.fn * t.l.normalized() + t.h) * t.l.transpose() / V;
    Eigen::Matrix<double, n_e, n_e> locked = S_E / V;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int e = 0; e < dim; ++e)
          locked(a * dim + b, e * dim + e) -= sigma(a, b);

    Eigen::SparseMatrix<double> K(n_dofs, n_dofs);
    K.setFromTriplets(K_entries.begin(), K_entries.end());
    // floppy modes (a particle rolling without resistance, a rattler's contact) carry no load: a shift of
    // 1e-15 of the largest stiffness makes K regular (1e-12 moved a 60-disk packing's moduli by 1e-6)
    double diagonal = 0.0;
    for (long k = 0; k < n_dofs; ++k)
      diagonal = std::max(diagonal, std::abs(K.coeff(k, k)));
    for (long k = 0; k < n_dofs; ++k)
      K.coeffRef(k, k) += 1e-15 * diagonal;
    K.makeCompressed();
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.analyzePattern(K);
    lu.factorize(K);
    if (lu.info() != Eigen::Success)
      {
        out.failure = "the network's stiffness could not be factorized: " + lu.lastErrorMessage();
        return out;
      }
    const Eigen::MatrixXd dq = lu.solve(B); // K dq = dR/dE dE
    if (lu.info() != Eigen::Success || !dq.allFinite())
      {
        out.failure = "the network's stiffness is singular";
        return out;
      }
    const Eigen::Matrix<double, n_e, n_e> relaxed = locked + S_q * dq / V;
    for (int r = 0; r < n_e; ++r)
      for (int c = 0; c < n_e; ++c)
        out.relaxed[r * n_e + c] = relaxed(r, c), out.locked[r * n_e + c] = locked(r, c);
    out.ok = true;
    if (keep)
      {
        keep->friction = law.friction;
        double r_min = p.radius.empty() ? 0.0 : p.radius[0];
        for (const double r : p.radius)
          r_min = std::min(r_min, r), keep->largest_radius = std::max(keep->largest_radius, r);
        keep->skin = system.integration_parameters().skin_ratio * r_min;
        keep->dq_dE    = dq;
        keep->first_translation = first_translation;
        keep->first_spin        = first_spin;
        for (const Touching &t : contacts)
          keep->contacts.push_back({t.i, t.j, t.l, t.h, t.fn, t.kn, t.kt, t.a_i, t.a_j});
      }
    return out;
  }
  } // namespace

  template <int dim, class Law>
  NetworkTangent<dim> network_tangent(DemSystem<dim, Law> &system)
  {
    return build_network<dim, Law>(system, false, nullptr);
  }

  template <int dim, class Law>
  ElasticNetwork<dim> elastic_network(DemSystem<dim, Law> &system)
  {
    ElasticNetwork<dim> network;
    system.rebuild_neighbor_list(); // every pair within the skin listed
    network.tangent = build_network<dim, Law>(system, true, &network);
    return network;
  }

  template <int dim, class Law>
  ElasticNetwork<dim> relaxed_network(DemSystem<dim, Law> &system)
  {
    ElasticNetwork<dim> network;
    network.tangent = build_network<dim, Law>(system, false, &network);
    return network;
  }

  template <int dim>
  Eigen::VectorXd predicted_dofs(const ElasticNetwork<dim> &network, const Mat<dim> &dE)
  {
    Eigen::Matrix<double, dim * dim, 1> e;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        e[a * dim + b] = dE(a, b);
    return network.dq_dE * e;
  }

  template <int dim>
  std::pair<Vec<dim>, Rot<dim>> predicted_motion(const ElasticNetwork<dim> &network, const Eigen::VectorXd &q,
                                                 std::size_t k)
  {
    constexpr int nr = n_rot(dim);
    Vec<dim>      u  = Vec<dim>::Zero();
    Rot<dim>      th = RotationTraits<dim>::zero();
    if (const long at = network.first_translation[k]; at >= 0)
      for (int a = 0; a < dim; ++a)
        u[a] = q[at + a];
    if (const long at = network.first_spin[k]; at >= 0)
      for (int a = 0; a < nr; ++a)
        rot_component(th, a) = q[at + a];
    return {u, th};
  }

  template <int dim>
  std::string elastic_violation(const ElasticNetwork<dim> &network, const Mat<dim> &dE, double margin)
  {
    constexpr int nr = n_rot(dim);
    if (!network.tangent.ok)
      return "no network tangent: " + network.tangent.failure;
    const Eigen::VectorXd q = predicted_dofs(network, dE);
    auto displacement = [&](std::uint32_t k) {
      Vec<dim> u = Vec<dim>::Zero();
      if (const long at = network.first_translation[k]; at >= 0)
        for (int a = 0; a < dim; ++a)
          u[a] = q[at + a];
      return u;
    };
    auto rotation = [&](std::uint32_t k) {
      Eigen::Matrix<double, nr, 1> w = Eigen::Matrix<double, nr, 1>::Zero();
      if (const long at = network.first_spin[k]; at >= 0)
        for (int a = 0; a < nr; ++a)
          w[a] = q[at + a];
      return w;
    };
    auto describe = [](const char *what, std::size_t k, double value, double bound) {
      return std::string(what) + " (contact row " + std::to_string(k) + ": " + std::to_string(value) + " against " +
             std::to_string(bound) + ")";
    };
    for (std::size_t k = 0; k < network.contacts.size(); ++k)
      {
        const auto    &c  = network.contacts[k];
        const Vec<dim> dl = dE * c.l + displacement(c.j) - displacement(c.i);
        const Vec<dim> n  = c.l.normalized();
        const double   fn = c.fn - c.kn * n.dot(dl); // d f_n = k_n d(overlap) = -k_n n . dl
        if (fn < margin * std::abs(fn - c.fn))
          return describe("a contact opens: f_n", k, fn, margin * std::abs(fn - c.fn));
        if (c.kt > 0.0)
          {
            const auto [A_l, A_w, A_s] = sticking_jacobian<dim>(c.l, c.h, c.kt);
            const auto th_i = rotation(c.i), th_j = rotation(c.j);
            const Vec<dim> h = c.h + A_l * dl + A_w * (c.a_i * th_i + c.a_j * th_j) + A_s * (0.5 * (th_i + th_j));
            // the Coulomb function phi = |h| - mu f_n (<= 0 sticking) after the increment
            const double phi0 = c.h.norm() - network.friction * c.fn, phi = h.norm() - network.friction * fn;
            if (phi > -margin * std::abs(phi - phi0))
              return describe("a contact reaches its Coulomb limit: |f_t| - mu f_n", k, phi, -margin * std::abs(phi - phi0));
          }
      }
    double largest_u = 0.0;
    for (std::size_t k = 0; k < network.first_translation.size(); ++k)
      largest_u = std::max(largest_u, displacement(static_cast<std::uint32_t>(k)).norm());
    // an unlisted pair (gap > skin after the rebuild) closes by at most |u_i| + |u_j| + |dE| |l|
    const double reach = 2.0 * largest_u + dE.norm() * (2.0 * network.largest_radius + network.skin);
    if (reach >= network.skin)
      return "the increment may close a gap beyond the Verlet skin (" + std::to_string(reach) + " m of " +
             std::to_string(network.skin) + " m)";
    for (std::size_t k = 0; k < network.gaps.size(); ++k)
      {
        const auto    &g  = network.gaps[k];
        const Vec<dim> dl = dE * g.l + displacement(g.j) - displacement(g.i);
        const double   gap = g.gap + g.l.normalized().dot(dl);
        if (gap < margin * std::abs(gap - g.gap))
          return describe("a gap closes", k, gap, margin * std::abs(gap - g.gap));
      }
    return {};
  }

  template <int dim>
  std::array<double, dim * dim * dim * dim> strain_tangent(const std::array<double, dim * dim * dim * dim> &dsigma_dE,
                                                           const Mat<dim> &F)
  {
    // dE = d eps F^-1: d sigma_ab / d eps_gh = sum_f C_ab,g f (F^-1)_hf, then the symmetric parts
    const Mat<dim> Finv = F.inverse();
    auto           at   = [](int a, int b, int e, int f) { return ((a * dim + b) * dim + e) * dim + f; };
    std::array<double, dim * dim * dim * dim> C{}, sym{};
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int g = 0; g < dim; ++g)
          for (int h = 0; h < dim; ++h)
            for (int f = 0; f < dim; ++f)
              C[at(a, b, g, h)] += dsigma_dE[at(a, b, g, f)] * Finv(h, f);
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int g = 0; g < dim; ++g)
          for (int h = 0; h < dim; ++h)
            sym[at(a, b, g, h)] = 0.25 * (C[at(a, b, g, h)] + C[at(b, a, g, h)] + C[at(a, b, h, g)] + C[at(b, a, h, g)]);
    return sym;
  }

#define FE2DEM_INSTANTIATE(dim, Law) \
  template NetworkTangent<dim> network_tangent(DemSystem<dim, Law> &); \
  template ElasticNetwork<dim> elastic_network(DemSystem<dim, Law> &); \
  template ElasticNetwork<dim> relaxed_network(DemSystem<dim, Law> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
  template std::array<double, 16> strain_tangent<2>(const std::array<double, 16> &, const Mat<2> &);
  template std::array<double, 81> strain_tangent<3>(const std::array<double, 81> &, const Mat<3> &);
  template std::string elastic_violation<2>(const ElasticNetwork<2> &, const Mat<2> &, double);
  template std::string elastic_violation<3>(const ElasticNetwork<3> &, const Mat<3> &, double);
  template Eigen::VectorXd predicted_dofs<2>(const ElasticNetwork<2> &, const Mat<2> &);
  template Eigen::VectorXd predicted_dofs<3>(const ElasticNetwork<3> &, const Mat<3> &);
  template std::pair<Vec<2>, Rot<2>> predicted_motion<2>(const ElasticNetwork<2> &, const Eigen::VectorXd &, std::size_t);
  template std::pair<Vec<3>, Rot<3>> predicted_motion<3>(const ElasticNetwork<3> &, const Eigen::VectorXd &, std::size_t);
} // namespace fe2dem::micro
