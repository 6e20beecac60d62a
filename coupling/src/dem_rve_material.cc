#include <fe2dem/coupling/dem_rve_material.h>
#include <fe2dem/coupling/finite_strain.h>
#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/packing_file.h>
#include <fe2dem/micro/state_bytes.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>

namespace fe2dem::coupling
{
  using namespace micro;

  namespace
  {
    std::string three_digits(double x)
    {
      std::ostringstream out;
      out << std::setprecision(3) << x;
      return out.str();
    }

    /// Scalar fabric anisotropy from the deviatoric fabric F' = F - I/dim: 2D a = 2 (f1 - f2)
    /// (Rothenburg & Bathurst 1989, Geotechnique 39(4)), 3D a = sqrt(3/2 a':a') with a' = 15/2 F'
    /// (Ouadfel & Rothenburg 2001, Mech. Mater. 33).
    template <int dim>
    double fabric_anisotropy(const Mat<dim> &F)
    {
      const Mat<dim> dev  = F - F.trace() / dim * Mat<dim>::Identity();
      const double   norm = std::sqrt(dev.cwiseProduct(dev).sum());
      return dim == 2 ? 2.0 * std::sqrt(2.0) * norm : 7.5 * std::sqrt(1.5) * norm;
    }
  } // namespace

  template <int dim, class Law>
  DemPoint<dim, Law>::DemPoint(const Rve<dim, Law> &rve, ApartRule apart_rule)
    : rve_(rve)
    , setup_law_(rve.committed().law_parameters())
    , setup_integration_(rve.committed().integration_parameters())
    , apart_rule_(apart_rule)
  {}

  template <int dim, class Law>
  std::string DemPoint<dim, Law>::setup_differences() const
  {
    const auto &state = rve_.committed();
    std::string d     = law_parameter_differences<Law>(setup_law_, state.law_parameters(), "checkpoint");
    const std::string integration =
      integration_parameter_differences(setup_integration_, state.integration_parameters(), "checkpoint");
    if (!d.empty() && !integration.empty())
      d += ", ";
    return d + integration;
  }

  template <int dim, class Law>
  PointAnswer<dim> DemPoint<dim, Law>::convert(const RveResponse<dim> &r) const
  {
    PointAnswer<dim> a;
    a.stress  = symmetric_part<dim>(r.stress);
    a.status  = r.status == RveStatus::converged      ? MaterialStatus::converged
                : r.status == RveStatus::step_cap_reached ? MaterialStatus::not_converged
                                                          : MaterialStatus::failed;
    a.message = r.message;
    a.work    = static_cast<double>(r.steps);
    if (a.status != MaterialStatus::failed && came_apart(r.diagnostics))
      {
        if (apart_rule_ == ApartRule::stress_free)
          {
            // the documented rule `when the packing comes apart = stress free`: no network, no stress
            a.stress      = Tensor2<dim>{};
            a.status      = MaterialStatus::converged;
            a.apart       = true;
            a.stress_free = true;
            a.message     = "the RVE came apart: answered stress free";
            return a;
          }
        if (apart_rule_ == ApartRule::relaxed_stress)
          {
            // `relaxed stress`: the contacts' own stress, continuous across the threshold, which a
            // frictional packing at critical state straddles (2D disks: Z_m near d + 1, Rothenburg &
            // Kruyt 2004, IJSS 41); it is 0 once no contact is left
            a.apart = true;
            return a;
          }
        // A packing that came apart carries no stress: never average a zero in silently.
        a.status  = MaterialStatus::failed;
        a.message = r.diagnostics.n_contacts == 0
                      ? "the RVE lost all its contacts (the packing came apart under tension or dilation)"
                      : "the RVE came apart: " + std::to_string(r.diagnostics.n_contacts) +
                          " contacts left, mechanical coordination " +
                          three_digits(r.diagnostics.mechanical_coordination) + " below the " +
                          std::to_string(dim + 1) + " a rigid network needs";
      }
    return a;
  }

  template <int dim, class Law>
  void DemPoint<dim, Law>::set_kinematics(Kinematics kinematics)
  {
    finite_strain_ = kinematics == Kinematics::finite_strain;
    if (finite_strain_ && rve_.parameters().exponential_map)
      throw base::InputError("Material/DEM RVE/cell deformation = exp(strain) maps a small strain to the cell; with "
                             "Finite element/kinematics = finite strain the cell follows F itself: use I + strain");
  }

  template <int dim, class Law>
  PointAnswer<dim> DemPoint<dim, Law>::to_first_piola(PointAnswer<dim> a, const Mat<dim> &F) const
  {
    a.stress = first_piola_from_cauchy<dim>(to_matrix<dim>(a.stress), F);
    return a;
  }

