#include <fe2dem/micro/mixed_loading.h>
#include <fe2dem/micro/packing.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

namespace fe2dem::micro
{
  std::vector<double> draw_radii(std::size_t n, const RadiusDistribution &dist, uint64_t seed)
  {
    require(n > 0, "number of particles", static_cast<double>(n), "> 0");
    require(dist.r_min > 0.0, "minimum radius", dist.r_min, "> 0");
    require(dist.r_max >= dist.r_min, "maximum radius", dist.r_max, ">= the minimum radius");
    Random              rng(seed);
    std::vector<double> radii(n);
    switch (dist.kind)
      {
        case RadiusDistribution::uniform:
          for (auto &r : radii)
            r = rng.uniform(dist.r_min, dist.r_max);
          break;
        case RadiusDistribution::lognormal:
          require(dist.median > 0.0, "lognormal median", dist.median, "> 0");
          require(dist.sigma >= 0.0, "lognormal sigma", dist.sigma, ">= 0");
          {
            // the share of the lognormal inside [r_min, r_max]: Phi(b) - Phi(a), a, b the bounds of
            // ln(r / median) / sigma; below 1e-6 the rejection below would all but never end (issue 28:
            // radii given in mm with a median in m)
            const auto   Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
            const double a = std::log(dist.r_min / dist.median), b = std::log(dist.r_max / dist.median);
            const double share = dist.sigma > 0.0 ? Phi(b / dist.sigma) - Phi(a / dist.sigma) : (a <= 0.0 && b >= 0.0);
            if (!(share >= 1e-6))
              throw InputError("the lognormal radius distribution (median " + round_trip_string(dist.median) +
                               " m, sigma " + round_trip_string(dist.sigma) + ") puts a share of " +
                               round_trip_string(share) + " of its radii between the minimum radius " +
                               round_trip_string(dist.r_min) + " m and the maximum radius " +
                               round_trip_string(dist.r_max) + " m: they should bracket the median (in m)");
          }
          for (auto &r : radii)
            do // Box-Muller, truncated to [r_min, r_max] by rejection
              {
                const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
                r = dist.median * std::exp(dist.sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2));
              }
            while (r < dist.r_min || r > dist.r_max);
          break;
        case RadiusDistribution::list:
          if (dist.values.empty())
            throw InputError("parameter 'radius list' is empty: give at least one radius");
          for (double v : dist.values)
            require(v > 0.0, "radius list", v, "> 0 for every entry");
          for (std::size_t i = 0; i < n; ++i)
            radii[i] = dist.values[i % dist.values.size()];
          break;
      }
    return radii;
  }

  template <int dim>
  Packing<dim> lattice_gas(std::size_t n, double r_min, double r_max, double packing_fraction, uint64_t seed,
                           double thickness)
  {
    RadiusDistribution dist;
    dist.r_min = r_min, dist.r_max = r_max;
    return lattice_gas<dim>(draw_radii(n, dist, seed), packing_fraction, seed + 1, thickness);
  }

  template <int dim>
  Packing<dim> lattice_gas(const std::vector<double> &radii, double packing_fraction, uint64_t seed, double thickness)
  {
    const std::size_t n = radii.size();
    require(n > 0, "number of particles", static_cast<double>(n), "> 0");
    require(packing_fraction > 0.0 && packing_fraction < 1.0, "gas packing fraction", packing_fraction, "(0,1)");
    // a disk's volume is pi r^2 t: without this, t = 0 was reported as a packing fraction too high (issue 28)
    require(dim == 3 || thickness > 0.0, "thickness", thickness, "> 0 m (2D: the disks' thickness)");
    Random       rng(seed);
    Packing<dim> p;
    p.radius     = radii;
    double solid = 0.0, r_max = 0.0;
    for (double r : p.radius)
      {
        solid += Particles<dim>::volume(r, thickness);
        r_max = std::max(r_max, r);
      }
    const double volume = solid / packing_fraction / (dim == 2 ? thickness : 1.0);
    const double edge   = std::pow(volume, 1.0 / dim);
    int          side   = static_cast<int>(std::ceil(std::pow(static_cast<double>(n), 1.0 / dim) - 1e-9));
    std::size_t  sites  = 1;
    for (int k = 0; k < dim; ++k)
      sites *= side;
    const double spacing = edge / side;
    const double jitter  = 0.5 * (spacing - 2.0 * r_max) * 0.98;
    if (!(jitter > 0.0))
      throw InputError("gas packing fraction " + std::to_string(packing_fraction) +
                       " is too high for a lattice start with these radii; use a lower value");
    // n distinct sites: a random subset (partial Fisher-Yates) when the lattice has more sites than particles
    std::vector<std::size_t> site(sites);
    std::iota(site.begin(), site.end(), 0);
    if (sites > n)
      for (std::size_t k = 0; k < n; ++k)
        std::swap(site[k], site[k + rng.next() % (sites - k)]);
    std::sort(site.begin(), site.begin() + n);
    p.x.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      {
        std::size_t rest = site[k];
        for (int d = dim - 1; d >= 0; --d) // x slowest, as gen_init.py
          {
            p.x[k][d] = ((rest % side) + 0.5) * spacing + rng.uniform(-jitter, jitter);
            rest /= side;
          }
      }
    p.cell = PeriodicCell<dim>(edge * Mat<dim>::Identity());
    return p;
  }

  template <int dim>
  Packing<dim> tile(const Packing<dim> &packing, int k)
  {
    require(k >= 1, "tiling factor", k, ">= 1");
    Packing<dim>   out;
    const Mat<dim> H = packing.cell.matrix();
    int            copies = 1;
    for (int d = 0; d < dim; ++d)
      copies *= k;
    for (int c = 0; c < copies; ++c)
      {
        Vec<dim> shift;
        int      rest = c;
        for (int d = 0; d < dim; ++d)
          shift[d] = rest % k, rest /= k;
        const Vec<dim> offset = H * shift;
        for (std::size_t i = 0; i < packing.x.size(); ++i)
          {
            out.x.push_back(packing.x[i] + offset);
            out.radius.push_back(packing.radius[i]);
          }
      }
    out.cell = PeriodicCell<dim>(static_cast<double>(k) * H);
    return out;
  }

  Packing<3> read_peer_gas(const std::string &file)
  {
    std::ifstream in(file);
    if (!in)
      throw InputError("cannot open the gas file '" + file + "'");
    Packing<3>  p;
    std::string line;
    double      edge = 0.0;
    if (!std::getline(in, line) || !(std::istringstream(line) >> edge) || !(edge > 0.0))
      throw InputError(file + ":1: expected the cube edge length (> 0)");
    for (unsigned number = 2; std::getline(in, line); ++number)
      {
        if (line.find_first_not_of(" \t\r") == std::string::npos)
          continue;
        std::istringstream s(line);
        Vec<3>             x;
        double             r;
        if (!(s >> x[0] >> x[1] >> x[2] >> r) || !(r > 0.0))
          throw InputError(file + ":" + std::to_string(number) + ": expected 'x y z r' with r > 0");
        p.x.push_back(x);
        p.radius.push_back(r);
      }
    p.cell = PeriodicCell<3>(edge * Mat<3>::Identity());
    return p;
  }

  Packing<3> read_lammps_dump(const std::string &file)
  {
    std::ifstream in(file);
    if (!in)
      throw InputError("cannot open the LAMMPS dump '" + file + "'");
    Packing<3>  p;
    std::string line;
    std::size_t n = 0;
    double      lo = 0.0, hi = 0.0;
    bool        have_box = false;
    while (std::getline(in, line))
      {
        if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0)
          {
            if (!std::getline(in, line) || !(std::istringstream(line) >> n))
              throw InputError(file + ": unreadable atom count");
          }
        else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0)
          {
            for (int k = 0; k < 3; ++k)
              {
                double a, b;
                if (!std::getline(in, line) || !(std::istringstream(line) >> a >> b))
                  throw InputError(file + ": unreadable box bounds");
                if (k == 0)
                  lo = a, hi = b;
                else if (std::abs(b - a - (hi - lo)) > 1e-12 * (hi - lo))
                  throw InputError(file + ": the box is not a cube");
              }
            have_box = true;
          }
        else if (line.rfind("ITEM: ATOMS id radius x y z", 0) == 0)
          {
            for (std::size_t k = 0; k < n; ++k)
              {
                if (!std::getline(in, line))
                  throw InputError(file + ": " + std::to_string(k) + " atoms of " + std::to_string(n));
                std::istringstream s(line);
                long               id;
                double             r;
                Vec<3>             x;
                if (!(s >> id >> r >> x[0] >> x[1] >> x[2]) || !(r > 0.0))
                  throw InputError(file + ": bad atom line '" + line + "'");
                p.x.push_back(x - Vec<3>::Constant(lo));
                p.radius.push_back(r);
              }
          }
      }
    if (!have_box || p.x.empty())
      throw InputError(file + ": no box or no atoms (expected columns 'id radius x y z')");
    p.cell = PeriodicCell<3>((hi - lo) * Mat<3>::Identity());
    return p;
  }

  template <int dim, class Law>
  CompactionReport compress_isotropic(DemSystem<dim, Law> &system, const CompactionParameters &prm)
  {
    require(prm.target_pressure > 0.0, "target pressure", prm.target_pressure, "> 0 Pa");
    MixedLoading<dim> loading     = MixedLoading<dim>::isotropic(prm.target_pressure);
    loading.response_steps        = prm.response_steps;
    loading.max_strain_per_step   = prm.max_strain_per_step;
    ServoState<dim>  servo;
    CompactionReport report;
    for (; report.steps < prm.max_steps; ++report.steps)
      {
        const Mat<dim> H_next = mixed_control_step(system, loading, servo);
        system.advance(H_next);
        if (report.steps % prm.check_every == 0)
          {
            const auto d = system.diagnostics();
            if (std::abs(d.pressure - prm.target_pressure) < prm.pressure_tolerance * prm.target_pressure &&
                d.unbalanced_force_ratio < prm.unbalanced_tolerance &&
                d.unbalanced_torque_ratio < prm.unbalanced_tolerance && d.n_contacts > 0 &&
                d.kinetic_energy < prm.kinetic_ratio_tolerance * system.elastic_energy())
              {
                report.converged = true;
                ++report.steps;
                break;
              }
          }
      }
    system.compute_forces();
    const auto d            = system.diagnostics();
    report.pressure         = d.pressure;
    report.packing_fraction = d.packing_fraction;
    report.coordination     = d.coordination;
    report.unbalanced       = d.unbalanced_force_ratio;
    report.kinetic_ratio    = d.kinetic_energy / std::max(system.elastic_energy(), 1e-300);
    return report;
  }

  template <int dim, class Law>
  RelaxationReport relax(DemSystem<dim, Law> &system, double unbalanced_tolerance, unsigned long max_steps,
                         unsigned check_every, double kinetic_ratio_tolerance)
  {
    const Mat<dim>   H = system.cell().matrix();
    RelaxationReport report;
    for (;; ++report.steps)
      {
        if (report.steps % check_every == 0)
          {
            system.compute_forces(); // the next step reuses this force pass
            const auto d = system.diagnostics();
            // at rest: forces and torques balanced, no kinetic energy, and no dashpot force left in the contacts
            if (d.unbalanced_force_ratio < unbalanced_tolerance && d.unbalanced_torque_ratio < unbalanced_tolerance &&
                d.viscous_stress_ratio < unbalanced_tolerance &&
                (kinetic_ratio_tolerance == HUGE_VAL ||
                 d.kinetic_energy <= kinetic_ratio_tolerance * system.elastic_energy()))
              {
                report.converged = true;
                return report;
              }
          }
        if (report.steps == max_steps)
          return report;
        system.step(H);
      }
  }

  template Packing<2> lattice_gas<2>(std::size_t, double, double, double, uint64_t, double);
  template Packing<3> lattice_gas<3>(std::size_t, double, double, double, uint64_t, double);
  template Packing<2> lattice_gas<2>(const std::vector<double> &, double, uint64_t, double);
  template Packing<3> lattice_gas<3>(const std::vector<double> &, double, uint64_t, double);
  template Packing<2> tile<2>(const Packing<2> &, int);
  template Packing<3> tile<3>(const Packing<3> &, int);
#define FE2DEM_INSTANTIATE(dim, Law)                                                                               \
  template CompactionReport compress_isotropic<dim, Law>(DemSystem<dim, Law> &, const CompactionParameters &);      \
  template RelaxationReport relax<dim, Law>(DemSystem<dim, Law> &, double, unsigned long, unsigned, double);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
