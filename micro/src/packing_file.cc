#include <fe2dem/micro/neighbor_list.h>
#include <fe2dem/micro/output.h>
#include <fe2dem/micro/packing_file.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

namespace fe2dem::micro
{
  template <int dim>
  void write_packing(const std::string &path, const Packing<dim> &packing)
  {
    std::ostringstream out;
    out << "# written by fe2dem; format described in micro/include/fe2dem/micro/packing_file.h\n"
        << "fe2dem packing 1\ndim " << dim << "\ncell\n"
        << std::setprecision(17);
    const Mat<dim> &H = packing.cell.matrix();
    for (int k = 0; k < dim; ++k)
      {
        for (int d = 0; d < dim; ++d)
          out << (d ? " " : "") << H(d, k);
        out << '\n';
      }
    out << "particles " << packing.x.size() << '\n';
    for (std::size_t i = 0; i < packing.x.size(); ++i)
      {
        for (int d = 0; d < dim; ++d)
          out << packing.x[i][d] << ' ';
        out << packing.radius[i] << '\n';
      }
    write_file_atomically(path, out.str());
  }

  namespace
  {
    /// Reads the next non-comment line into words; false at the end of the file.
    bool next_line(std::istream &in, unsigned &number, std::vector<std::string> &words)
    {
      std::string line;
      while (std::getline(in, line))
        {
          ++number;
          const auto first = line.find_first_not_of(" \t\r");
          if (first == std::string::npos || line[first] == '#')
            continue;
          std::istringstream s(line);
          words.clear();
          for (std::string w; s >> w;)
            words.push_back(w);
          return true;
        }
      return false;
    }

    [[noreturn]] void reject(const std::string &path, unsigned line, const std::string &why)
    {
      throw InputError("packing file " + path + ":" + std::to_string(line) + ": " + why);
    }

    double number(const std::string &path, unsigned line, const std::string &word)
    {
      std::size_t used = 0;
      double      value;
      try
        {
          value = std::stod(word, &used);
        }
      catch (const std::exception &)
        {
          used = 0;
        }
      if (used != word.size() || !std::isfinite(value))
        reject(path, line, "'" + word + "' is not a finite number");
      return value;
    }
  } // namespace