  template <int dim, class Law>
  PointAnswer<dim> DemPoint<dim, Law>::apply(const Tensor2<dim> &strain)
  {
    PointAnswer<dim> a;
    if (finite_strain_)
      {
        const Mat<dim> F = deformation_gradient<dim>(strain);
        a                = to_first_piola(convert(rve_.apply_deformation(F)), F);
      }
    else
      a = convert(rve_.apply_strain(to_matrix<dim>(strain)));
    trial_steps_ = a.work;
    return a;
  }

  template <int dim, class Law>
  Tensor4<dim> DemPoint<dim, Law>::affine_tangent() const
  {
    const Tensor4<dim> c = rve_.trial().affine_stiffness();
    if (!finite_strain_)
      return c;
    const auto &state = rve_.trial();
    return piola_tangent_from_spatial<dim>(c, to_matrix<dim>(symmetric_part<dim>(state.diagnostics().stress)),
                                           state.cell().deformation());
  }

  template <int dim, class Law>
  std::optional<Tensor4<dim>> DemPoint<dim, Law>::relaxed_tangent() const
  {
    micro::DemSystem<dim, Law> state = rve_.trial(); // the force pass it may need runs on the copy
    const auto                 network = micro::network_tangent(state);
    if (!network.ok)
      return std::nullopt;
    if (finite_strain_) // dE of the network is l = dF F^-1
      return piola_tangent_from_velocity_gradient<dim>(Tensor4<dim>(network.relaxed),
                                                       to_matrix<dim>(symmetric_part<dim>(state.diagnostics().stress)),
                                                       state.cell().deformation());
    // the cell is driven to F = I + eps (exp(eps): the same to first order, F = I taken)
    const micro::Mat<dim> F =
      rve_.parameters().exponential_map ? micro::Mat<dim>::Identity() : state.cell().deformation();
    return Tensor4<dim>(micro::strain_tangent<dim>(network.relaxed, F));
  }

