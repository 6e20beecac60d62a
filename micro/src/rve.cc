#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/rve.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>

namespace fe2dem::micro
{
  void RveParameters::validate() const
  {
    require(loading_steps >= 1, "loading steps", static_cast<double>(loading_steps), ">= 1");
    require(unbalanced_tolerance > 0.0, "unbalanced force tolerance", unbalanced_tolerance, "> 0");
    require(kinetic_ratio_tolerance > 0.0, "kinetic energy ratio tolerance", kinetic_ratio_tolerance, "> 0");
    require(check_every >= 1, "check every", check_every, ">= 1");
    require(loading_strain_rate >= 0.0 && std::isfinite(loading_strain_rate), "loading strain rate",
            loading_strain_rate, ">= 0 (0: loading steps)");
    require(loading_inertial_number >= 0.0 && std::isfinite(loading_inertial_number), "loading inertial number",
            loading_inertial_number, ">= 0 (0: loading steps)");
    if (loading_strain_rate > 0.0 && loading_inertial_number > 0.0)
      throw InputError("parameters 'loading strain rate' and 'loading inertial number' both set: the drive's steps "
                       "follow one of them (set the other to 0)");
  }

  unsigned long RveParameters::steps_for(double largest_strain_change, double time_step, double inertial_time) const
  {
    const bool   inertial = loading_inertial_number > 0.0 && inertial_time > 0.0;
    if (loading_strain_rate <= 0.0 && !inertial)
      return loading_steps;
    const double rate  = inertial ? loading_inertial_number / inertial_time : loading_strain_rate;
    const double steps = std::ceil(largest_strain_change / (rate * time_step));
    const double most  = inertial ? static_cast<double>(loading_steps) : 1e12;
    return steps < 1.0 ? 1ul : steps > most ? static_cast<unsigned long>(most) : static_cast<unsigned long>(steps);
  }

  template <int dim, class Law>
  double inertial_time(const DemSystem<dim, Law> &system)
  {
    const double p = -system.stress().trace() / dim;
    const auto  &radius = system.particles().radius;
    if (!(p > 0.0) || radius.empty())
      return 0.0;
    double sum = 0.0;
    for (const double r : radius)
      sum += r;
    const double diameter = 2.0 * sum / static_cast<double>(radius.size());
    return diameter * std::sqrt(system.integration_parameters().density / p);
  }

  namespace
  {
    /// f applied to the eigenvalues of a symmetric matrix (deterministic: the same input, the same bits)
    template <int dim, class Function>
    Mat<dim> spectral(const Mat<dim> &symmetric, Function f)
    {
      const Eigen::SelfAdjointEigenSolver<Mat<dim>> eigen(symmetric);
      Mat<dim>                                      diagonal = Mat<dim>::Zero();
      for (int i = 0; i < dim; ++i)
        diagonal(i, i) = f(eigen.eigenvalues()(i));
      return eigen.eigenvectors() * diagonal * eigen.eigenvectors().transpose();
    }
  } // namespace

  template <int dim>
  Mat<dim> deformation_for(const Mat<dim> &strain, bool exponential_map)
  {
    const Mat<dim> e = 0.5 * (strain + strain.transpose());
    return exponential_map ? spectral<dim>(e, [](double x) { return std::exp(x); }) : Mat<dim>(Mat<dim>::Identity() + e);
  }

  template <int dim>
  Mat<dim> strain_of(const Mat<dim> &F, bool exponential_map)
  {
    const Mat<dim> s = 0.5 * (F + F.transpose());
    return exponential_map ? spectral<dim>(s, [](double x) { return std::log(x); }) : Mat<dim>(s - Mat<dim>::Identity());
  }
  template <int dim>
  Mat<dim> hencky_strain(const Mat<dim> &F)
  {
    return spectral<dim>(F * F.transpose(), [](double x) { return 0.5 * std::log(x); });
  }

