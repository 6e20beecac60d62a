#include <fe2dem/micro/mixed_loading.h>

#include <algorithm>
#include <numeric>

namespace fe2dem::micro
{
  template <int dim>
  void MixedLoading<dim>::validate() const
  {
    require(modulus >= 0.0, "servo modulus", modulus, ">= 0 Pa (0: estimate)");
    require(response_steps >= 1.0, "servo response steps", response_steps, ">= 1");
    require(max_strain_per_step > 0.0 && max_strain_per_step < 0.01, "maximum strain per step", max_strain_per_step,
            "(0, 0.01)");
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        if (stress_controlled(a, b) != stress_controlled(b, a))
          throw InputError("mixed loading: component (" + std::to_string(a) + "," + std::to_string(b) +
                           ") and its transpose must be controlled alike (the strain rate is symmetric)");
  }

  template <int dim>
  MixedLoading<dim> MixedLoading<dim>::triaxial(double axial_rate, double confining_pressure, bool free_shear)
  {
    MixedLoading<dim> m;
    m.strain_rate(0, 0) = axial_rate;
    for (int k = 1; k < dim; ++k)
      {
        m.stress_controlled(k, k) = true;
        m.target_stress(k, k)     = -confining_pressure;
      }
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        if (a != b)
          m.stress_controlled(a, b) = free_shear; // target 0
    return m;
  }

  template <int dim>
  MixedLoading<dim> MixedLoading<dim>::isotropic(double pressure)
  {
    MixedLoading<dim> m;
    for (int k = 0; k < dim; ++k)
      {
        m.stress_controlled(k, k) = true;
        m.target_stress(k, k)     = -pressure;
      }
    return m;
  }

  template <int dim>
  double voigt_bulk_modulus(double z, double phi, double k, double r, double thickness)
  {
    return dim == 3 ? z * phi * k / (6.0 * M_PI * r) : z * phi * k / (2.0 * M_PI * thickness);
  }

  template <int dim, class Law>
  Mat<dim> mixed_control_step(DemSystem<dim, Law> &system, const MixedLoading<dim> &loading, ServoState<dim> &state)
  {
    system.compute_forces();
    if (state.modulus == 0.0)
      state.modulus = loading.modulus;
    if (state.modulus == 0.0) // once per servo run, not per step
      {
        const auto  &r      = system.particles().radius;
        const double r_mean = std::accumulate(r.begin(), r.end(), 0.0) / r.size();
        const double k      = Law::normal_stiffness(system.law_parameters(), 0.5 * r_mean, 0.01 * r_mean);
        state.modulus = voigt_bulk_modulus<dim>(2.0 * dim, 0.6, k, r_mean, system.integration_parameters().thickness);
      }
    const double modulus = state.modulus;
    const double   dt    = system.time_step();
    const double   tau   = loading.response_steps * dt;
    const double   cap   = loading.max_strain_per_step / dt;
    const Mat<dim> sigma = system.boundary_stress();
    state.rate = loading.strain_rate; // strain-controlled components (a velocity gradient, e.g. simple shear)
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b)
        if (loading.stress_controlled(a, b))
            {
              // the servo acts on sym(sigma) for a shear component
              const double e       = (loading.target_stress(a, b) - 0.5 * (sigma(a, b) + sigma(b, a))) / modulus;
              const double desired = e / tau + state.integral(a, b);
              const double r       = std::clamp(desired, -cap, cap);
              if (r == desired) // conditional integration: no wind-up while the rate is capped
                state.integral(a, b) = state.integral(b, a) = state.integral(a, b) + e * dt / (4.0 * tau * tau);
              state.rate(a, b) = state.rate(b, a) = r;
            }
    const Mat<dim> H = system.cell().matrix();
    return H + dt * state.rate * H; // a' = (I + eps_dot dt) a
  }

  template struct MixedLoading<2>;
  template struct MixedLoading<3>;
  template double voigt_bulk_modulus<2>(double, double, double, double, double);
  template double voigt_bulk_modulus<3>(double, double, double, double, double);
#define FE2DEM_INSTANTIATE(dim, Law)                                                                               \
  template Mat<dim> mixed_control_step<dim, Law>(DemSystem<dim, Law> &, const MixedLoading<dim> &, ServoState<dim> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