  template <int dim>
  Packing<dim> read_packing(const std::string &path, double overlap_tolerance)
  {
    std::ifstream in(path);
    if (!in)
      throw InputError("cannot open the packing file '" + path + "'");
    unsigned                 line = 0;
    std::vector<std::string> w;
    auto expect = [&](const std::string &keyword, std::size_t n_words) {
      if (!next_line(in, line, w))
        reject(path, line, "file ends where '" + keyword + "' was expected");
      if (w.empty() || w[0] != keyword || w.size() != n_words)
        reject(path, line, "expected '" + keyword + "'" + (n_words > 1 ? " and a value" : ""));
    };
    if (!next_line(in, line, w) || w.size() != 3 || w[0] != "fe2dem" || w[1] != "packing")
      reject(path, line, "expected the header 'fe2dem packing 1'");
    if (w[2] != "1")
      reject(path, line, "format version " + w[2] + " is not supported (this build reads version 1)");
    expect("dim", 2);
    if (w[1] != std::to_string(dim))
      reject(path, line, "the file is " + w[1] + "D, the run is " + std::to_string(dim) + "D");
    expect("cell", 1);
    Mat<dim> H;
    for (int k = 0; k < dim; ++k)
      {
        if (!next_line(in, line, w))
          reject(path, line, "file ends inside the cell vectors");
        if (w.size() != dim)
          reject(path, line, "a cell vector needs " + std::to_string(dim) + " numbers, found " +
                               std::to_string(w.size()));
        for (int d = 0; d < dim; ++d)
          H(d, k) = number(path, line, w[d]);
      }
    Packing<dim> p;
    try
      {
        p.cell = PeriodicCell<dim>(H);
      }
    catch (const InputError &e)
      {
        reject(path, line, e.what());
      }
    expect("particles", 2);
    const double count = number(path, line, w[1]);
    if (!(count >= 1) || count != std::floor(count))
      reject(path, line, "the particle count must be a positive integer");
    const std::size_t     n = static_cast<std::size_t>(count);
    std::vector<unsigned> line_of; // grown with the lines read: the count is a claim until they are there
    for (std::size_t i = 0; i < n; ++i)
      try
      {
        if (!next_line(in, line, w))
          reject(path, line, "file ends after " + std::to_string(i) + " of " + std::to_string(n) + " particles");
        if (w.size() != dim + 1)
          reject(path, line, "a particle line needs " + std::to_string(dim + 1) + " columns (position, radius), found " +
                               std::to_string(w.size()));
        Vec<dim> x;
        for (int d = 0; d < dim; ++d)
          x[d] = number(path, line, w[d]);
        const double r = number(path, line, w[dim]);
        if (!(r > 0.0))
          reject(path, line, "radius " + w[dim] + " is not positive");
        const Vec<dim> s = p.cell.to_reduced(x);
        for (int d = 0; d < dim; ++d)
          if (s[d] < -1e-12 || s[d] >= 1.0 + 1e-12)
            reject(path, line, "particle outside the cell (reduced coordinate " + std::to_string(s[d]) + ")");
        p.x.push_back(x);
        p.radius.push_back(r);
        line_of.push_back(line);
      }
      catch (const std::bad_alloc &)
      {
        // a DEM system holds of the order of 1 kB a particle (its arrays, Verlet rows and histories)
        reject(path, line, "out of memory after " + std::to_string(i) + " of the " + std::to_string(n) +
                             " particles announced (a DEM system needs of the order of 1 kB a particle, " +
                             std::to_string(n / 1000000) + " GB for these)");
      }
    if (next_line(in, line, w))
      reject(path, line, "more lines than the " + std::to_string(n) + " particles announced");

    // overlaps beyond the tolerance, found with the linked cells (any cell shape)
    std::vector<Vec<dim>> s(n);
    double                r_max = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      {
        s[i] = p.cell.to_reduced(p.x[i]);
        for (int d = 0; d < dim; ++d)
          s[i][d] -= std::floor(s[i][d]);
        r_max = std::max(r_max, p.radius[i]);
      }
    const Vec<dim> w_cell = p.cell.perpendicular_widths();
    PairList       pairs;
    if (w_cell.minCoeff() >= 2.0 * r_max)
      LinkedCells<dim>(p.cell, 2.0 * r_max).build_pairs(p.cell, s, p.radius, 0.0, pairs);
    else
      brute_force_pairs(p.cell, s, p.radius, 0.0, pairs); // a cell thinner than a diameter: few particles
    const auto offsets = p.cell.image_offsets();
    for (std::size_t c = 0; c < pairs.size(); ++c)
      {
        const uint32_t i = pairs.i[c], j = pairs.j[c];
        const double   dist =
          pairs.image[c] < ImageCode<dim>::n_codes
              ? (p.cell.to_real(s[j]) - p.cell.to_real(s[i]) + offsets[pairs.image[c]]).norm()
              : p.cell.minimum_image(s[j] - s[i]).norm();
        const double r_eff   = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        const double overlap = p.radius[i] + p.radius[j] - dist;
        if (overlap > overlap_tolerance * r_eff)
          {
            std::ostringstream why;
            why << "particles on lines " << line_of[i] << " and " << line_of[j] << " overlap by "
                << overlap / r_eff << " R* (tolerance " << overlap_tolerance << " R*)";
            reject(path, line_of[j], why.str());
          }
      }
    return p;
  }

  template void       write_packing<2>(const std::string &, const Packing<2> &);
  template void       write_packing<3>(const std::string &, const Packing<3> &);
  template Packing<2> read_packing<2>(const std::string &, double);
  template Packing<3> read_packing<3>(const std::string &, double);
} // namespace fe2dem::micro
