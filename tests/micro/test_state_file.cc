// HDF5 state: continuing after save and load is bitwise identical to never having stopped.
#include "test_helpers.h"

#include <fe2dem/micro/state_bytes.h>
#include <fe2dem/micro/state_file.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  template <int dim>
  void shear(DemSystem<dim, LinearSpringDashpot> &s, const Mat<dim> &H0, int from, int to)
  {
    for (int k = from; k < to; ++k)
      {
        Mat<dim> F = Mat<dim>::Identity();
        F(0, 1)    = 1e-5 * k;
        s.step(F * H0);
      }
  }

  template <int dim>
  void check_restart(uint64_t seed, double rolling_friction = 0.0)
  {
    auto run = dense_packing<dim>(200, 1e5, 0.5, seed, true, 0.1);
    if (rolling_friction > 0.0) // the rolling moments are kept beside the histories and saved with them
      {
        auto law            = run.law_parameters();
        law.rolling.mu_r    = rolling_friction;
        run.set_law_parameters(law);
      }
    const Mat<dim> H0  = run.cell().matrix();
    shear(run, H0, 1, 1500); // tangential springs, sliding contacts, refilters and rebuilds
    // one file per test: ctest runs the tests of this suite side by side
    const std::string path =
      ::testing::TempDir() + "state_" + std::to_string(dim) + "_" + std::to_string(seed) + ".h5";
    save_state(path, run);
    const unsigned long refilters_at_save = run.n_refilters();
    ASSERT_GT(refilters_at_save, 0u);

    Packing<dim> other = lattice_gas<dim>(10, 0.9e-3, 1.1e-3, 0.05, 99, dim == 2 ? 2e-3 : 1.0);
    DemSystem<dim, LinearSpringDashpot> restarted(other.cell, other.x, other.radius, run.law_parameters(),
                                                  run.integration_parameters());
    load_state(path, restarted);
    shear(run, H0, 1500, 3000);
    shear(restarted, H0, 1500, 3000);
    ASSERT_EQ(restarted.n_particles(), run.n_particles());
    EXPECT_EQ(restarted.step_count(), run.step_count());
    EXPECT_EQ(restarted.n_rebuilds(), run.n_rebuilds());
    EXPECT_EQ(restarted.n_refilters(), run.n_refilters());
    EXPECT_GT(run.n_refilters(), refilters_at_save) << "the list should be refiltered after the restart too";
    for (std::size_t i = 0; i < run.n_particles(); ++i)
      {
        ASSERT_EQ(restarted.particles().x[i], run.particles().x[i]) << "particle " << i;
        ASSERT_EQ(restarted.particles().v[i], run.particles().v[i]) << "particle " << i;
      }
    EXPECT_EQ(restarted.stress(), run.stress());
    EXPECT_EQ(restarted.energy_balance().friction, run.energy_balance().friction);
    EXPECT_EQ(restarted.energy_balance().rolling, run.energy_balance().rolling);
    if (rolling_friction > 0.0)
      {
        EXPECT_GT(run.energy_balance().rolling, 0.0) << "the rolling resistance should have worked";
      }
    std::remove(path.c_str());
  }
} // namespace

TEST(StateFile, RestartIsBitwiseIdentical2D) { check_restart<2>(31); }
TEST(StateFile, RestartWithRollingResistanceIsBitwiseIdentical2D) { check_restart<2>(33, 0.1); }
TEST(StateFile, RestartWithRollingResistanceIsBitwiseIdentical3D) { check_restart<3>(34, 0.1); }
TEST(StateFile, RestartIsBitwiseIdentical3D) { check_restart<3>(32); }

TEST(StateFile, WrongOrDamagedFilesAreRejected)
{
  auto              s    = dense_packing<2>(50, 1e5, 0.5, 3);
  const std::string path = ::testing::TempDir() + "state_2d.h5";
  save_state(path, s);
  DemSystem<2, HertzMindlin> other_law(s.cell(), s.particles().x, s.particles().radius, HertzMindlin::Parameters{},
                                       integration(1e-7, 2e-3));
  try
    {
      load_state(path, other_law);
      FAIL();
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("is not a 2D 'hertz mindlin' system"), std::string::npos) << e.what();
    }
  std::ofstream(path, std::ios::trunc) << "not hdf5";
  try
    {
      load_state(path, s);
      FAIL();
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("cannot open the file"), std::string::npos) << e.what();
    }
  std::remove(path.c_str());
}

