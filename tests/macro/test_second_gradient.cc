// The local second-gradient model (Finite element/second gradient modulus) against the closed form of a
// softening shear layer: the width of its localized zone and mesh-independent load-displacement curves;
// with D = 0 the zone follows the mesh. At 1 rank and (ctest macro.mpi2) at 2 ranks.
#include <fe2dem/coupling/material.h>
#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>

#include "macro_test_helpers.h"

#include <deal.II/base/mpi.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

using namespace fe2dem;

namespace
{
  // The layer: 0 <= y <= 1, periodic in x, bottom held, top moved in x; von Mises in plane strain with
  // linear softening h (d yield / d equivalent plastic strain), its yield stress lowered by a Gaussian
  // A g(y) = A exp(-((y - 1/2) / s)^2) so that the zone starts at y = 1/2.
  constexpr double youngs = 1e9, poisson = 0.25, yield = 1e6, hardening = -1.0909e8;
  constexpr double shear = youngs / (2 * (1 + poisson)), weakening = 0.05, weak_width = 0.02;

  /// Simple shear of von Mises: tau = q / sqrt(3), gamma^p = sqrt(3) times the equivalent plastic strain,
  /// so d tau / d gamma = mu h / (3 mu + h) on the softening branch.
  double shear_softening_modulus() { return shear * hardening / (3 * shear + hardening); }

  /// The zone of the second-gradient layer at the shear stress tau (derived for this test, after the 1D
  /// second-grade analyses of Chambon, Caillerie & El Hassan, Eur. J. Mech. A/Solids 17 (1998) 637 and
  /// Kotronis, Al Holo, Besuelle & Chambon, Acta Geotech. 3 (2008) 85). With lambda = D gamma'' the
  /// shear stress tau = sigma(gamma) - D gamma'' is uniform. In the zone (softening, H < 0, k^2 = |H|/D)
  /// D gamma'' + |H| gamma = tau_y (1 + |H|/mu) (1 - A g) - tau; outside sigma = mu gamma and gamma =
  /// tau/mu + B exp(-(|y - 1/2| - a)/l), l^2 = D/mu. The edge a has just yielded, gamma(a) = gamma_y,
  /// and gamma' is continuous there; variation of parameters for the source A g gives
  ///   sin(k a + phi) = sqrt(1 + r^2) k A tau_y G / (tau_y - tau),  r = sqrt(|H|/mu), phi = atan r,
  /// G = int_0^a g(s) cos(k s) ds = s sqrt(pi)/2 exp(-k^2 s^2/4) (the Gaussian, well inside the zone).
  /// The zone grows as tau falls, to 2 a = 2 (pi - atan r)/k without the imperfection.
  double closed_form_width(double D, double tau)
  {
    const double H = std::abs(shear_softening_modulus()), k = std::sqrt(H / D), r = std::sqrt(H / shear);
    const double tau_y = yield / std::sqrt(3.0);
    const double G     = weak_width * std::sqrt(M_PI) / 2 * std::exp(-k * k * weak_width * weak_width / 4);
    const double s     = std::sqrt(1 + r * r) * k * weakening * tau_y * G / (tau_y - tau);
    return 2 * (M_PI - std::atan(r) - std::asin(s)) / k;
  }

