// Strain path tables and ParaView snapshots.
#include <fe2dem/micro/particle_output.h>
#include <fe2dem/micro/strain_path.h>

#include <gtest/gtest.h>

#include <sstream>

using namespace fe2dem::micro;

TEST(StrainPathTable, ReadsRowsWithHeaderCommentsAndSeparators)
{
  std::istringstream in("eps_xx, eps_xy, eps_yx, eps_yy\n"
                        "# loading\n"
                        "-0.001, 0.0005, 0.0005, 0\n"
                        "\n"
                        "-0.002 0.001 0.001 0.0001   # blanks work too\n");
  const auto path = read_strain_path<2>(in, "table.csv");
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(path[0](0, 0), -0.001);
  EXPECT_EQ(path[0](0, 1), 0.0005);
  EXPECT_EQ(path[1](1, 1), 0.0001);
}

TEST(StrainPathTable, RejectionsNameTheLine)
{
  auto message = [](const std::string &text) {
    std::istringstream in(text);
    try
      {
        read_strain_path<3>(in, "t.csv");
      }
    catch (const InputError &e)
      {
        return std::string(e.what());
      }
    return std::string("no error");
  };
  EXPECT_NE(message("0 0 0 0 0 0 0 0 0\n0 0 0\n").find("t.csv:2: expected 9 strain components"), std::string::npos);
  EXPECT_NE(message("0 0 0 0 0 0 0 0 0\n0 0 x 0 0 0 0 0 0\n").find("t.csv:2: 'x' is not a number"), std::string::npos);
  EXPECT_NE(message("0 0 0 0 2 0 0 0 0\n").find("t.csv:1: strain component 5"), std::string::npos);
  EXPECT_NE(message("# nothing\n").find("no rows"), std::string::npos);
  EXPECT_THROW(read_strain_path_file<2>("/nonexistent/path.csv"), InputError);
}

TEST(DeformationPathTable, KeepsFullGradientsAndRefusesAFlippedCell)
{
  // rows are F itself, not symmetrised and not bounded by 1; det F <= 0 is refused naming the line
  std::istringstream in("F_xx F_xy F_yx F_yy\n0, -1, 1, 0  # a quarter turn\n2, 0.5, 0, 1\n");
  const auto path = read_deformation_path<2>(in, "F.csv");
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(path[0](0, 1), -1.0);
  EXPECT_EQ(path[0](1, 0), 1.0);
  EXPECT_EQ(path[1](0, 0), 2.0);
  for (const std::string bad : {"1, 0, 0, 1\n1, 0, 0, -1\n", "1, 0, 0, 1\n0, 0, 0, 0\n", "1, 0, 0, 1\nnan, 0, 0, 1\n"})
    {
      std::istringstream b(bad);
      try
        {
          read_deformation_path<2>(b, "F.csv");
          FAIL() << "accepted: " << bad;
        }
      catch (const InputError &e)
        {
          EXPECT_NE(std::string(e.what()).find("F.csv:2:"), std::string::npos) << e.what();
        }
    }
}

TEST(ParticleFiles, VtuListsEveryParticleAndTheCellCorners)
{
  Particles<2> p;
  p.resize(3);
  for (int i = 0; i < 3; ++i)
    {
      p.x[i]      = Vec<2>(0.1 * i, 0.2);
      p.v[i]      = Vec<2>(0, 0);
      p.radius[i] = 0.01 * (i + 1);
      p.id[i]     = i;
    }
  Mat<2> L = Mat<2>::Zero();
  L(0, 1)  = 1.0; // simple shear: v_x = y
  const std::string vtu = particles_vtu<2>(p, L);
  EXPECT_NE(vtu.find("NumberOfPoints=\"3\" NumberOfCells=\"3\""), std::string::npos);
  EXPECT_NE(vtu.find("Name=\"radius\""), std::string::npos);
  EXPECT_NE(vtu.find("0.2 0 0\n"), std::string::npos); // the affine velocity L x of every particle
  Mat<2> H;
  H << 1, 0.5, 0, 2;
  const std::string cell = periodic_cell_vtu<2>(H);
  EXPECT_NE(cell.find("1.5 2 0\n"), std::string::npos); // corner H (1, 1)
  EXPECT_NE(pvd_collection({{0.5, "a.vtu"}}).find("timestep=\"0.5\" group=\"\" part=\"0\" file=\"a.vtu\""),
            std::string::npos);
}
