// Mixed strain/stress control of the periodic cell, per component of the strain-rate tensor
// (lecture week 7, "Strain and stress-control – boundary motion"): a strain-controlled component
// follows its prescribed rate, a stress-controlled one is servo-controlled, proportional plus the
// lecture's integral update eps_dot <- eps_dot + alpha (sigma_ext - sigma_int):
//   e = (sigma_target - sigma)_ab / K,  eps_dot_ab = e / tau + I,  I <- I + e dt / (4 tau^2),
// critically damped for a quasi-static response sigma ~ K eps, |eps_dot_ab dt| <= cap (no integration
// while capped), and no steady lag under a steadily driven test (the integral carries the rate),
// and the cell moves as a' = (I + eps_dot dt) a. Drained triaxial (3D) and biaxial (2D) compression at
// constant confining stress, isotropic compression, constant-volume or simple shear are choices of
// the mask, the rates and the targets.
#pragma once

#include <fe2dem/micro/dem_system.h>

namespace fe2dem::micro
{
  template <int dim>
  struct MixedLoading
  {
    /// 1/s, the velocity gradient of the strain-controlled components (not necessarily symmetric:
    /// simple shear is strain_rate(0, 1) = gamma_dot)
    Mat<dim> strain_rate   = Mat<dim>::Zero();
    Mat<dim> target_stress = Mat<dim>::Zero(); ///< Pa, tension positive, used where stress_controlled is true
    Eigen::Matrix<bool, dim, dim> stress_controlled = Eigen::Matrix<bool, dim, dim>::Constant(false);
    double modulus             = 0.0;  ///< K of the servo, Pa (0: Voigt estimate of the contact network)
    double response_steps      = 200;  ///< servo time constant tau in steps
    double max_strain_per_step = 1e-5; ///< cap of |eps_dot dt| per component

    void validate() const;
    /// Drained triaxial (3D) or biaxial plane-strain (2D) compression along x at axial strain rate
    /// (negative: compression), lateral normal stresses held at -confining (plane strain: zz fixed);
    /// the shear strains held at zero, or with free_shear the shear stresses (smooth platens: the path
    /// of a homogeneous FE2 element under pressure and frictionless platens).
    static MixedLoading triaxial(double axial_rate, double confining_pressure, bool free_shear = false);
    /// All normal stresses held at -pressure, no shear strain.
    static MixedLoading isotropic(double pressure);
  };

  /// Voigt bulk modulus of a contact network of linear springs k at coordination Z and packing
  /// fraction phi: K = Z phi k / (6 pi R) in 3D, Z phi k / (2 pi t) in 2D (affine contact motion).
  template <int dim>
  double voigt_bulk_modulus(double z, double phi, double k, double r, double thickness);

  /// What the servo carries from step to step.
  template <int dim>
  struct ServoState
  {
    Mat<dim> rate     = Mat<dim>::Zero(); ///< strain rate applied by the last step
    Mat<dim> integral = Mat<dim>::Zero(); ///< integral part of the stress-controlled components
    double   modulus  = 0.0;              ///< K in use (estimated once when the loading gives 0)
  };

  /// The cell matrix of the next step under mixed control, from the stress of the last force pass
  /// (runs the force pass if needed).
  template <int dim, class Law>
  Mat<dim> mixed_control_step(DemSystem<dim, Law> &system, const MixedLoading<dim> &loading, ServoState<dim> &state);
} // namespace fe2dem::micro