  template <int dim>
  Mat<dim> polar_rotation(const Mat<dim> &F)
  {
    if (F == F.transpose())
      return Mat<dim>::Identity();
    const Eigen::JacobiSVD<Mat<dim>> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
    return svd.matrixU() * svd.matrixV().transpose();
  }
  template Mat<2> hencky_strain<2>(const Mat<2> &);
  template Mat<3> hencky_strain<3>(const Mat<3> &);
  template Mat<2> polar_rotation<2>(const Mat<2> &);
  template Mat<3> polar_rotation<3>(const Mat<3> &);
  template Mat<2> deformation_for<2>(const Mat<2> &, bool);
  template Mat<3> deformation_for<3>(const Mat<3> &, bool);
  template Mat<2> strain_of<2>(const Mat<2> &, bool);
  template Mat<3> strain_of<3>(const Mat<3> &, bool);

  template <int dim, class Law>
  Rve<dim, Law>::Rve(const DemSystem<dim, Law> &prepared, const RveParameters &parameters)
    : committed_(prepared), trial_(prepared), parameters_(parameters)
  {
    parameters_.validate();
    committed_.cell().reset_reference(committed_.cell().matrix());
    trial_ = committed_;
  }

  template <int dim, class Law>
  typename Rve<dim, Law>::Predictor Rve<dim, Law>::predict(DemSystem<dim, Law> &system, const Mat<dim> &F_target,
                                                          const Mat<dim> &F_start, unsigned long n)
  {
    Predictor           rates;
    ElasticNetwork<dim> network = relaxed_network(system);
    if (!network.tangent.ok)
      return rates;
    // the cell's displacement gradient of the increment in the current configuration, as the network's dE
    const Mat<dim>        dE = (F_target - F_start) * F_start.inverse();
    const Eigen::VectorXd q  = predicted_dofs(network, dE);
    const double          T  = static_cast<double>(n) * system.time_step();
    const auto           &p  = system.particles();
    rates.v.assign(p.size(), Vec<dim>::Zero());
    rates.omega.assign(p.size(), RotationTraits<dim>::zero());
    for (std::size_t k = 0; k < p.size(); ++k)
      {
        const auto [u, theta] = predicted_motion(network, q, k);
        rates.v[p.id[k]]      = u / T; // ids are the particles' original indices
        rates.omega[p.id[k]]  = theta / T;
      }
    return rates;
  }

  template <int dim, class Law>
  void Rve<dim, Law>::add_motion(DemSystem<dim, Law> &system, const Predictor &rates, double sign)
  {
    if (rates.v.empty())
      return;
    auto &p = system.particles(); // indices change with the re-sorting of the drive: by id
    for (std::size_t k = 0; k < p.size(); ++k)
      {
        p.v[k] += sign * rates.v[p.id[k]];
        p.omega[k] += sign * rates.omega[p.id[k]];
      }
  }

