#include <fe2dem/micro/neighbor_list.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <tuple>

namespace fe2dem::micro
{
  template <int dim>
  LinkedCells<dim>::LinkedCells(const PeriodicCell<dim> &cell, double cutoff) : cutoff_(cutoff)
  {
    const Vec<dim> w = cell.perpendicular_widths();
    n_total_         = 1;
    for (int k = 0; k < dim; ++k)
      {
        if (w[k] < cutoff)
          {
            std::ostringstream msg;
            msg << "periodic cell too thin: perpendicular width " << w[k] << " along cell vector " << k
                << " is below the contact cutoff " << cutoff
                << " (largest diameter plus skin); use a larger RVE or a smaller strain";
            throw SimulationError(msg.str());
          }
        // cap the grid so that a dilute gas does not allocate more cells than needed
        n_[k] = std::max(1, std::min(static_cast<int>(std::floor(w[k] / cutoff)), 1 << 10));
        n_total_ *= n_[k];
      }
  }

  template <int dim>
  uint32_t LinkedCells<dim>::cell_of(const Vec<dim> &s) const
  {
    uint32_t index = 0;
    for (int k = dim - 1; k >= 0; --k)
      {
        int c = static_cast<int>(s[k] * n_[k]);
        c     = std::min(std::max(c, 0), n_[k] - 1);
        index = index * n_[k] + c;
      }
    return index;
  }

  namespace
  {
    /// Interleaves the bits of the cell coordinates (Morton / Z order): cells close in space get close
    /// keys in every direction, not only along the fastest axis as in row-major order.
    template <int dim>
    uint64_t morton_key(const Eigen::Matrix<int, dim, 1> &c)
    {
      uint64_t key = 0;
      for (int bit = 0; bit < 21; ++bit)
        for (int k = 0; k < dim; ++k)
          key |= static_cast<uint64_t>((c[k] >> bit) & 1) << (dim * bit + k);
      return key;
    }
  } // namespace

  template <int dim>
  std::vector<uint32_t> LinkedCells<dim>::spatial_order(const std::vector<Vec<dim>> &s) const
  {
    std::vector<std::pair<uint64_t, uint32_t>> keyed(s.size());
    Eigen::Matrix<int, dim, 1>                 c;
    for (std::size_t p = 0; p < s.size(); ++p)
      {
        for (int k = 0; k < dim; ++k)
          c[k] = std::min(std::max(static_cast<int>(s[p][k] * n_[k]), 0), n_[k] - 1);
        keyed[p] = {morton_key<dim>(c), static_cast<uint32_t>(p)};
      }
    std::sort(keyed.begin(), keyed.end());
    std::vector<uint32_t> order(s.size());
    for (std::size_t p = 0; p < s.size(); ++p)
      order[p] = keyed[p].second;
    return order;
  }