  template <int dim, class Law>
  std::optional<std::pair<PointAnswer<dim>, Tensor4<dim>>> DemPoint<dim, Law>::quiet_answer(const Tensor2<dim> &strain,
                                                                                            double margin) const
  {
    const auto &committed = rve_.committed();
    if (!network_)
      {
        DemSystem<dim, Law> copy = committed; // the network rebuilds the copy's Verlet list
        network_                 = std::make_shared<const ElasticNetwork<dim>>(elastic_network(copy));
      }
    if (!network_->tangent.ok)
      return std::nullopt;
    const Mat<dim> F_c = committed.cell().deformation();
    const Mat<dim> F   = finite_strain_ ? deformation_gradient<dim>(strain)
                                        : deformation_for<dim>(to_matrix<dim>(strain), rve_.parameters().exponential_map);
    if (!F.allFinite())
      return std::nullopt;
    const Mat<dim> dE = (F - F_c) * F_c.inverse(); // the cell's displacement gradient, current configuration
    if (!elastic_violation<dim>(*network_, dE, margin).empty())
      return std::nullopt;
    // sigma = sigma_c + (d sigma / dE) : dE, the network's linear response (network_tangent.h)
    const Tensor4<dim> &C     = network_->tangent.relaxed;
    Mat<dim>            sigma = to_matrix<dim>(symmetric_part<dim>(committed.stress())); // = diagnostics().stress
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int e = 0; e < dim; ++e)
          for (int f = 0; f < dim; ++f)
            sigma(a, b) += C[((a * dim + b) * dim + e) * dim + f] * dE(e, f);
    sigma = 0.5 * (sigma + sigma.transpose());
    PointAnswer<dim> answer;
    answer.status = MaterialStatus::converged;
    answer.work   = 0;
    if (finite_strain_)
      {
        answer.stress = first_piola_from_cauchy<dim>(sigma, F);
        return std::make_pair(answer, piola_tangent_from_velocity_gradient<dim>(C, sigma, F));
      }
    answer.stress = symmetric_part<dim>(sigma);
    // d eps = dF, dE = d eps F_c^-1 (exp(eps): the same to first order)
    return std::make_pair(answer, Tensor4<dim>(micro::strain_tangent<dim>(C, F_c)));
  }

  template <int dim, class Law>
  PointAnswer<dim> DemPoint<dim, Law>::probe(const Tensor2<dim> &strain) const
  {
    if (finite_strain_)
      {
        const Mat<dim> F = deformation_gradient<dim>(strain);
        return to_first_piola(convert(rve_.probe_deformation(F)), F);
      }
    return convert(rve_.probe(to_matrix<dim>(strain)));
  }

  template <int dim, class Law>
  PointAnswer<dim> DemPoint<dim, Law>::committed_answer() const
  {
    RveResponse<dim> r;
    r.diagnostics = rve_.committed().diagnostics();
    r.stress      = r.diagnostics.stress;
    r.status      = RveStatus::converged;
    if (finite_strain_)
      return to_first_piola(convert(r), rve_.committed().cell().deformation());
    return convert(r);
  }

  template <int dim, class Law>
  void DemPoint<dim, Law>::commit()
  {
    rve_.commit();
    network_.reset();
    committed_steps_ = trial_steps_;
  }

  template <int dim, class Law>
  std::vector<char> DemPoint<dim, Law>::save() const
  {
    std::vector<char> bytes = save_state_bytes(rve_.committed());
    const char       *p     = reinterpret_cast<const char *>(&committed_steps_);
    bytes.insert(bytes.end(), p, p + sizeof committed_steps_);
    return bytes;
  }

  template <int dim, class Law>
  void DemPoint<dim, Law>::load(const std::vector<char> &bytes)
  {
    DemSystem<dim, Law> state = rve_.committed();
    committed_steps_          = load_point_bytes(bytes, state);
    rve_.restore_committed(state);
    network_.reset();
    trial_steps_ = committed_steps_;
  }

  template <int dim, class Law>
  std::vector<std::string> DemPoint<dim, Law>::diagnostic_names()
  {
    return {"mean_stress_p", "deviatoric_stress_q", "coordination", "mechanical_coordination", "packing_fraction",
            "fabric_anisotropy", "sliding_fraction", "dem_steps", "boundary_work_density"};
  }

  template <int dim, class Law>
  void DemPoint<dim, Law>::diagnostics(double *v) const
  {
    const auto d = rve_.committed().diagnostics();
    v[0]         = d.pressure;
    v[1]         = deviatoric_q<dim>(d.stress);
    v[2]         = d.coordination;
    v[3]         = d.mechanical_coordination;
    v[4]         = d.packing_fraction;
    v[5]         = fabric_anisotropy<dim>(d.fabric);
    v[6]         = d.n_contacts ? static_cast<double>(d.n_sliding) / d.n_contacts : 0.0;
    v[7]         = committed_steps_;
    // int V sigma : L dt / V since the preparation (Integration/energy tracking = true; else 0): the
    // RVE side of the Hill-Mandel check
    v[8] = rve_.committed().energy_balance().boundary_work / rve_.committed().rve_volume();
  }

  namespace
  {
    std::uint64_t mix(std::uint64_t x)
    {
      // splitmix64 finalizer (Steele, Lea & Flood 2014): a seed per material point
      x += 0x9e3779b97f4a7c15ull;
      x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
      x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
      return x ^ (x >> 31);
    }

  } // namespace

  unsigned ensemble_member(const DemRveParameters &p, const MaterialPointId &id, const std::array<double, 3> &x)
  {
    if (!(p.ensemble_block_size > 0))
      return mix(id.cell * 64 + id.q) % p.ensemble_size;
    std::uint64_t h = 0;
    for (double c : x)
      {
        // clamped into int64's range: a block size absurdly small against x saturates instead of overflowing
        const double block = std::clamp(std::floor(c / p.ensemble_block_size), -9.0e18, 9.0e18);
        h                  = mix(h ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(block)));
      }
    return h % p.ensemble_size;
  }

  namespace
  {
    template <int dim, class Law>
    Rve<dim, Law> prepare(const DemRveParameters &p, const typename Law::Parameters &law, std::uint64_t seed,
                          PointStates states)
    {
      IntegrationParameters ip = p.integration;
      Packing<dim>          packing;
      if (p.packing == "file")
        packing = read_packing<dim>(p.packing_file);
      else
        {
          RadiusDistribution radii;
          radii.r_min = p.r_min, radii.r_max = p.r_max;
          packing = lattice_gas<dim>(draw_radii(p.n_particles, radii, seed), p.gas_fraction, seed + 1, ip.thickness);
        }
      typename Law::Parameters compaction_law = law;
      compaction_law.friction                 = p.compaction_friction;
      ip.local_damping                        = p.compaction_damping;
      DemSystem<dim, Law> system(packing.cell, packing.x, packing.radius, compaction_law, ip);
      if (p.packing == "generate" && states == PointStates::prepared)
        {
          CompactionParameters cp;
          cp.target_pressure = p.preparation_pressure;
          const auto report  = compress_isotropic(system, cp);
          if (!report.converged)
            throw InputError("Material/DEM RVE: the compaction to the preparation pressure did not converge in " +
                             std::to_string(report.steps) + " steps (raise the number of particles or the gas "
                             "packing fraction, or lower the time step)");
        }
      system.zero_velocities();
      system.reset_energy_balance(); // the boundary work counts from the prepared state
      system.set_law_parameters(law);
      system.set_local_damping(p.loading_damping);
      system.compute_forces();
      return Rve<dim, Law>(system, p.rve);
    }

    template <int dim, class Law>
    std::unique_ptr<MaterialEvaluator<dim>> make_pool(const DemRveParameters &p, const typename Law::Parameters &law,
                                                      MPI_Comm comm, PointStates states)
    {
      // Prepared packings, shared by the points that use the same seed.
      auto cache = std::make_shared<std::map<std::uint64_t, Rve<dim, Law>>>();
      auto get   = [p, law, cache, states](std::uint64_t seed) -> const Rve<dim, Law> & {
        auto it = cache->find(seed);
        if (it == cache->end())
          it = cache->emplace(seed, prepare<dim, Law>(p, law, seed, states)).first;
        return it->second;
      };
      if (p.initialisation == "one packing" || p.packing == "file")
        get(p.seed); // every rank prepares it now, so that bad input stops every rank at once
      auto make_factory = [p, law, get](PointStates states) {
        return [p, law, get, states](const MaterialPointId &id, const std::array<double, 3> &x) {
          typename Law::Parameters point_law = law;
          double                   factor    = 1;
          if (p.friction_factor_at)
            {
              factor = p.friction_factor_at(x);
              if (!(factor >= 0) || !std::isfinite(factor))
                {
                  std::ostringstream s;
                  s << "Material/DEM RVE/friction factor = '" << p.friction_factor << "' is " << factor << " at ("
                    << x[0] << ", " << x[1] << ", " << x[2] << "): it must be finite and >= 0";
                  throw InputError(s.str());
                }
              point_law.friction *= factor;
            }
          std::uint64_t seed = p.seed;
          if (p.packing == "generate" && p.initialisation == "ensemble")
            seed = p.seed + 1000 * ensemble_member(p, id, x);
          else if (p.packing == "generate" && p.initialisation == "per point")
            {
              // Used once: not cached, the point holds the only copy.
              seed = p.seed + 1000 * (1 + mix(id.cell * 64 + id.q) % 1000000007ull);
              return DemPoint<dim, Law>(prepare<dim, Law>(p, point_law, seed, states), p.apart_rule);
            }
          if (factor == 1)
            return DemPoint<dim, Law>(get(seed), p.apart_rule);
          DemSystem<dim, Law> system = get(seed).committed(); // the shared packing with this point's friction
          system.set_law_parameters(point_law);
          system.compute_forces();
          return DemPoint<dim, Law>(Rve<dim, Law>(system, p.rve), p.apart_rule);
        };
      };
      PoolParameters pool = p.pool;
      pool.work_name      = "dem_steps";
      auto points = std::make_unique<PointPool<dim, DemPoint<dim, Law>>>(comm, make_factory(states), pool,
                                                                         "dem rve (" + std::string(Law::name) + ")");
      // A point moved to this rank is overwritten by its state: its own packing is not compacted first
      points->set_loading_factory(make_factory(PointStates::from_checkpoint));
      return points;
    }
  } // namespace

  template <int dim>
  std::unique_ptr<MaterialEvaluator<dim>> make_dem_rve_material(const DemRveParameters &p, MPI_Comm comm,
                                                                PointStates states)
  {
    p.rve.validate();
    return with_contact_law(p.contact_law, [&](auto law, const auto &parameters) {
      return make_pool<dim, decltype(law)>(p, parameters, comm, states);
    });
  }

  template <int dim, class Law>
  double load_point_bytes(const std::vector<char> &bytes, DemSystem<dim, Law> &system)
  {
    double steps = 0; // DemPoint::save: the state, then the steps of the committed answer
    if (bytes.size() < sizeof steps)
      throw std::runtime_error("DEM point state too short");
    std::memcpy(&steps, bytes.data() + bytes.size() - sizeof steps, sizeof steps);
    load_state_bytes(system, std::vector<char>(bytes.begin(), bytes.end() - sizeof steps));
    return steps;
  }

#define FE2DEM_INSTANTIATE(dim, Law) \
  template class DemPoint<dim, Law>; \
  template double load_point_bytes<dim, Law>(const std::vector<char> &, DemSystem<dim, Law> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
  template std::unique_ptr<MaterialEvaluator<2>> make_dem_rve_material<2>(const DemRveParameters &, MPI_Comm, PointStates);
  template std::unique_ptr<MaterialEvaluator<3>> make_dem_rve_material<3>(const DemRveParameters &, MPI_Comm, PointStates);
} // namespace fe2dem::coupling