  template <int dim, class Law>
  template <class Path>
  RveResponse<dim> Rve<dim, Law>::drive_along(DemSystem<dim, Law> &system, const Mat<dim> &F_target, Path path) const
  {
    RveResponse<dim> response;
    try
      {
        const Mat<dim> H0      = system.cell().reference_matrix();
        const Mat<dim> F_start = system.cell().deformation();
        const auto     F_at    = path(F_start); // F(t/T), evaluated from the path, never accumulated
        const auto     n = parameters_.steps_for((F_target - F_start).cwiseAbs().maxCoeff(), system.time_step(),
                                                 parameters_.loading_inertial_number > 0.0 ? inertial_time(system) : 0.0);
        const Predictor predictor = parameters_.network_predictor ? predict(system, F_target, F_start, n)
                                                                  : Predictor{};
        add_motion(system, predictor, 1.0);
        for (unsigned long k = 1; k <= n; ++k)
          system.step(F_at(static_cast<double>(k) / n) * H0);
        add_motion(system, predictor, -1.0);
        response.steps = n;
        relax_into(system, response);
      }
    catch (const std::exception &e) // SimulationError, or a cell too thin for the strain
      {
        response         = RveResponse<dim>{};
        response.status  = RveStatus::failed;
        response.message = e.what();
      }
    return response;
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::drive(DemSystem<dim, Law> &system, const Mat<dim> &strain) const
  {
    if (!strain.allFinite())
      {
        RveResponse<dim> response;
        response.message = "the requested strain is not finite";
        return response;
      }
    const Mat<dim> F_target = deformation_for<dim>(strain, parameters_.exponential_map);
    return drive_along(system, F_target, [&](const Mat<dim> &F_start) {
      return [F_start, F_target](double t) { return Mat<dim>(F_start + t * (F_target - F_start)); };
    });
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::drive_deformation(DemSystem<dim, Law> &system, const Mat<dim> &F_target) const
  {
    return drive_along(system, F_target, [&](const Mat<dim> &F_start) {
      const Mat<dim> dF = F_target * F_start.inverse();
      if (!F_target.allFinite() || !(dF.determinant() > 0.0))
        throw SimulationError("the requested deformation gradient is not finite or does not keep the cell's "
                              "orientation (det F F_c^-1 <= 0)");
      // log of the increment (Eigen's inverse scaling and squaring); a rotation by pi has none that is real
      const Mat<dim> G = dF.log();
      if (!G.allFinite() || (G.exp() - dF).norm() > 1e-10 * dF.norm())
        throw SimulationError("the deformation gradient increment has no real logarithm (a rotation by 180 "
                              "degrees or more in one increment?): use more increments");
      return [F_start, G](double t) { return Mat<dim>(Mat<dim>(t * G).exp() * F_start); };
    });
  }

  template <int dim, class Law>
  void Rve<dim, Law>::relax_into(DemSystem<dim, Law> &system, RveResponse<dim> &response) const
  {
    const RelaxationReport relaxed = relax(system, parameters_.unbalanced_tolerance, parameters_.max_relaxation_steps,
                                           parameters_.check_every, parameters_.kinetic_ratio_tolerance);
    response.steps += relaxed.steps;
    response.status = relaxed.converged ? RveStatus::converged : RveStatus::step_cap_reached;
    system.compute_forces();
    response.diagnostics = system.diagnostics();
    response.stress      = response.diagnostics.stress;
    if (response.status == RveStatus::step_cap_reached)
      response.message = "relaxation cap of " + std::to_string(parameters_.max_relaxation_steps) +
                         " steps reached (unbalanced force ratio " +
                         std::to_string(response.diagnostics.unbalanced_force_ratio) + ", torque ratio " +
                         std::to_string(response.diagnostics.unbalanced_torque_ratio) + ")";
  }

  template <int dim, class Law>
  template <class Drive>
  RveResponse<dim> Rve<dim, Law>::new_trial(Drive drive)
  {
    if (!(parameters_.continue_trials && has_trial_ && !trial_failed_))
      trial_ = committed_;
    has_trial_          = true;
    const auto response = drive(trial_);
    trial_failed_       = response.status == RveStatus::failed;
    return response;
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::apply_strain(const Mat<dim> &strain)
  {
    return new_trial([&](DemSystem<dim, Law> &s) { return drive(s, strain); });
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::probe(const Mat<dim> &strain) const
  {
    DemSystem<dim, Law> copy = committed_;
    return drive(copy, strain);
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::apply_deformation(const Mat<dim> &F)
  {
    return new_trial([&](DemSystem<dim, Law> &s) { return drive_deformation(s, F); });
  }

  template <int dim, class Law>
  RveResponse<dim> Rve<dim, Law>::probe_deformation(const Mat<dim> &F) const
  {
    DemSystem<dim, Law> copy = committed_;
    return drive_deformation(copy, F);
  }

  template <int dim, class Law>
  void Rve<dim, Law>::commit()
  {
    if (has_trial_ && trial_failed_)
      throw SimulationError("cannot commit a failed RVE trial: roll back instead");
    if (has_trial_)
      committed_ = trial_;
    has_trial_ = false;
  }

  template <int dim, class Law>
  void Rve<dim, Law>::rollback()
  {
    trial_     = committed_;
    has_trial_ = false;
  }

#define FE2DEM_INSTANTIATE(dim, Law) \
  template class Rve<dim, Law>; \
  template double inertial_time<dim, Law>(const DemSystem<dim, Law> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
