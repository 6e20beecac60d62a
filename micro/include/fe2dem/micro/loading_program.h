// The loading programs of fe2dem-rve, as a registry: adding a program = one struct here and one row in
// LoadingPrograms. A program drives the cell step by step after the preparation: drive() gives the
// cell matrix of step k = 1 .. n_steps() from the system's state (mixed control, or a prescribed
// path H = F(t) H0 evaluated from t, never accumulated). The strain path is the one program of
// increments instead (`increments`): each increment is driven from the committed state and relaxed,
// as the FE2 coupling drives an RVE (micro::Rve); fe2dem-rve runs it with its strain table.
#pragma once

#include <fe2dem/micro/mixed_loading.h>
#include <fe2dem/micro/registry.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <tuple>
#include <type_traits>
#include <utility>

namespace fe2dem::micro
{
  /// What the prm's Loading subsection gives a program.
  struct LoadingSettings
  {
    double        confining_pressure = 1e5; ///< Pa
    double        strain_rate        = 1.0; ///< 1/s, axial compression or shear rate
    double        target_strain      = 0.1; ///< axial strain or shear strain gamma at the end
    unsigned long max_steps          = 1000000;
    bool          free_shear         = false; ///< triaxial: shear stresses at zero instead of shear strains
  };

  /// The cell matrix of step k from the system (the force pass may run in it).
  template <int dim, class Law>
  using StepDrive = std::function<Mat<dim>(DemSystem<dim, Law> &system, unsigned long k)>;

  namespace programs
  {
    /// Steps to reach the target strain at the rate (the strain-driven programs).
    inline unsigned long steps_to_target(const LoadingSettings &s, double dt)
    {
      return static_cast<unsigned long>(std::ceil(s.target_strain / (s.strain_rate * dt)));
    }

    /// A program under mixed strain/stress control (mixed_loading.h).
    template <int dim, class Law>
    StepDrive<dim, Law> servo(const MixedLoading<dim> &mixed)
    {
      return [mixed, servo = ServoState<dim>{}](DemSystem<dim, Law> &system, unsigned long) mutable {
        return mixed_control_step(system, mixed, servo);
      };
    }

    struct None
    {
      static constexpr const char *name        = "none";
      static constexpr const char *description = "the prepared packing only";
      static constexpr bool        increments = false, strain_driven = false, confined = false;
      static unsigned long         n_steps(const LoadingSettings &, double) { return 0; }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &, const Mat<dim> &H0)
      {
        return [H0](DemSystem<dim, Law> &, unsigned long) { return H0; };
      }
    };

