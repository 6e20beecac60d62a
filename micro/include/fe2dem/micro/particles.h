// Particle state as a structure of arrays (DESIGN.md): 2D disks (cylinders of a given thickness) and 3D spheres.
#pragma once

#include <fe2dem/micro/types.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace fe2dem::micro
{
  template <int dim>
  struct Particles
  {
    std::vector<Vec<dim>> s;         ///< reduced positions (wrapped into [0,1) at list rebuilds)
    std::vector<Vec<dim>> x;         ///< real positions H s, refreshed every step
    std::vector<Vec<dim>> v;         ///< velocity fluctuation about the affine field L x
    std::vector<Rot<dim>> omega;     ///< angular velocity fluctuation about the cell spin
    std::vector<Vec<dim>> force;     ///< net contact force of the last force pass
    std::vector<Rot<dim>> torque;    ///< net contact torque of the last force pass
    std::vector<double>   radius;
    std::vector<double>   mass, inv_mass, inv_inertia;
    std::vector<uint32_t> id;        ///< original index, kept through spatial re-sorting

    std::size_t size() const { return radius.size(); }

    /// Mass and moment of inertia: spheres m = 4/3 pi rho r^3, I = 2/5 m r^2; disks are cylinders of the
    /// given thickness, m = pi rho r^2 t, I = 1/2 m r^2.
    static double particle_mass(double radius, double density, double thickness)
    {
      return dim == 3 ? density * 4.0 / 3.0 * M_PI * radius * radius * radius
                      : density * M_PI * radius * radius * thickness;
    }
    static double inertia_factor() { return dim == 3 ? 0.4 : 0.5; }
    static double volume(double radius, double thickness)
    {
      return dim == 3 ? 4.0 / 3.0 * M_PI * radius * radius * radius : M_PI * radius * radius * thickness;
    }

    void resize(std::size_t n)
    {
      s.resize(n);
      x.resize(n);
      v.assign(n, Vec<dim>::Zero());
      omega.assign(n, RotationTraits<dim>::zero());
      force.assign(n, Vec<dim>::Zero());
      torque.assign(n, RotationTraits<dim>::zero());
      radius.resize(n);
      mass.resize(n);
      inv_mass.resize(n);
      inv_inertia.resize(n);
      id.resize(n);
    }

    void set_material(double density, double thickness)
    {
      for (std::size_t i = 0; i < size(); ++i)
        {
          mass[i]        = particle_mass(radius[i], density, thickness);
          inv_mass[i]    = 1.0 / mass[i];
          inv_inertia[i] = 1.0 / (inertia_factor() * mass[i] * radius[i] * radius[i]);
        }
    }

    /// Applies a permutation: new index k holds old particle order[k].
    void permute(const std::vector<uint32_t> &order)
    {
      auto apply = [&](auto &a) {
        auto b = a;
        for (std::size_t k = 0; k < order.size(); ++k)
          b[k] = a[order[k]];
        a.swap(b);
      };
      apply(s), apply(x), apply(v), apply(omega), apply(force), apply(torque);
      apply(radius), apply(mass), apply(inv_mass), apply(inv_inertia), apply(id);
    }
  };
} // namespace fe2dem::micro