  /// 20 * 2^halvings cells across the layer; in 3D it is periodic in x and z, one cell deep: the same simple shear.
  std::string layer_prm(double D, unsigned halvings, double end_time, const std::string &folder, int dim = 2)
  {
    std::ostringstream s;
    s << std::setprecision(17);
    s << "set dimension = " << dim << "\n"
      << "subsection Geometry\n set type = box\n set lower corner = 0, 0, 0\n set upper corner = 0.05, 1, 0.05\n"
      << " set subdivisions = 1, " << (20 << halvings) << (dim == 3 ? ", 1" : "") << "\n set periodic directions = "
      << (dim == 3 ? "x, z" : "x") << "\nend\n"
      << "subsection Finite element\n set degree = 2\n set second gradient modulus = " << D << "\n set second gradient penalty = " << (D > 0 ? shear : 0.0) << "\nend\n"
      << "subsection Boundary conditions\n"
      << " subsection Boundary 1\n  set boundary id = 2\n  set type = displacement\n  set function = 0\n end\n"
      << " subsection Boundary 2\n  set boundary id = 3\n  set type = displacement\n  set function = 0.004*t; 0"
      << (dim == 3 ? "; 0" : "") << "\n end\n"
      << "end\n"
      << "subsection Time\n set end time = " << end_time << "\n set initial step = 0.01\n set maximum step = 0.01\nend\n"
      << "subsection Newton\n set residual tolerance = 1e-9\n set displacement tolerance = 1e-9\nend\n"
      << "subsection Material\n set model = von mises\n set Young's modulus = " << youngs << "\n set Poisson's ratio = "
      << poisson << "\n set yield stress = " << yield << "\n set hardening modulus = " << hardening
      << "\n set residual yield stress = 2e5\n set yield stress factor = 1 - " << weakening << "*exp(-((y-0.5)/" << weak_width << ")^2)\nend\n"
      << "subsection Output\n set folder = " << folder << "\n set fields = false\n set print newton iterations = false\nend\n";
    return s.str();
  }

  /// The material of the prm, recording where its points are, so that the test can read their plastic
  /// strain by position after the run.
  template <int dim>
  class Recorded : public coupling::MaterialEvaluator<dim>
  {
  public:
    explicit Recorded(std::unique_ptr<coupling::MaterialEvaluator<dim>> m) : m_(std::move(m)) {}
    std::string name() const override { return m_->name(); }
    void        set_point_positions(const std::vector<std::array<double, 3>> &x) override
    {
      positions = x;
      m_->set_point_positions(x);
    }
    void setup(const std::vector<coupling::MaterialPointId> &points) override
    {
      ids = points;
      m_->setup(points);
    }
    void evaluate(const std::vector<coupling::MaterialRequest<dim>> &r, bool t,
                  std::vector<coupling::MaterialResponse<dim>> &out) override
    {
      m_->evaluate(r, t, out);
    }
    void commit() override { m_->commit(); }
    void                     rollback() override { m_->rollback(); }
    std::vector<std::string> diagnostic_names() const override { return m_->diagnostic_names(); }
    void diagnostics(const std::vector<coupling::MaterialPointId> &p, std::vector<double> &v) const override
    {
      m_->diagnostics(p, v);
    }

    /// (y, equivalent plastic strain) of every point on every rank, sorted by y.
    std::vector<std::pair<double, double>> plastic_strain_profile() const
    {
      std::vector<double> v;
      m_->diagnostics(ids, v);
      const std::size_t n = m_->diagnostic_names().size();
      std::vector<std::pair<double, double>> local;
      for (std::size_t k = 0; k < ids.size(); ++k)
        local.push_back({positions[k][1], v[k * n]});
      std::vector<std::pair<double, double>> all;
      for (const auto &part : dealii::Utilities::MPI::all_gather(MPI_COMM_WORLD, local))
        all.insert(all.end(), part.begin(), part.end());
      std::sort(all.begin(), all.end());
      return all;
    }

    std::vector<std::array<double, 3>>                  positions;
    std::vector<coupling::MaterialPointId>              ids;

  private:
    std::unique_ptr<coupling::MaterialEvaluator<dim>> m_;
  };

  /// The plastic zone's width: its edges where the line through the outermost two plastic points of
  /// a side reaches 0 (the closed form's plastic strain rises linearly from the edge, gamma - gamma_y).
  double zone_width(const std::vector<std::pair<double, double>> &profile)
  {
    double peak = 0;
    for (const auto &[y, p] : profile)
      peak = std::max(peak, p);
    const double floor = 1e-6 * peak; // points of the same y (columns) share a value
    std::vector<std::pair<double, double>> rows;
    for (const auto &[y, p] : profile)
      if (rows.empty() || std::abs(y - rows.back().first) > 1e-12)
        rows.push_back({y, p});
    std::size_t first = rows.size(), last = 0;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (rows[i].second > floor)
        first = std::min(first, i), last = std::max(last, i);
    if (first + 1 >= last)
      return 0;
    const auto edge = [](const std::pair<double, double> &out, const std::pair<double, double> &in) {
      return out.first - out.second * (in.first - out.first) / (in.second - out.second);
    };
    return edge(rows[last], rows[last - 1]) - edge(rows[first], rows[first + 1]);
  }