    struct IsotropicCompression
    {
      static constexpr const char *name        = "isotropic compression";
      static constexpr const char *description = "to the confining pressure, 20000 steps at most";
      static constexpr bool        increments = false, strain_driven = false, confined = true;
      static unsigned long n_steps(const LoadingSettings &s, double) { return std::min<unsigned long>(s.max_steps, 20000); }
      template <int dim>
      static MixedLoading<dim> control(const LoadingSettings &s)
      {
        return MixedLoading<dim>::isotropic(s.confining_pressure);
      }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &s, const Mat<dim> &)
      {
        return servo<dim, Law>(control<dim>(s));
      }
    };

    struct Triaxial
    {
      static constexpr const char *name = "triaxial";
      static constexpr const char *description =
        "drained triaxial (3D) / biaxial plane strain (2D) compression along x at constant confinement";
      static constexpr bool increments = false, strain_driven = true, confined = true;
      static unsigned long  n_steps(const LoadingSettings &s, double dt) { return steps_to_target(s, dt); }
      template <int dim>
      static MixedLoading<dim> control(const LoadingSettings &s)
      {
        return MixedLoading<dim>::triaxial(-s.strain_rate, s.confining_pressure, s.free_shear);
      }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &s, const Mat<dim> &)
      {
        return servo<dim, Law>(control<dim>(s));
      }
    };

    struct SimpleShear
    {
      static constexpr const char *name        = "simple shear";
      static constexpr const char *description = "gamma_xy at constant sigma_yy";
      static constexpr bool        increments = false, strain_driven = true, confined = true;
      static unsigned long         n_steps(const LoadingSettings &s, double dt) { return steps_to_target(s, dt); }
      template <int dim>
      static MixedLoading<dim> control(const LoadingSettings &s)
      {
        MixedLoading<dim> mixed;
        mixed.strain_rate(0, 1)       = s.strain_rate; // L = gamma_dot e_x (x) e_y
        mixed.stress_controlled(1, 1) = true;
        mixed.target_stress(1, 1)     = -s.confining_pressure;
        return mixed;
      }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &s, const Mat<dim> &)
      {
        return servo<dim, Law>(control<dim>(s));
      }
    };

    struct ConstantVolumeShear
    {
      static constexpr const char *name        = "constant volume shear";
      static constexpr const char *description = "isochoric F = I + gamma e_x e_y";
      static constexpr bool        increments = false, strain_driven = true, confined = false;
      static unsigned long         n_steps(const LoadingSettings &s, double dt) { return steps_to_target(s, dt); }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &s, const Mat<dim> &H0)
      {
        return [rate = s.strain_rate, H0](DemSystem<dim, Law> &system, unsigned long k) {
          system.compute_forces();
          Mat<dim> F = Mat<dim>::Identity();
          F(0, 1)    = rate * system.time_step() * k; // evaluated from the path
          return Mat<dim>(F * H0);
        };
      }
    };

    struct StrainPath
    {
      static constexpr const char *name = "strain path";
      static constexpr const char *description =
        "the target strain tensor (or a strain path file) in increments, each driven from the committed "
        "state and relaxed to the quasi-static criteria (what the FE2 coupling asks of an RVE)";
      static constexpr bool increments = true, strain_driven = false, confined = false;
      static unsigned long  n_steps(const LoadingSettings &, double) { return 0; }
      template <int dim, class Law>
      static StepDrive<dim, Law> drive(const LoadingSettings &, const Mat<dim> &H0)
      {
        return [H0](DemSystem<dim, Law> &, unsigned long) { return H0; }; // not driven by steps
      }
    };

    /// The programs of full deformation gradients (issue 27): increments as the strain path, each cell
    /// target F reached along the constant velocity gradient from the committed one (Rve::apply_deformation),
    /// F not symmetrised, so that rotations are imposed; fe2dem-rve computes the targets.
    template <const char *const &name_, const char *const &description_>
    struct DeformationProgram : StrainPath
    {
      static constexpr const char *name = name_, *description = description_;
      static constexpr bool        deformation_gradient = true;
    };
    inline constexpr const char *deformation_path_name = "deformation path";
    inline constexpr const char *deformation_path_description =
      "the full deformation gradients F of a table (deformation path file), in increments as the strain path";
    inline constexpr const char *velocity_gradient_name = "velocity gradient";
    inline constexpr const char *velocity_gradient_description =
      "F = exp(L t) for the constant velocity gradient L held for 'duration', in increments";
    inline constexpr const char *rotation_name = "rotation";
    inline constexpr const char *rotation_description =
      "a rigid rotation F = exp(W t) by 'rotation angle' about 'rotation axis', in increments";
    using DeformationPath  = DeformationProgram<deformation_path_name, deformation_path_description>;
    using VelocityGradient = DeformationProgram<velocity_gradient_name, velocity_gradient_description>;
    using Rotation         = DeformationProgram<rotation_name, rotation_description>;
  } // namespace programs

  /// Whether a program drives full deformation gradients (apply_deformation) rather than strains.
  template <class Program, class = void>
  struct drives_deformation_gradient : std::false_type
  {};
  template <class Program>
  struct drives_deformation_gradient<Program, std::void_t<decltype(Program::deformation_gradient)>> : std::true_type
  {};

  /// The mixed control of a servo-driven program (a static control<dim>(settings)), whose stress targets
  /// the end of the program is checked against; none (no stress controlled) for the others.
  template <class Program, int dim, class = void>
  struct has_stress_control : std::false_type
  {};
  template <class Program, int dim>
  struct has_stress_control<Program, dim,
                            std::void_t<decltype(Program::template control<dim>(std::declval<const LoadingSettings &>()))>>
    : std::true_type
  {};
  template <class Program, int dim>
  MixedLoading<dim> stress_control(const LoadingSettings &s)
  {
    if constexpr (has_stress_control<Program, dim>::value)
      return Program::template control<dim>(s);
    else
      return MixedLoading<dim>{};
  }

  /// The largest |sigma - target| over the stress-controlled components, relative to the largest target
  /// (at least the mean stress |tr sigma| / dim); 0 when nothing is stress-controlled.
  template <int dim>
  double stress_target_miss(const MixedLoading<dim> &control, const Mat<dim> &stress)
  {
    double miss = 0, scale = std::abs(stress.trace()) / dim;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        if (control.stress_controlled(a, b))
          {
            miss  = std::max(miss, std::abs(stress(a, b) - control.target_stress(a, b)));
            scale = std::max(scale, std::abs(control.target_stress(a, b)));
          }
    return miss > 0 ? miss / std::max(scale, 1e-300) : 0.0;
  }

  /// The registry, in the order of the prm selection.
  using LoadingPrograms = std::tuple<programs::None, programs::IsotropicCompression, programs::Triaxial,
                                     programs::SimpleShear, programs::ConstantVolumeShear, programs::StrainPath,
                                     programs::DeformationPath, programs::VelocityGradient, programs::Rotation>;

  /// "none|isotropic compression|...", for the prm selection.
  inline std::string loading_program_names() { return registry_names<LoadingPrograms>(); }

  /// "name: description; ..." for the prm documentation.
  inline std::string loading_program_descriptions()
  {
    std::string text;
    std::apply(
      [&](auto... row) {
        ((text += (text.empty() ? "" : "; ") + std::string(decltype(row)::name) + ": " + decltype(row)::description), ...);
      },
      LoadingPrograms{});
    return text;
  }

  /// Calls visitor(Program{}) for the program named `name` (InputError listing the names otherwise).
  template <class Visitor>
  decltype(auto) with_loading_program(const std::string &name, Visitor &&visitor)
  {
    return with_registry_row<LoadingPrograms>(name, "loading program", std::forward<Visitor>(visitor));
  }
} // namespace fe2dem::micro
