// Initial states: a jittered-lattice gas, tiling, the peers' text gas files, isotropic servo compaction.
#pragma once

#include <fe2dem/micro/dem_system.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace fe2dem::micro
{
  template <int dim>
  struct Packing
  {
    PeriodicCell<dim>     cell;
    std::vector<Vec<dim>> x;
    std::vector<double>   radius;
  };

  /// Uniform doubles in [0,1) from the standardized mt19937_64 sequence (same numbers on every platform).
  class Random
  {
  public:
    explicit Random(uint64_t seed) : engine_(seed) {}
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    uint64_t next() { return engine_(); }

  private:
    std::mt19937_64 engine_;
  };

  /// Radii of a packing: uniform in [r_min, r_max], lognormal (median, sigma of ln r) truncated to
  /// [r_min, r_max], or a list of values repeated over the particles.
  struct RadiusDistribution
  {
    enum Kind
    {
      uniform,
      lognormal,
      list
    } kind              = uniform;
    double r_min        = 0.9e-3, r_max = 1.1e-3;
    double median       = 1e-3, sigma = 0.1;
    std::vector<double> values;
  };
  /// n radii drawn from the distribution, reproducible from the seed.
  std::vector<double> draw_radii(std::size_t n, const RadiusDistribution &distribution, uint64_t seed);

  /// The same lattice gas for given radii.
  template <int dim>
  Packing<dim> lattice_gas(const std::vector<double> &radii, double packing_fraction, uint64_t seed,
                           double thickness = 1.0);

  /// n particles with radii uniform in [r_min, r_max] at the given packing fraction in a cubic (square)
  /// periodic cell, one per site of a simple cubic (square) lattice with random jitter, no overlaps
  /// (the construction of ../shared/peers/common/gen_init.py). 2D volumes use the thickness.
  template <int dim>
  Packing<dim> lattice_gas(std::size_t n, double r_min, double r_max, double packing_fraction, uint64_t seed,
                           double thickness = 1.0);

  /// The k^dim periodic replicas of a packing in a cell k times larger (memory order by replica).
  template <int dim>
  Packing<dim> tile(const Packing<dim> &packing, int k);

  /// Reads a peer gas file: the cube edge L on the first line, then "x y z r" per particle.
  Packing<3> read_peer_gas(const std::string &file);

  /// Reads a LAMMPS text dump with a cubic box and columns "id radius x y z ..." (the compacted states
  /// written by ../shared/peers/lammps/in.compress), so that fe2dem starts from the peers' packing.
  Packing<3> read_lammps_dump(const std::string &file);

  struct CompactionParameters
  {
    double target_pressure   = 1e5;  ///< Pa, positive in compression
    double pressure_tolerance = 0.01; ///< relative
    double unbalanced_tolerance = 0.01;
    double kinetic_ratio_tolerance = 1e-3; ///< kinetic / elastic energy
    double max_strain_per_step = 2e-5; ///< cap of |eps_dot| dt
    double response_steps      = 200;  ///< servo time constant in steps
    unsigned long max_steps    = 200000;
    unsigned      check_every  = 50;
  };

  struct CompactionReport
  {
    unsigned long steps = 0;
    bool          converged = false;
    double        pressure = 0, packing_fraction = 0, coordination = 0, unbalanced = 0, kinetic_ratio = 0;
  };

  /// Isotropic compaction of the periodic cell to the target pressure by the servo of mixed_loading.h
  /// (every normal stress controlled, no shear); stops when the pressure is within tolerance and the
  /// unbalanced-force and -torque ratios and the kinetic-to-elastic energy ratio are below their tolerances.
  template <int dim, class Law>
  CompactionReport compress_isotropic(DemSystem<dim, Law> &system, const CompactionParameters &parameters);

  struct RelaxationReport
  {
    unsigned long steps     = 0;
    bool          converged = false;
  };

  /// Runs at a fixed cell until the unbalanced-force and -torque ratios and the dashpots' share of the contact
  /// stress (Diagnostics::viscous_stress_ratio) are below unbalanced_tolerance and the kinetic energy
  /// below kinetic_ratio_tolerance times the elastic energy (checked every check_every steps, first
  /// before any step), or max_steps.
  template <int dim, class Law>
  RelaxationReport relax(DemSystem<dim, Law> &system, double unbalanced_tolerance, unsigned long max_steps,
                         unsigned check_every = 50, double kinetic_ratio_tolerance = HUGE_VAL);
} // namespace fe2dem::micro