  struct LayerRun
  {
    bool                                   completed = false;
    std::string                            message;
    double                                 width = 0, extent = 0; ///< extent: of the points with plastic strain
    std::vector<std::pair<double, double>> curve; ///< (time, shear stress on the top)
    std::vector<std::pair<double, double>> profile;
  };

  template <int dim = 2>
  LayerRun run_layer(double D, unsigned halvings, double end_time)
  {
    // one folder per test, run and rank count: ctest runs the tests (and macro.mpi2) in parallel
    const auto       *test   = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string folder = "macro-test-output/SecondGradient." + std::string(test->name()) + "-" + std::to_string(dim) +
                               "d-D" + std::to_string(static_cast<long>(D)) + "-h" + std::to_string(halvings) + "-np" +
                               std::to_string(dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD));
    auto          p = fe2dem::testing::parse_prm(layer_prm(D, halvings, end_time, folder, dim));
    Recorded<dim> material(p.material.create<dim>(MPI_COMM_WORLD));
    const auto    summary = macro::run_quasistatic<dim>(p, material, MPI_COMM_WORLD);
    LayerRun   r;
    r.completed = summary.completed;
    r.message   = summary.message;
    std::ifstream history(folder + "/history.csv");
    std::string   line;
    std::getline(history, line);
    std::vector<std::string> names;
    for (std::stringstream s(line); std::getline(s, line, ',');)
      names.push_back(line);
    const auto column = std::find(names.begin(), names.end(), "reaction_3_x") - names.begin();
    while (std::getline(history, line))
      {
        std::vector<double> row;
        for (std::stringstream s(line); std::getline(s, line, ',');)
          row.push_back(std::stod(line));
        r.curve.push_back({row[1], row[column] / (dim == 2 ? 0.05 : 0.05 * 0.05)}); // per area of the top
      }
    r.profile = material.plastic_strain_profile();
    r.width   = zone_width(r.profile);
    double low = 1, high = 0;
    for (const auto &[y, p] : r.profile)
      if (p > 0)
        low = std::min(low, y), high = std::max(high, y);
    r.extent = std::max(0.0, high - low);
    return r;
  }

  double at_time(const std::vector<std::pair<double, double>> &curve, double t)
  {
    for (std::size_t i = 1; i < curve.size(); ++i)
      if (curve[i].first >= t)
        {
          const double s = (t - curve[i - 1].first) / (curve[i].first - curve[i - 1].first);
          return curve[i - 1].second + s * (curve[i].second - curve[i - 1].second);
        }
    return curve.back().second;
  }
} // namespace

// The width within 5 % of the closed form on h, h/2, h/4, and the curves within 2 % of each other after
// the peak; the zone is 18 elements wide on the finest mesh, 4.5 on the coarsest. 5 s.
TEST(SecondGradient, AShearLayerLocalizesInTheClosedFormWidthOnThreeMeshes)
{
  const double          D = 1.1194e5, end = 0.6; // 2 (pi - atan r)/k = 0.30; the centre stays above the residual
  std::vector<LayerRun> runs;
  for (unsigned r = 0; r < 3; ++r)
    {
      runs.push_back(run_layer(D, r, end));
      ASSERT_TRUE(runs.back().completed) << runs.back().message;
    }
  for (unsigned r = 0; r < 3; ++r)
    {
      const double tau = runs[r].curve.back().second, w = closed_form_width(D, tau);
      std::cout << "h/" << (1 << r) << ": zone " << runs[r].width << ", closed form " << w << " at tau = " << tau
                << std::endl;
      EXPECT_NEAR(runs[r].width, w, 0.05 * w) << "h/" << (1 << r);
    }
  const auto peak = std::max_element(runs[2].curve.begin(), runs[2].curve.end(),
                                     [](const auto &a, const auto &b) { return a.second < b.second; });
  ASSERT_LT(peak->first, 0.45);
  for (double t = peak->first; t <= end + 1e-9; t += 0.025)
    for (unsigned r = 0; r < 2; ++r)
      EXPECT_NEAR(at_time(runs[r].curve, t), at_time(runs[2].curve, t), 0.02 * at_time(runs[2].curve, t))
        << "t = " << t << ", h/" << (1 << r);
}

