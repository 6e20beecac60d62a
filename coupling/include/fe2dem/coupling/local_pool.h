// The serial pool of material points: the points of this rank's own cells, evaluated where they are
// (no ownership, no messages), for pointwise materials that cost little (von Mises). It serves the same
// Point concept as the MPI pool (coupling/point_pool.h), so a material point is written once and
// either pool holds it:
//   PointAnswer<dim> apply(const Tensor2<dim> &strain);        // trial from the committed state
//   PointAnswer<dim> probe(const Tensor2<dim> &strain) const;  // the same on a copy, trial untouched
//   void commit(); void rollback();
//   std::vector<char> save() const; void load(const std::vector<char> &); // throws on a wrong size
//   static std::vector<std::string> diagnostic_names(); void diagnostics(double *values) const;
// and, where the model has one, its exact tangent at a strain from the committed state
//   Tensor4<dim> algorithmic_tangent(const Tensor2<dim> &strain) const;
// otherwise the tangent is probed by finite differences (coupling/fd_tangent.h), which falls back on
//   Tensor4<dim> affine_tangent() const;
// where probes fail.
#pragma once

#include <fe2dem/coupling/fd_tangent.h>
#include <fe2dem/coupling/material.h>

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <type_traits>

namespace fe2dem::coupling
{
  template <class Point, class Strain, class = void>
  struct has_algorithmic_tangent : std::false_type
  {};
  template <class Point, class Strain>
  struct has_algorithmic_tangent<
    Point, Strain, std::void_t<decltype(std::declval<const Point &>().algorithmic_tangent(std::declval<const Strain &>()))>>
    : std::true_type
  {};

  /// Finite differences of a LocalPool whose points have no algorithmic tangent.
  struct LocalProbes
  {
    FiniteDifference scheme        = FiniteDifference::central;
    double           probe_size    = 1e-7;
    double           tangent_floor = 0;
  };

  template <int dim, class Point>
  class LocalPool : public MaterialEvaluator<dim>
  {
  public:
    using Factory = std::function<Point(const MaterialPointId &)>;
    /// A point whose parameters depend on where it is (set_point_positions; (0, 0, 0) when none given).
    using PlacedFactory = std::function<Point(const MaterialPointId &, const std::array<double, 3> &)>;

    LocalPool(std::string name, Factory factory, const LocalProbes &probes = {})
      : LocalPool(std::move(name), PlacedFactory([f = std::move(factory)](const MaterialPointId &id,
                                                                           const std::array<double, 3> &) { return f(id); }),
                  probes)
    {}
    LocalPool(std::string name, PlacedFactory factory, const LocalProbes &probes = {})
      : name_(std::move(name)), factory_(std::move(factory)), probes_(probes)
    {}

    void set_point_positions(const std::vector<std::array<double, 3>> &positions) override { positions_ = positions; }

    std::string name() const override { return name_; }

    void setup(const std::vector<MaterialPointId> &local_points) override
    {
      points_.clear();
      points_.reserve(local_points.size());
      if (!positions_.empty() && positions_.size() != local_points.size())
        throw std::logic_error(name_ + ": " + std::to_string(positions_.size()) + " positions for " +
                               std::to_string(local_points.size()) + " material points");
      for (std::size_t k = 0; k < local_points.size(); ++k)
        points_.push_back(Entry{local_points[k], factory_(local_points[k], positions_.empty() ? std::array<double, 3>{} : positions_[k]),
                                false});
      std::sort(points_.begin(), points_.end(), [](const Entry &a, const Entry &b) { return a.id < b.id; });
      if (std::adjacent_find(points_.begin(), points_.end(), [](const Entry &a, const Entry &b) { return a.id == b.id; }) !=
          points_.end())
        throw std::logic_error(name_ + ": material point ids are not unique");
    }

    void evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                  std::vector<MaterialResponse<dim>> &responses) override
    {
      responses.resize(requests.size());
      for (std::size_t p = 0; p < requests.size(); ++p)
        {
          Entry                 &e = entry(requests[p].id);
          const PointAnswer<dim> a = e.point.apply(requests[p].strain);
          e.has_trial              = true;
          auto &r                  = responses[p];
          r.stress                 = a.stress;
          r.status                 = a.status;
          r.message                = a.message;
          if (need_tangent && a.status != MaterialStatus::failed)
            {
              if constexpr (has_algorithmic_tangent<Point, Tensor2<dim>>::value)
                r.tangent = e.point.algorithmic_tangent(requests[p].strain);
              else
                r.tangent = probed_tangent<dim>(e.point, requests[p].strain, a.stress, probes_.probe_size, probes_.scheme,
                                                probes_.tangent_floor, probe_statistics_);
            }
        }
    }

    void commit() override
    {
      for (auto &e : points_)
        if (e.has_trial)
          e.point.commit(), e.has_trial = false;
    }

    void rollback() override
    {
      for (auto &e : points_)
        if (e.has_trial)
          e.point.rollback(), e.has_trial = false;
    }

    std::vector<std::string> diagnostic_names() const override { return Point::diagnostic_names(); }

    void diagnostics(const std::vector<MaterialPointId> &ids, std::vector<double> &values) const override
    {
      const std::size_t n = Point::diagnostic_names().size();
      values.assign(n * ids.size(), 0.0);
      for (std::size_t p = 0; p < ids.size(); ++p)
        entry(ids[p]).point.diagnostics(values.data() + n * p);
    }

    std::vector<MaterialPointId> held_points() const override
    {
      std::vector<MaterialPointId> ids;
      for (const auto &e : points_)
        ids.push_back(e.id);
      return ids;
    }

    std::vector<char> save_point(const MaterialPointId &id) const override { return entry(id).point.save(); }

    void load_point(const MaterialPointId &id, const std::vector<char> &bytes) override
    {
      Entry &e = entry(id);
      e.point.load(bytes);
      e.has_trial = false;
    }

  private:
    struct Entry
    {
      MaterialPointId id;
      Point           point;
      bool            has_trial = false;
    };

    Entry &entry(const MaterialPointId &id) const
    {
      const auto it = std::lower_bound(points_.begin(), points_.end(), id,
                                       [](const Entry &e, const MaterialPointId &i) { return e.id < i; });
      if (it == points_.end() || !(it->id == id))
        throw std::logic_error(name_ + ": a point that was not set up was requested");
      return const_cast<Entry &>(*it);
    }

    std::string        name_;
    PlacedFactory      factory_;
    std::vector<std::array<double, 3>> positions_;
    LocalProbes        probes_;
    std::vector<Entry> points_;
    ProbeStatistics    probe_statistics_;
  };
} // namespace fe2dem::coupling
