#include <fe2dem/micro/strain_path.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace fe2dem::micro
{
  namespace
  {
    /// The rows of a table of dim x dim matrices: strains (|eps| < 1) or deformation gradients (det > 0).
    template <int dim>
    std::vector<Mat<dim>> read_matrix_table(std::istream &in, const std::string &source, bool deformation)
  {
    std::vector<Mat<dim>> path;
    std::string           line;
    bool                  first_data_line = true;
    for (unsigned int number = 1; std::getline(in, line); ++number)
      {
        line = line.substr(0, line.find('#'));
        for (char &c : line)
          if (c == ',' || c == ';' || c == '\t' || c == '\r')
            c = ' ';
        std::istringstream  fields(line);
        std::vector<double> values;
        std::string         token;
        bool                numeric = true;
        while (fields >> token)
          {
            char        *end = nullptr;
            const double v   = std::strtod(token.c_str(), &end);
            if (end == token.c_str() || *end != '\0')
              {
                numeric = false;
                break;
              }
            values.push_back(v);
          }
        if (!numeric && first_data_line)
          {
            first_data_line = false; // a header of names
            continue;
          }
        if (!numeric)
          throw InputError(source + ":" + std::to_string(number) + ": '" + token + "' is not a number");
        if (values.empty())
          continue;
        first_data_line = false;
        if (values.size() != dim * dim)
          throw InputError(source + ":" + std::to_string(number) + ": expected " + std::to_string(dim * dim) +
                           (deformation ? " components of F" : " strain components") + " (row by row), got " +
                           std::to_string(values.size()));
        Mat<dim> e;
        for (int a = 0; a < dim; ++a)
          for (int b = 0; b < dim; ++b)
            {
              const double v = values[a * dim + b];
              if (!std::isfinite(v) || (!deformation && std::abs(v) >= 1))
                throw InputError(source + ":" + std::to_string(number) + (deformation ? ": component " : ": strain component ") +
                                 std::to_string(a * dim + b + 1) + " = " + std::to_string(v) +
                                 (deformation ? " is not finite" : " is not a small strain (finite, |eps| < 1)"));
              e(a, b) = v;
            }
        if (deformation && !(e.determinant() > 0.0))
          throw InputError(source + ":" + std::to_string(number) + ": det F = " + std::to_string(e.determinant()) +
                           " (a deformation gradient keeps the cell's orientation: det F > 0)");
        path.push_back(e);
      }
    if (path.empty())
      throw InputError(source + (deformation ? ": the deformation path table has no rows" : ": the strain path table has no rows"));
    return path;
  }
  } // namespace

  template <int dim>
  std::vector<Mat<dim>> read_strain_path(std::istream &in, const std::string &source)
  {
    return read_matrix_table<dim>(in, source, false);
  }

  template <int dim>
  std::vector<Mat<dim>> read_deformation_path(std::istream &in, const std::string &source)
  {
    return read_matrix_table<dim>(in, source, true);
  }

  template <int dim>
  std::vector<Mat<dim>> read_deformation_path_file(const std::string &path)
  {
    std::ifstream in(path);
    if (!in)
      throw InputError("cannot open the deformation path table '" + path + "'");
    return read_deformation_path<dim>(in, path);
  }

  template <int dim>
  std::vector<Mat<dim>> read_strain_path_file(const std::string &path)
  {
    std::ifstream in(path);
    if (!in)
      throw InputError("cannot open the strain path table '" + path + "'");
    return read_strain_path<dim>(in, path);
  }

  template std::vector<Mat<2>> read_strain_path<2>(std::istream &, const std::string &);
  template std::vector<Mat<3>> read_strain_path<3>(std::istream &, const std::string &);
  template std::vector<Mat<2>> read_strain_path_file<2>(const std::string &);
  template std::vector<Mat<2>> read_deformation_path<2>(std::istream &, const std::string &);
  template std::vector<Mat<3>> read_deformation_path<3>(std::istream &, const std::string &);
  template std::vector<Mat<2>> read_deformation_path_file<2>(const std::string &);
  template std::vector<Mat<3>> read_deformation_path_file<3>(const std::string &);
  template std::vector<Mat<3>> read_strain_path_file<3>(const std::string &);
} // namespace fe2dem::micro
