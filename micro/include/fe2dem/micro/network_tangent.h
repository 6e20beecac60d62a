// The stiffness of a periodic contact network at rest, and its relaxed tangent (issue 25).
//
// Unknowns: the particles' displacements u (dim) and rotations theta (1 in 2D, 3 in 3D) about the
// affine field, and the displacement gradient dE of the cell in the current configuration
// (H' = (I + dE) H, every branch vector l' = l + dE l + u_j - u_i). The residual is the force and torque
// on every particle; the stress the Love-Weber sum sigma = -(1/V) sum_c f_c (x) l_c (the force f_c on j).
// Their linearization at the state, the contact forces of the last force pass held as the law updates
// them (normal spring, incremental tangential spring carried with the contact frame, Coulomb sliding),
// with the geometric terms of the contact forces (rotation of n, change of l, of the arms and of V):
//   [ K_qq  K_qE ] [ dq ]   [ dR     ]
//   [ S_q   S_E  ] [ dE ] = [ dsigma ]
// The locked tangent (paper eq. 40: dq = 0) is S_E; the relaxed one (eq. 42: the particles in
// equilibrium, dR = 0) is S_E - S_q K_qq^-1 K_qE, condensed with a sparse LU (K_qq is not symmetric with
// the geometric and sliding terms). The translation of the whole packing is removed by holding one
// particle's, particles without contacts are left out, and the rotations when no contact can carry a
// tangential force. Sliding contacts keep sliding (the Coulomb-consistent, loading-dependent tangent).
// Continuumization paper (../shared/reference/001_*): D = H^T K H (eq. 33), eqs. 39-42.
#pragma once

#include <fe2dem/micro/dem_system.h>

#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fe2dem::micro
{
  template <int dim>
  struct NetworkTangent
  {
    /// d sigma_ab / d E_ef, index ((a dim + b) dim + e) dim + f; dE the cell's displacement gradient in
    /// the current configuration (not symmetrized)
    std::array<double, dim * dim * dim * dim> relaxed{}, locked{};
    std::size_t n_dofs     = 0; ///< particle degrees of freedom condensed
    std::size_t n_contacts = 0, n_sliding = 0;
    std::size_t n_free     = 0; ///< particles without a contact, left out
    bool        ok         = false;
    std::string failure; ///< why not ok (no contacts, the factorization failed)
  };

  /// The network's tangents at the system's last force pass (computed if needed); the system should be
  /// at rest (relaxed), since the linearization is about an equilibrium.
  template <int dim, class Law>
  NetworkTangent<dim> network_tangent(DemSystem<dim, Law> &system);

  /// The network of a state at rest with every contact sticking, kept to answer strain increments:
  /// its linear (elastic) response, valid while no contact slides, opens or closes (issue 25, 3).
  template <int dim>
  struct ElasticNetwork
  {
    NetworkTangent<dim> tangent; ///< relaxed: d sigma / dE of the sticking network
    struct Contact
    {
      std::uint32_t i, j;
      Vec<dim>      l, h; ///< branch vector i -> j, tangential force on j
      double        fn, kn, kt, a_i, a_j;
    };
    struct Gap
    {
      std::uint32_t i, j;
      Vec<dim>      l;
      double        gap; ///< distance - (r_i + r_j) > 0
    };
    std::vector<Contact> contacts;
    std::vector<Gap>     gaps; ///< the pairs of the Verlet list that do not touch
    std::vector<long>    first_translation, first_spin; ///< a particle's dofs (-1: none, it moves affinely)
    Eigen::MatrixXd      dq_dE; ///< the particles' dofs per unit component of dE (n_dofs x dim^2)
    double               friction = 0;
    double               skin = 0, largest_radius = 0; ///< the Verlet skin: pairs beyond it are not listed
  };

  /// (rebuilds the system's Verlet list first)
  template <int dim, class Law>
  ElasticNetwork<dim> elastic_network(DemSystem<dim, Law> &system);

  /// The network as network_tangent sees it (sliding contacts kept sliding), with the particles' response
  /// dq_dE of its relaxed tangent: the linear prediction of a trial's non-affine field (issue 25, 2).
  template <int dim, class Law>
  ElasticNetwork<dim> relaxed_network(DemSystem<dim, Law> &system);

  /// The displacement (first) and rotation (second) of particle k that the network predicts for dE;
  /// zero for a particle it leaves out or holds.
  template <int dim>
  std::pair<Vec<dim>, Rot<dim>> predicted_motion(const ElasticNetwork<dim> &network, const Eigen::VectorXd &q,
                                                 std::size_t k);
  /// q = dq_dE vec(dE), dE row by row.
  template <int dim>
  Eigen::VectorXd predicted_dofs(const ElasticNetwork<dim> &network, const Mat<dim> &dE);

  /// Whether the increment dE (the cell's displacement gradient in the current configuration) keeps the
  /// network elastic, by its linear response, with a margin m in (0, 1) of each quantity's own predicted
  /// change (the linearization's error is of higher order in it): every contact keeps f_n >= m |d f_n|
  /// and phi = |f_t| - mu f_n <= -m |d phi| (a contact at its limit that unloads sticks), every gap
  /// g >= m |d g|, and no pair beyond the Verlet skin can close (2 |u|_max + |dE| (2 r_max + skin) below
  /// the skin). Empty
  /// when it does; else what breaks it, named.
  template <int dim>
  std::string elastic_violation(const ElasticNetwork<dim> &network, const Mat<dim> &dE, double margin);

  /// C_abgh = d sym(sigma)_ab / d eps_gh for a cell driven as H = (I + eps) H0 from its deformation
  /// F = I + eps (dE = d eps F^-1), symmetrized in (a, b) and (g, h): the tangent that finite-difference
  /// probes of the symmetric strain measure.
  template <int dim>
  std::array<double, dim * dim * dim * dim> strain_tangent(const std::array<double, dim * dim * dim * dim> &dsigma_dE,
                                                           const Mat<dim> &F);
} // namespace fe2dem::micro
