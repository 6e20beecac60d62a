// Assembly: strain operators (B-bar option), the material batch, residual and tangent.
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    void to_cell_mean_dilatation(const FEValues<dim> &fe_values, std::vector<SymmetricTensor<2, dim>> &by_q)
    {
      double cell_volume = 0, mean = 0;
      for (unsigned int q = 0; q < by_q.size(); ++q)
        {
          cell_volume += fe_values.JxW(q);
          mean += trace(by_q[q]) * fe_values.JxW(q);
        }
      mean /= cell_volume;
      for (auto &t : by_q)
        t += ((mean - trace(t)) / dim) * unit_symmetric_tensor<dim>();
    }

    /// The local second-gradient model (Chambon, Caillerie & Matsushima, IJSS 38 (2001) 8503; Matsushima,
    /// Chambon & Caillerie, IJNME 54 (2002) 499), small strain, of the Lagrangian
    ///   W(sym Grad u) + D/2 Grad psi : Grad psi - lambda : (Grad u - psi):
    ///   u*:      int sigma : Grad u* - lambda : Grad u*    (sigma from the material point, added elsewhere)
    ///   psi*:    int D psi_ij,k psi*_ij,k + lambda : psi*  (double stress Sigma_ijk = D psi_ij,k)
    ///   lambda*: -int lambda* : (Grad u - psi)
    /// plus the penalty beta/2 |Grad u - psi|^2 (Finite element/second gradient penalty): beta (Grad u - psi)
    /// against Grad u* and -psi*. Its Jacobian is symmetric; the lambda block is zero (a saddle point: MUMPS).
    template <int dim>
    struct SecondGradientCell
    {
      static constexpr unsigned int n_ij = dim * dim;
      const FEValuesExtractors::Vector    u{0};
      const FEValuesExtractors::Tensor<2> psi{dim}, lambda{dim + n_ij};
      /// Every shape function is primitive: one field (0 u, 1 psi, 2 lambda), one component of it (u: i;
      /// psi, lambda: i dim + j), a scalar value and gradient.
      std::vector<unsigned int>   block, component;
      std::vector<double>         N;
      std::vector<Tensor<1, dim>> g;
      std::vector<Tensor<2, dim>> grad_u, psi_q, lambda_q;
      std::vector<Tensor<3, dim>> grad_psi;

      SecondGradientCell(const FESystem<dim> &fe, unsigned int n_q)
        : N(fe.n_dofs_per_cell()), g(fe.n_dofs_per_cell()), grad_u(n_q), psi_q(n_q), lambda_q(n_q), grad_psi(n_q)
      {
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          {
            const unsigned int c = fe.system_to_component_index(i).first;
            block.push_back(c < dim ? 0 : c < dim + n_ij ? 1 : 2);
            component.push_back(c < dim ? c : (c - dim) % n_ij);
          }
      }
      void reinit(const FEValues<dim> &v, const LA &solution)
      {
        v[u].get_function_gradients(solution, grad_u);
        v[psi].get_function_values(solution, psi_q);
        v[psi].get_function_gradients(solution, grad_psi);
        v[lambda].get_function_values(solution, lambda_q);
      }
      static double entry(const Tensor<2, dim> &t, unsigned int ij) { return t[ij / dim][ij % dim]; }
      void add(const FEValues<dim> &v, unsigned int q, double D, double beta, double jxw, bool with_matrix,
               Vector<double> &f, FullMatrix<double> &K)
      {
        const unsigned int   n         = block.size();
        const Tensor<2, dim> deviation = grad_u[q] - psi_q[q];
        const Tensor<2, dim> u_stress  = beta * deviation - lambda_q[q]; // conjugate to Grad u*
        for (unsigned int i = 0; i < n; ++i)
          {
            N[i]                 = v.shape_value(i, q);
            g[i]                 = v.shape_grad(i, q);
            const unsigned int c = component[i];
            if (block[i] == 0) // u_c*,l
              f(i) += (u_stress[c] * g[i]) * jxw;
            else if (block[i] == 1) // psi_ij*, psi_ij*,k
              {
                Tensor<1, dim> grad_psi_c;
                for (unsigned int k = 0; k < dim; ++k)
                  grad_psi_c[k] = grad_psi[q][c / dim][c % dim][k];
                f(i) += (D * (grad_psi_c * g[i]) - entry(u_stress, c) * N[i]) * jxw;
              }
            else // lambda_ij*
              f(i) -= entry(deviation, c) * N[i] * jxw;
          }
        if (!with_matrix)
          return;
        // u_a,l against a tensor field's component ij: a == i, and then g_l with l = j
        const auto gradient_on = [](unsigned int a, const Tensor<1, dim> &gu, unsigned int ij) {
          return ij / dim == a ? gu[ij % dim] : 0.0;
        };
        for (unsigned int i = 0; i < n; ++i)
          for (unsigned int j = 0; j < n; ++j)
            {
              const unsigned int bi = block[i], bj = block[j], ci = component[i], cj = component[j];
              double             k  = 0;
              if (bi == 0 && bj == 0)
                k = ci == cj ? beta * (g[i] * g[j]) : 0.0;
              else if (bi == 1 && bj == 1)
                k = ci == cj ? D * (g[i] * g[j]) + beta * N[i] * N[j] : 0.0;
              else if (bi == 0 && bj != 0)
                k = (bj == 1 ? -beta : -1.0) * gradient_on(ci, g[i], cj) * N[j];
              else if (bj == 0 && bi != 0)
                k = (bi == 1 ? -beta : -1.0) * gradient_on(cj, g[j], ci) * N[i];
              else if (bi != bj) // psi - lambda
                k = ci == cj ? N[i] * N[j] : 0.0;
              K(i, j) += k * jxw;
            }
      }
    };

    template <int dim>
    void QuasistaticSolver<dim>::strain_operators(const FEValues<dim>                                &fe_values,
                                                  std::vector<std::vector<SymmetricTensor<2, dim>>> &B) const
    {
      const FEValuesExtractors::Vector displacement(0);
      const unsigned int               n_q = fe_values.n_quadrature_points, n_dofs = fe_values.dofs_per_cell;
      B.resize(n_dofs);
      for (unsigned int i = 0; i < n_dofs; ++i)
        {
          B[i].resize(n_q);
          for (unsigned int q = 0; q < n_q; ++q)
            B[i][q] = fe_values[displacement].symmetric_gradient(i, q);
          if (prm.discretization.mean_dilatation)
            to_cell_mean_dilatation(fe_values, B[i]);
        }
    }

    template <int dim>
    void QuasistaticSolver<dim>::point_strains(const FEValues<dim>                  &fe_values,
                                               std::vector<SymmetricTensor<2, dim>> &strains) const
    {
      const FEValuesExtractors::Vector displacement(0);
      fe_values[displacement].get_function_symmetric_gradients(ghosted, strains);
      if (prm.discretization.mean_dilatation)
        to_cell_mean_dilatation(fe_values, strains);
    }

    /// G : T, a shape-function gradient against a (full) material tensor.
    template <int dim>
    double contract(const Tensor<2, dim> &G, const coupling::Tensor2<dim> &T)
    {
      double s = 0;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = 0; j < dim; ++j)
          s += G[i][j] * T[coupling::index2<dim>(i, j)];
      return s;
    }

    /// A : G, a dP/dF tangent applied to a shape-function gradient.
    template <int dim>
    coupling::Tensor2<dim> apply(const coupling::Tensor4<dim> &A, const Tensor<2, dim> &G)
    {
      coupling::Tensor2<dim> r{};
      for (unsigned int ij = 0; ij < dim * dim; ++ij)
        for (unsigned int k = 0; k < dim; ++k)
          for (unsigned int l = 0; l < dim; ++l)
            r[ij] += A[ij * dim * dim + k * dim + l] * G[k][l];
      return r;
    }

    /// F_q = I + Grad u at the cell's points, and with the mean dilatation alpha_q = (J_mean / J_q)^(1/dim)
    /// (J_mean the cell's mean of J, Simo, Taylor & Pister 1985; de Souza Neto, Peric, Dutko & Owen 1996,
    /// IJSS 33, F-bar), else alpha_q = 1: the material points get F_bar = alpha F, det F_bar = J_mean.
    template <int dim>
    double deformation_of_cell(const FEValues<dim> &fe_values, const LA &ghosted, bool mean_dilatation,
                               std::vector<Tensor<2, dim>> &F, std::vector<double> &alpha)
    {
      const unsigned int n_q = fe_values.n_quadrature_points;
      F.resize(n_q);
      alpha.assign(n_q, 1.0);
      fe_values[FEValuesExtractors::Vector(0)].get_function_gradients(ghosted, F);
      double volume = 0, mean = 0;
      for (unsigned int q = 0; q < n_q; ++q)
        {
          F[q] += Tensor<2, dim>(unit_symmetric_tensor<dim>());
          volume += fe_values.JxW(q);
          mean += determinant(F[q]) * fe_values.JxW(q);
        }
      mean /= volume;
      if (mean_dilatation)
        for (unsigned int q = 0; q < n_q; ++q)
          alpha[q] = std::pow(mean / determinant(F[q]), 1.0 / dim);
      return mean;
    }

    template <int dim>
    void QuasistaticSolver<dim>::gradient_operators(const FEValues<dim> &fe_values, FiniteStrainCell &cell) const
    {
      const FEValuesExtractors::Vector displacement(0);
      const unsigned int n = fe_values.dofs_per_cell, n_q = fe_values.n_quadrature_points;
      cell.mean = prm.discretization.mean_dilatation;
      cell.J_mean = deformation_of_cell(fe_values, ghosted, cell.mean, cell.F, cell.alpha);
      cell.G.resize(n);
      for (unsigned int i = 0; i < n; ++i)
        {
          cell.G[i].resize(n_q);
          for (unsigned int q = 0; q < n_q; ++q)
            cell.G[i][q] = fe_values[displacement].gradient(i, q);
        }
      cell.G_bar = cell.G;
      if (!cell.mean)
        return;
      // d F_bar / du_i = alpha (G_i + a_i F), a_i = (dJ_mean_i / J_mean - t_i) / dim, t_i = tr(F^-1 G_i),
      // dJ_i = J t_i (derived from the F-bar map above)
      double volume = 0;
      for (unsigned int q = 0; q < n_q; ++q)
        volume += fe_values.JxW(q);
      cell.a.assign(n, std::vector<double>(n_q));
      cell.M.assign(n, std::vector<Tensor<2, dim>>(n_q));
      std::vector<std::vector<double>> t(n, std::vector<double>(n_q));
      std::vector<double>              dJ_mean(n, 0.0);
      std::vector<double>              J(n_q);
      for (unsigned int q = 0; q < n_q; ++q)
        {
          J[q]                       = determinant(cell.F[q]);
          const Tensor<2, dim> F_inv = invert(cell.F[q]);
          for (unsigned int i = 0; i < n; ++i)
            {
              cell.M[i][q] = F_inv * cell.G[i][q];
              t[i][q]      = trace(cell.M[i][q]);
              dJ_mean[i] += J[q] * t[i][q] * fe_values.JxW(q) / volume;
            }
        }
      for (unsigned int i = 0; i < n; ++i)
        for (unsigned int q = 0; q < n_q; ++q)
          {
            cell.a[i][q]     = (dJ_mean[i] / cell.J_mean - t[i][q]) / dim;
            cell.G_bar[i][q] = cell.alpha[q] * (cell.G[i][q] + cell.a[i][q] * cell.F[q]);
          }
      // the cell part of d a_i / du_j: (d2 J_mean_ij / J_mean - dJ_mean_i dJ_mean_j / J_mean^2) / dim,
      // d2 J_ij = J (t_i t_j - tr(M_j M_i)) at each point
      cell.Z.reinit(n, n);
      for (unsigned int i = 0; i < n; ++i)
        for (unsigned int j = 0; j < n; ++j)
          {
            double d2 = 0;
            for (unsigned int q = 0; q < n_q; ++q)
              d2 += J[q] * (t[i][q] * t[j][q] - scalar_product(cell.M[j][q], transpose(cell.M[i][q]))) * fe_values.JxW(q);
            d2 /= volume;
            cell.Z(i, j) = (d2 / cell.J_mean - dJ_mean[i] * dJ_mean[j] / (cell.J_mean * cell.J_mean)) / dim;
          }
    }

    template <int dim>
    double QuasistaticSolver<dim>::FiniteStrainCell::second_derivative(unsigned int i, unsigned int j, unsigned int q,
                                                                        const coupling::Tensor2<dim> &P) const
    {
      if (!mean)
        return 0.0; // F is linear in u
      // P : d2 F_bar / du_i du_j = alpha [a_j G_i + a_i G_j + (a_i a_j + d a_i / du_j) F] : P with
      // d a_i / du_j = Z_ij + tr(M_j M_i) / dim (derived from the F-bar map)
      const double da = Z(i, j) + scalar_product(M[j][q], transpose(M[i][q])) / dim;
      return alpha[q] * (a[j][q] * contract<dim>(G[i][q], P) + a[i][q] * contract<dim>(G[j][q], P) +
                         (a[i][q] * a[j][q] + da) * contract<dim>(F[q], P));
    }

    template <int dim>
    void QuasistaticSolver<dim>::point_inputs(const FEValues<dim> &fe_values, std::vector<coupling::Tensor2<dim>> &inputs) const
    {
      const unsigned int n_q = fe_values.n_quadrature_points;
      inputs.resize(n_q);
      if (prm.discretization.finite_strain)
        {
          std::vector<Tensor<2, dim>> F;
          std::vector<double>         alpha;
          deformation_of_cell(fe_values, ghosted, prm.discretization.mean_dilatation, F, alpha);
          for (unsigned int q = 0; q < n_q; ++q)
            inputs[q] = to_tensor2<dim>(Tensor<2, dim>(alpha[q] * F[q] - Tensor<2, dim>(unit_symmetric_tensor<dim>())));
          return;
        }
      std::vector<SymmetricTensor<2, dim>> strains(n_q);
      point_strains(fe_values, strains);
      for (unsigned int q = 0; q < n_q; ++q)
        inputs[q] = to_tensor2<dim>(strains[q]);
    }

    template <int dim>
    typename QuasistaticSolver<dim>::Assembly
    QuasistaticSolver<dim>::assemble(const LA &u_owned, const AffineConstraints<double> &constraints, bool with_matrix,
                                     double time, double load_increment_from)
    {
      Assembly result;
      ghosted = u_owned;
      const FEValuesExtractors::Vector displacement(0);
      FEValues<dim>     fe_values(mapping, fe, quadrature,
                                  update_gradients | update_JxW_values | (second_gradient > 0 ? update_values : update_default));
      const bool        finite = prm.discretization.finite_strain;
      FEFaceValues<dim> fe_face(mapping, fe, face_quadrature,
                                update_values | update_quadrature_points | update_normal_vectors | update_JxW_values |
                                  (finite ? update_gradients : update_default));
      const unsigned int n_q = quadrature.size(), dofs_per_cell = fe.n_dofs_per_cell();
      std::vector<coupling::Tensor2<dim>> inputs(n_q);

      {
        TimerOutput::Scope scope(timer, "material evaluate");
        std::size_t        k = 0;
        for (const auto &cell : dof_handler.active_cell_iterators())
          if (cell->is_locally_owned())
            {
              fe_values.reinit(cell);
              point_inputs(fe_values, inputs);
              for (unsigned int q = 0; q < n_q; ++q, ++k)
                requests[k].strain = inputs[q];
            }
        material.evaluate(requests, with_matrix, responses);
      }

      // A failed material point (or a non-finite stress) ends the attempt on every rank.
      std::string local_failure;
      for (std::size_t k = 0; k < responses.size(); ++k)
        {
          bool finite = true, finite_tangent = true;
          for (double s : responses[k].stress)
            finite = finite && std::isfinite(s);
          if (with_matrix && responses[k].status != MaterialStatus::failed)
            for (double c : responses[k].tangent)
              finite_tangent = finite_tangent && std::isfinite(c);
          if (responses[k].status == MaterialStatus::failed || !finite || !finite_tangent)
            {
              if (local_failure.empty())
                local_failure = "material point (" + coupling::point_name(point_ids[k]) + "): " +
                                (!finite           ? std::string("non-finite stress")
                                 : !finite_tangent ? std::string("non-finite tangent")
                                                   : responses[k].message);
            }
          else if (responses[k].status == MaterialStatus::not_converged)
            {
              if (result.n_not_converged++ == 0)
                result.first_not_converged = coupling::point_name(point_ids[k]);
            }
        }
      result.n_not_converged = Utilities::MPI::sum(result.n_not_converged, comm);
      if (result.n_not_converged > 0) // the lowest rank's first one, the same on every rank
        for (const auto &first : Utilities::MPI::all_gather(comm, result.first_not_converged))
          if (!first.empty())
            {
              result.first_not_converged = first;
              break;
            }
      const auto failures = Utilities::MPI::all_gather(comm, local_failure);
      for (const auto &f : failures)
        if (!f.empty())
          {
            result.failed  = true;
            result.failure = f;
            return result;
          }

      TimerOutput::Scope scope(timer, "assemble");
      if (with_matrix)
        system_matrix = 0;
      rhs        = 0;
      f_internal = 0;
      f_reaction = 0;
      FullMatrix<double>                   cell_matrix(dofs_per_cell, dofs_per_cell);
      Vector<double>                       cell_rhs(dofs_per_cell), cell_internal(dofs_per_cell);
      std::vector<types::global_dof_index> dofs(dofs_per_cell);
      std::vector<std::vector<SymmetricTensor<2, dim>>> B;
      std::vector<SymmetricTensor<2, dim>>              c_grad(dofs_per_cell);
      FiniteStrainCell                                  fs;               // finite strain: Grad N_i, d F_bar / du_i
      std::vector<coupling::Tensor2<dim>>               a_grad(dofs_per_cell); // A : Grad N_j
      std::vector<Tensor<2, dim>>                       face_gradients(face_quadrature.size());
      SecondGradientCell<dim>                           sg(fe, n_q);
      for (auto &f : neumann)
        f.function->set_time(time);
      std::array<double, dim * dim> stress_sum{}, strain_sum{};
      double                        volume = 0, current_volume = 0; // the stress is averaged over the latter
      min_stress.fill(std::numeric_limits<double>::max());
      max_stress.fill(-std::numeric_limits<double>::max());
      std::size_t k = 0;
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            fe_values.reinit(cell);
            cell->get_dof_indices(dofs);
            cell_matrix   = 0;
            cell_internal = 0;
            cell_rhs      = 0;
            if (finite)
              gradient_operators(fe_values, fs);
            else
              strain_operators(fe_values, B);
            if (second_gradient > 0)
              sg.reinit(fe_values, ghosted);
            std::array<double, dim * dim> cs{}, ce{};
            double                        cell_volume = 0, cell_current_volume = 0;
            for (unsigned int q = 0; q < n_q; ++q, ++k)
              {
                const double jxw = fe_values.JxW(q);
                point_weights[k] = jxw;
                // what the output reports: the Cauchy stress over the current volume, the strain
                coupling::Tensor2<dim> stress = responses[k].stress, strain = requests[k].strain;
                double                 stress_weight = jxw;
                if (finite)
                  {
                    // Total Lagrangian (step-44; Holzapfel 2000, Sec. 8.4): f_i = int dF_i : P dV,
                    // K_ij = int (dF_i : A : dF_j + P : d2F_ij) dV with A = dP/dF, dF_i = Grad N_i (or
                    // d F_bar / du_i with the mean dilatation, whose second derivative d2F_ij is not 0).
                    const auto &P = responses[k].stress;
                    for (unsigned int i = 0; i < dofs_per_cell; ++i)
                      cell_internal(i) += contract<dim>(fs.G_bar[i][q], P) * jxw;
                    if (with_matrix)
                      {
                        for (unsigned int j = 0; j < dofs_per_cell; ++j)
                          a_grad[j] = apply<dim>(responses[k].tangent, fs.G_bar[j][q]);
                        for (unsigned int i = 0; i < dofs_per_cell; ++i)
                          for (unsigned int j = 0; j < dofs_per_cell; ++j)
                            cell_matrix(i, j) += (contract<dim>(fs.G_bar[i][q], a_grad[j]) + fs.second_derivative(i, j, q, P)) * jxw;
                      }
                    const auto F  = coupling::deformation_gradient<dim>(requests[k].strain);
                    stress        = coupling::cauchy_from_first_piola<dim>(P, F);
                    strain        = coupling::to_tensor2<dim>(micro::hencky_strain<dim>(F));
                    stress_weight = F.determinant() * jxw;
                  }
                else
                  {
                    const SymmetricTensor<2, dim> sigma = to_symmetric<dim>(responses[k].stress);
                    // Internal force f_i = int B_i : sigma, tangent K_ij = int B_i : C : B_j (step-18).
                    for (unsigned int i = 0; i < dofs_per_cell; ++i)
                      cell_internal(i) += (B[i][q] * sigma) * jxw;
                    if (with_matrix)
                      {
                        const SymmetricTensor<4, dim> C = to_symmetric<dim>(responses[k].tangent);
                        for (unsigned int j = 0; j < dofs_per_cell; ++j)
                          c_grad[j] = C * B[j][q];
                        for (unsigned int i = 0; i < dofs_per_cell; ++i)
                          for (unsigned int j = 0; j < dofs_per_cell; ++j)
                            cell_matrix(i, j) += (B[i][q] * c_grad[j]) * jxw;
                      }
                    if (second_gradient > 0)
                      sg.add(fe_values, q, second_gradient, prm.discretization.second_gradient_penalty, jxw, with_matrix,
                             cell_internal, cell_matrix);
                  }
                for (unsigned int ij = 0; ij < dim * dim; ++ij)
                  {
                    cs[ij] += stress[ij] * stress_weight;
                    ce[ij] += strain[ij] * jxw;
                    min_stress[ij] = std::min(min_stress[ij], stress[ij]);
                    max_stress[ij] = std::max(max_stress[ij], stress[ij]);
                  }
                cell_volume += jxw;
                cell_current_volume += stress_weight;
              }
            for (unsigned int ij = 0; ij < dim * dim; ++ij)
              {
                stress_sum[ij] += cs[ij];
                strain_sum[ij] += ce[ij];
                cell_stress[cell->active_cell_index()][ij] = cs[ij] / cell_current_volume;
                cell_strain[cell->active_cell_index()][ij] = ce[ij] / cell_volume;
              }
            volume += cell_volume;
            current_volume += cell_current_volume;

            for (const auto &face : cell->face_iterators())
              if (face->at_boundary())
                for (const auto &n : neumann)
                  if (static_cast<int>(face->boundary_id()) == n.id)
                    {
                      fe_face.reinit(cell, face);
                      Vector<double> value(n.pressure ? 1 : dim);
                      // Finite strain: a pressure follows the deformed surface, n da = J F^-T N dA (Nanson;
                      // Holzapfel 2000, eq. 2.54), a traction is per reference area (a dead load).
                      const bool follower = finite && n.pressure;
                      if (follower)
                        fe_face[displacement].get_function_gradients(ghosted, face_gradients);
                      auto area_normal = [&](unsigned int q) { // J F^-T N, or N
                        if (!follower)
                          return fe_face.normal_vector(q);
                        const Tensor<2, dim> F = Tensor<2, dim>(unit_symmetric_tensor<dim>()) + face_gradients[q];
                        return Tensor<1, dim>(determinant(F) * transpose(invert(F)) * fe_face.normal_vector(q));
                      };
                      auto traction_at = [&](unsigned int q, double t) {
                        n.function->set_time(t);
                        n.function->vector_value(fe_face.quadrature_point(q), value);
                        Tensor<1, dim> traction;
                        const Tensor<1, dim> normal = area_normal(q);
                        for (unsigned int d = 0; d < dim; ++d)
                          traction[d] = n.pressure ? -value(0) * normal[d] : value(d);
                        return traction;
                      };
                      for (unsigned int q = 0; q < face_quadrature.size(); ++q)
                        {
                          Tensor<1, dim> traction = traction_at(q, time);
                          if (load_increment_from >= 0)
                            traction -= traction_at(q, load_increment_from);
                          for (unsigned int i = 0; i < dofs_per_cell; ++i)
                            cell_rhs(i) += fe_face[displacement].value(i, q) * traction * fe_face.JxW(q);
                          if (follower && with_matrix)
                            {
                              // The load stiffness: d(J F^-T)[dF] = J (tr(F^-1 dF) F^-T - F^-T dF^T F^-T)
                              // (derived from dJ = J tr(F^-1 dF)), entering K = d f_int - d f_ext.
                              n.function->set_time(time);
                              const double         p     = n.function->value(fe_face.quadrature_point(q));
                              const Tensor<2, dim> F     = Tensor<2, dim>(unit_symmetric_tensor<dim>()) + face_gradients[q];
                              const Tensor<2, dim> F_inv = invert(F), F_inv_T = transpose(F_inv);
                              const double         J     = determinant(F);
                              for (unsigned int j = 0; j < dofs_per_cell; ++j)
                                {
                                  const Tensor<2, dim> dF = fe_face[displacement].gradient(j, q);
                                  const Tensor<2, dim> d_cofactor =
                                    J * (trace(F_inv * dF) * F_inv_T - F_inv_T * transpose(dF) * F_inv_T);
                                  const Tensor<1, dim> d_traction = -p * (d_cofactor * fe_face.normal_vector(q));
                                  for (unsigned int i = 0; i < dofs_per_cell; ++i)
                                    cell_matrix(i, j) -= fe_face[displacement].value(i, q) * d_traction * fe_face.JxW(q);
                                }
                            }
                        }
                    }
            if (load_increment_from < 0)
              cell_rhs -= cell_internal;
            if (with_matrix)
              constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, system_matrix, rhs);
            else
              constraints.distribute_local_to_global(cell_rhs, dofs, rhs);
            f_internal.add(dofs, cell_internal);
            cell_rhs *= -1.0;
            if (load_increment_from < 0) // a predictor's reactions are those of the next assembly
              f_reaction.add(dofs, cell_rhs);
          }
      if (with_matrix)
        system_matrix.compress(VectorOperation::add);
      rhs.compress(VectorOperation::add);
      f_internal.compress(VectorOperation::add);
      f_reaction.compress(VectorOperation::add);

      volume         = Utilities::MPI::sum(volume, comm);
      current_volume = finite ? Utilities::MPI::sum(current_volume, comm) : volume;
      for (unsigned int ij = 0; ij < dim * dim; ++ij)
        {
          average_stress[ij] = Utilities::MPI::sum(stress_sum[ij], comm) / current_volume;
          average_strain[ij] = Utilities::MPI::sum(strain_sum[ij], comm) / volume;
          min_stress[ij]     = Utilities::MPI::min(min_stress[ij], comm);
          max_stress[ij]     = Utilities::MPI::max(max_stress[ij], comm);
        }
      result.residual_norm = rhs.l2_norm();
      return result;
    }

  } // namespace internal
} // namespace fe2dem::macro