// In 3D (periodic in x and z) the layer is the same simple shear: the 2D curve and zone.
TEST(SecondGradient, TheShearLayerIn3DIsThe2DOne)
{
  const double   D = 1.1194e5, end = 0.42;
  const LayerRun two = run_layer<2>(D, 0, end), three = run_layer<3>(D, 0, end);
  ASSERT_TRUE(three.completed) << three.message;
  double worst = 0; // the steps may differ where round-off picks another cutback at the peak
  for (const auto &[t, tau] : two.curve)
    worst = std::max(worst, std::abs(at_time(three.curve, t) - tau) / 6e5);
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(three.width, two.width, 1e-9 * two.width);
  std::cout << "3D: zone " << three.width << " (2D " << two.width << "), curves apart by " << worst << " of the peak"
            << std::endl;
}

// Without the second gradient the plastic zone is the row of elements at the weak spot, its width
// follows h; a zone that narrow snaps back (h / |H| > (1 - h) / mu), so no state past the peak exists
// under the displacement control, and every mesh stops there (where D > 0 goes on).
TEST(SecondGradient, WithoutItTheZoneFollowsTheMeshAndSnapsBack)
{
  std::vector<double> extents;
  for (unsigned r = 0; r < 3; ++r)
    {
      const LayerRun run = run_layer(0, r, 0.6);
      extents.push_back(run.extent);
      std::cout << "D = 0, h/" << (1 << r) << ": plastic over " << run.extent << std::endl;
      EXPECT_FALSE(run.completed);
      EXPECT_GT(run.extent, 0.0);
      EXPECT_LT(run.extent, 0.05 / (1 << r)) << "h/" << (1 << r);
    }
  EXPECT_GT(extents[0] / extents[2], 3.0);
}

TEST(SecondGradient, WhatItNeedsIsNamed)
{
  const std::string prm = layer_prm(1e5, 0, 0.1, "macro-test-output/SecondGradient.refused");
  const auto        refusal = [&](const std::string &from, const std::string &to) {
    std::string text = prm;
    const auto  at   = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try
      {
        fe2dem::testing::parse_prm(text);
      }
    catch (const std::exception &e) // InputError, or deal.II's ParameterHandler for a value off its pattern
      {
        return std::string(e.what());
      }
    return std::string();
  };
  EXPECT_NE(refusal("set degree = 2", "set degree = 1").find("degree >= 2"), std::string::npos);
  EXPECT_NE(refusal("set second gradient penalty = 400000000", "set second gradient penalty = 0").find("second gradient penalty > 0"),
            std::string::npos);
  EXPECT_NE(refusal("set degree = 2", "set degree = 2\n set kinematics = finite strain").find("small strain only"),
            std::string::npos);
  EXPECT_NE(refusal("subsection Time", "subsection Linear solver\n set type = cg amg\nend\nsubsection Time").find("use type = direct"),
            std::string::npos);
  EXPECT_NE(refusal("set second gradient modulus = 100000", "set second gradient modulus = -1").find("second gradient modulus"),
            std::string::npos);
}

// A yield stress factor that is not positive at some material points is refused on every rank, named.
TEST(SecondGradient, AYieldStressFactorBelowZeroSomewhereIsRefusedByName)
{
  for (const std::string factor : {"y - 0.5", "1 +* y"})
    {
      std::string text = layer_prm(1e5, 0, 0.1, "macro-test-output/SecondGradient.factor");
      const auto  at   = text.find("set yield stress factor = ");
      text.replace(at, text.find('\n', at) - at, "set yield stress factor = " + factor);
      auto       p        = fe2dem::testing::parse_prm(text);
      std::string why;
      try
        {
          auto material = p.material.create<2>(MPI_COMM_WORLD);
          why           = fe2dem::testing::input_error_of_run<2>(p, *material);
        }
      catch (const base::InputError &e)
        {
          why = e.what();
        }
      EXPECT_NE(why.find("Material/yield stress factor"), std::string::npos) << factor << ": " << why;
    }
}