  template <int dim>
  void LinkedCells<dim>::build_pairs(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &s,
                                     const std::vector<double> &radius, double skin, PairList &pairs) const
  {
    const std::size_t     n = s.size();
    std::vector<uint32_t> key(n), start(n_total_ + 1, 0), members(n);
    for (std::size_t p = 0; p < n; ++p)
      ++start[(key[p] = cell_of(s[p])) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    {
      std::vector<uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t p = 0; p < n; ++p)
        members[fill[key[p]]++] = static_cast<uint32_t>(p);
    }
    const Mat<dim> &H = cell.matrix();
    const auto      offsets = cell.image_offsets();
    std::vector<Vec<dim>> x(n);
    for (std::size_t p = 0; p < n; ++p)
      x[p] = H * s[p];

    // Distinct (neighbour cell, image) pairs of the stencil for each cell; with n_k < 3 several offsets
    // reach the same cell through different images, all of which are kept.
    struct Target
    {
      uint32_t cell;
      uint8_t  image;
    };
    std::vector<Target> stencil;
    pairs.clear();
    std::vector<std::tuple<uint32_t, uint8_t>> row; // (j, image) of particle i, sorted before appending

    Eigen::Matrix<int, dim, 1> c;
    for (uint32_t cell_index = 0; cell_index < n_total_; ++cell_index)
      {
        if (start[cell_index] == start[cell_index + 1])
          continue;
        uint32_t rest = cell_index;
        for (int k = 0; k < dim; ++k)
          c[k] = rest % n_[k], rest /= n_[k];
        stencil.clear();
        for (int code = 0; code < ImageCode<dim>::n_codes; ++code)
          {
            const auto d = ImageCode<dim>::decode(code); // stencil offset
            Eigen::Matrix<int, dim, 1> image;
            uint32_t                   target = 0;
            for (int k = dim - 1; k >= 0; --k)
              {
                const int raw = c[k] + d[k];
                const int wrapped = ((raw % n_[k]) + n_[k]) % n_[k];
                image[k] = (raw - wrapped) / n_[k];
                target   = target * n_[k] + wrapped;
              }
            const Target t{target, static_cast<uint8_t>(ImageCode<dim>::encode(image))};
            if (std::none_of(stencil.begin(), stencil.end(),
                             [&](const Target &o) { return o.cell == t.cell && o.image == t.image; }))
              stencil.push_back(t);
          }
        for (uint32_t a = start[cell_index]; a < start[cell_index + 1]; ++a)
          {
            const uint32_t i = members[a];
            row.clear();
            for (const Target &t : stencil)
              for (uint32_t b = start[t.cell]; b < start[t.cell + 1]; ++b)
                {
                  const uint32_t j = members[b];
                  if (j <= i)
                    continue;
                  const double   reach = radius[i] + radius[j] + skin;
                  const Vec<dim> l     = x[j] + offsets[t.image] - x[i];
                  if (l.squaredNorm() < reach * reach)
                    row.emplace_back(j, t.image);
                }
            std::sort(row.begin(), row.end());
            for (const auto &[j, image] : row)
              {
                pairs.i.push_back(i);
                pairs.j.push_back(j);
                pairs.image.push_back(image);
              }
          }
      }
    // rows were produced cell by cell; order them by (i, j, image)
    std::vector<uint32_t> perm(pairs.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::sort(perm.begin(), perm.end(), [&](uint32_t a, uint32_t b) {
      return std::tie(pairs.i[a], pairs.j[a], pairs.image[a]) < std::tie(pairs.i[b], pairs.j[b], pairs.image[b]);
    });
    PairList sorted;
    sorted.i.reserve(perm.size()), sorted.j.reserve(perm.size()), sorted.image.reserve(perm.size());
    for (uint32_t p : perm)
      {
        sorted.i.push_back(pairs.i[p]);
        sorted.j.push_back(pairs.j[p]);
        sorted.image.push_back(pairs.image[p]);
      }
    pairs = std::move(sorted);
  }

  template <int dim>
  void brute_force_pairs(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &s,
                         const std::vector<double> &radius, double skin, PairList &pairs)
  {
    pairs.clear();
    for (uint32_t i = 0; i < s.size(); ++i)
      for (uint32_t j = i + 1; j < s.size(); ++j)
        {
          std::vector<int> codes;
          cell.for_each_image_within(s[j] - s[i], radius[i] + radius[j] + skin,
                                     [&](const Vec<dim> &, const Eigen::Matrix<int, dim, 1> &n) {
                                       if (ImageCode<dim>::in_range(n))
                                         codes.push_back(ImageCode<dim>::encode(n));
                                       else
                                         codes.push_back(-1); // an image beyond the stencil: reported as 255
                                     });
          std::sort(codes.begin(), codes.end());
          for (int code : codes)
            {
              pairs.i.push_back(i);
              pairs.j.push_back(j);
              pairs.image.push_back(static_cast<uint8_t>(code < 0 ? 255 : code));
            }
        }
  }

  template class LinkedCells<2>;
  template class LinkedCells<3>;
  template void brute_force_pairs<2>(const PeriodicCell<2> &, const std::vector<Vec<2>> &, const std::vector<double> &,
                                     double, PairList &);
  template void brute_force_pairs<3>(const PeriodicCell<3> &, const std::vector<Vec<3>> &, const std::vector<double> &,
                                     double, PairList &);
} // namespace fe2dem::micro
