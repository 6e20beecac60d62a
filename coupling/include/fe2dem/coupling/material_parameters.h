// The prm section "Material" and the factory of the analytic materials.
#pragma once

#include <fe2dem/coupling/dem_rve_material.h>
#include <fe2dem/coupling/material.h>

#include <mpi.h>

#include <memory>
#include <string>

namespace dealii
{
  class ParameterHandler;
}

namespace fe2dem::coupling
{
  struct MaterialParameters
  {
    std::string model = "linear elastic"; ///< a name of the material table (material_parameters.cc)
    double      youngs_modulus    = 1e9;
    double      poisson_ratio     = 0.3;
    std::string stiffness_matrix; ///< Voigt rows separated by ';' (anisotropic elastic)
    double      yield_stress      = 1e6;
    double      hardening_modulus = 0;
    double      residual_yield_stress = 0; ///< von mises with linear softening
    std::string yield_stress_factor   = "1"; ///< von mises: an expression of x, y, z scaling both yield stresses
    DemRveParameters dem; ///< dem rve: subsection Material/DEM RVE

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);

    /// Throws base::InputError naming the parameter when a value is out of range.
    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create(MPI_Comm comm, PointStates states = PointStates::prepared) const;
  };
} // namespace fe2dem::coupling