// Between steps the engine works on packed copies of x, v and the forces (dem_system.h), and keeps the
// spins omega~ + cell spin the integration wrote. Velocities and spins written through particles(), or
// zeroed, must reach the next step exactly as if the system had been loaded with them: the reference
// is a fresh system loaded from a file saved right after the write.
TEST(StateFile, VelocitiesWrittenBetweenStepsReachTheNextStep)
{
  for (const bool zero : {false, true})
    {
      auto           a  = dense_packing<3>(200, 1e5, 0.5, 35, true, 0.1);
      const Mat<3>   H0 = a.cell().matrix();
      shear(a, H0, 1, 300); // the spins of the integration are in use, with a spinning cell
      if (zero)
        a.zero_velocities();
      else
        for (std::size_t i = 0; i < a.n_particles(); ++i)
          {
            a.particles().v[i]     = 1e-3 * Vec<3>(std::sin(i), std::cos(i), 0.5);
            a.particles().omega[i] = Vec<3>(20.0 * std::cos(3.0 * i), 10.0, -5.0);
          }
      const std::string path = ::testing::TempDir() + "state_written_" + std::to_string(zero) + ".h5";
      save_state(path, a);
      Packing<3> other = lattice_gas<3>(10, 0.9e-3, 1.1e-3, 0.05, 99, 1.0);
      DemSystem<3, LinearSpringDashpot> b(other.cell, other.x, other.radius, a.law_parameters(),
                                          a.integration_parameters());
      load_state(path, b);
      std::remove(path.c_str());
      shear(a, H0, 300, 320);
      shear(b, H0, 300, 320);
      for (std::size_t i = 0; i < a.n_particles(); ++i)
        {
          ASSERT_EQ(a.particles().v[i], b.particles().v[i]) << "particle " << i << (zero ? " (zeroed)" : "");
          ASSERT_EQ(a.particles().omega[i], b.particles().omega[i]) << "particle " << i;
        }
      EXPECT_EQ(a.stress(), b.stress());
    }
}

// A state in bytes (how RVEs move between ranks and sit in checkpoints) with random bytes overwritten
// (issue 28, 6): loading it is refused with a message, or gives a state that steps or stops with a
// SimulationError; never a crash. Loaded rows that named particles that do not exist crashed the
// Verlet refilter before the state was checked.
TEST(StateBytes, DamagedBytesAreRefusedOrStepNeverCrash)
{
  auto           s  = dense_packing<2>(50, 1e5, 0.5, 3);
  const Mat<2>   H0 = s.cell().matrix();
  shear(s, H0, 1, 300);
  const std::vector<char> bytes = save_state_bytes(s);
  std::mt19937_64         rng(28);
  std::map<std::string, int> refused; // by the message's first words
  int                     loaded = 0, stopped = 0;
  for (int trial = 0; trial < 400; ++trial)
    {
      std::vector<char> damaged = bytes;
      const std::size_t at      = rng() % (damaged.size() - 8);
      for (int k = 0; k < 8; ++k)
        damaged[at + k] = static_cast<char>(rng());
      auto copy = s;
      try
        {
          load_state_bytes(copy, damaged);
        }
      catch (const std::exception &e)
        {
          const std::string what = e.what();
          const std::size_t cause = what.find("build?): ");
          std::string       key   = cause == std::string::npos ? what.substr(0, 45) : what.substr(cause + 9, 30);
          key.erase(std::remove_if(key.begin(), key.end(), [](char c) { return std::isdigit(c); }), key.end());
          ++refused[key];
          continue;
        }
      ++loaded;
      try
        {
          shear(copy, H0, 300, 340); // refilters and rebuilds on the way
        }
      catch (const SimulationError &)
        {
          ++stopped;
        }
    }
  int n_refused = 0;
  for (const auto &[what, n] : refused)
    {
      std::cout << n << " x " << what << std::endl;
      n_refused += n;
    }
  std::cout << loaded << " loaded (" << stopped << " of them stopped by a SimulationError)" << std::endl;
  EXPECT_GT(n_refused, 40);
  EXPECT_GT(loaded, 40);
  bool rows_named = false;
  for (const auto &[what, n] : refused)
    rows_named = rows_named || what.find("row") != std::string::npos;
  EXPECT_TRUE(rows_named) << "no damaged contact or search row was among the refused";
}
