// The pool of material points (DESIGN.md, coupling/): points are owned by ranks independently of the
// mesh partition (contiguous ranges of the sorted global id list), every evaluation sends the trial
// strains to the owners and brings the answers back with collective MPI calls (no master process),
// and tangents come from finite-difference probes of copies of the converged state.
//
// A Point is a value type with
//   PointAnswer<dim> apply(const Tensor2<dim> &strain);        // trial from the committed state
//   PointAnswer<dim> probe(const Tensor2<dim> &strain) const;  // the same on a copy, trial untouched
//   PointAnswer<dim> committed_answer() const;                  // the committed state's own answer
//   void commit(); void rollback();
//   Tensor4<dim> affine_tangent() const;                      // a cheap tangent without probes
//   std::vector<char> save() const; void load(const std::vector<char> &); // moving between ranks
//   std::string setup_differences() const;                     // optional: loaded vs set-up parameters
//   static std::vector<std::string> diagnostic_names();
//   void diagnostics(double *values) const;                     // of the committed state
#pragma once

#include <fe2dem/base/errors.h>
#include <fe2dem/coupling/exchange.h>
#include <fe2dem/coupling/fd_tangent.h>
#include <fe2dem/coupling/load_balance.h>
#include <fe2dem/coupling/point_state_codec.h>
#include <fe2dem/coupling/material.h>

#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>
#include <type_traits>

namespace fe2dem::coupling
{
  template <class Point, class = void>
  struct has_setup_differences : std::false_type
  {};
  template <class Point>
  struct has_setup_differences<Point, std::void_t<decltype(std::declval<const Point &>().setup_differences())>>
    : std::true_type
  {};

  enum class TangentStrategy
  {
    full_newton,    ///< probe at every tangent request
    modified_newton, ///< probe at the first tangent request of a load step, reuse it after
    affine,          ///< no probes: the point's affine (Voigt) contact-stiffness tangent
    relaxed          ///< no probes: the point's relaxed tangent (probes where it has none)
  };

  /// A Point with a tangent of its own that may be missing: std::optional<Tensor4<dim>> relaxed_tangent().
  template <class Point, class = void>
  struct has_relaxed_tangent : std::false_type
  {};
  template <class Point>
  struct has_relaxed_tangent<Point, std::void_t<decltype(std::declval<const Point &>().relaxed_tangent())>>
    : std::true_type
  {};

  /// A Point that can answer a strain from a linear model of its committed state where that is exact
  /// enough: std::optional<std::pair<PointAnswer<dim>, Tensor4<dim>>> quiet_answer(strain, margin) (the
  /// DEM RVE's elastic contact network, issue 25, 3).
  template <class Point, class = void>
  struct has_quiet_answer : std::false_type
  {};
  template <class Point>
  struct has_quiet_answer<Point, std::void_t<decltype(std::declval<const Point &>().quiet_answer(
                                   std::declval<decltype(std::declval<const Point &>().committed_answer().stress)>(), 0.1))>>
    : std::true_type
  {};

  /// A Point with a finite-strain form: void set_kinematics(Kinematics), after which apply and probe take
  /// H = F - I and answer P (coupling/material.h).
  template <class Point, class = void>
  struct has_finite_strain : std::false_type
  {};
  template <class Point>
  struct has_finite_strain<Point, std::void_t<decltype(std::declval<Point &>().set_kinematics(Kinematics::finite_strain))>>
    : std::true_type
  {};

  struct PoolParameters
  {
    FiniteDifference scheme     = FiniteDifference::forward;
    double           probe_size = 1e-4; ///< h, a strain
    TangentStrategy  strategy   = TangentStrategy::full_newton;
    std::string      work_name  = "work"; ///< column name of PointAnswer::work in the statistics
    unsigned int     rebalance_every = 0; ///< reassign points by measured cost every N commits (0: never)
    double           tangent_floor   = 0; ///< FD tangent eigenvalues raised to this fraction of the largest (0: off)
    /// > 0: probe only the strain directions the point's strain excites, its component at least this
    /// fraction of the largest (fd_tangent.h probed_tangent); the others take the affine tangent's columns
    double           excited_fraction = 0;
    /// Quiet points (issue 25, 3): a trial whose increment keeps the point's linear model valid (the DEM
    /// RVE: its contact network elastic with this margin) is answered by that model, and the point runs
    /// once, at commit, to the converged strain; an answer off that run's by more than quiet_tolerance
    /// (relative) is counted as a violation.
    bool             skip_quiet_points = false;
    double           quiet_margin      = 0.1;
    double           quiet_tolerance   = 1e-2;
  };


  template <int dim, class Point>
  class PointPool : public MaterialEvaluator<dim>
  {
  public:
    using Factory = std::function<Point(const MaterialPointId &)>;
    /// A point whose parameters depend on where it is (set_point_positions; (0, 0, 0) when none given).
    /// Every rank learns every point's position in setup(), so a point moved to another rank is rebuilt
    /// with the same parameters.
    using PlacedFactory = std::function<Point(const MaterialPointId &, const std::array<double, 3> &)>;

    PointPool(MPI_Comm comm, Factory factory, const PoolParameters &parameters, std::string name)
      : PointPool(comm, placed(std::move(factory)), parameters, std::move(name))
    {}
    PointPool(MPI_Comm comm, PlacedFactory factory, const PoolParameters &parameters, std::string name)
      : comm_(comm), factory_(std::move(factory)), parameters_(parameters), name_(std::move(name))
    {
      MPI_Comm_rank(comm_, &rank_);
      MPI_Comm_size(comm_, &n_ranks_);
      if (!(parameters_.probe_size > 0))
        throw std::invalid_argument("probe size must be > 0");
      if (const char *at = std::getenv("FE2DEM_NAN_AT"))
        {
          unsigned long n = 0;
          int           r = -1;
          if (std::sscanf(at, "%lu %d", &n, &r) != 2)
            throw base::InputError(std::string("FE2DEM_NAN_AT='") + at + "': expected 'EVALUATION RANK'");
          nan_at_evaluation_ = r == rank_ ? n : 0;
        }
    }

    std::string name() const override { return name_; }

  protected:
    void accept_kinematics(Kinematics kinematics) override
    {
      if constexpr (!has_finite_strain<Point>::value)
        MaterialEvaluator<dim>::accept_kinematics(kinematics); // refuses finite strain
    }

  public:

    /// The factory of points that a saved state overwrites at once (a point moved here by rebalance()):
    /// it may skip what the state replaces, e.g. a DEM packing's compaction. Default: the factory.
    void set_loading_factory(Factory factory) { loading_factory_ = placed(std::move(factory)); }
    void set_loading_factory(PlacedFactory factory) { loading_factory_ = std::move(factory); }

    void set_point_positions(const std::vector<std::array<double, 3>> &positions) override { positions_ = positions; }

    void setup(const std::vector<MaterialPointId> &local_points) override
    {
      // Every rank learns every id; the sorted list is cut into n_ranks contiguous ranges, so the
      // owner of a point depends on the set of points only, never on the mesh partition.
      if (!positions_.empty() && positions_.size() != local_points.size())
        throw std::logic_error(name_ + ": " + std::to_string(positions_.size()) + " positions for " +
                               std::to_string(local_points.size()) + " material points");
      struct Placed
      {
        MaterialPointId       id;
        std::array<double, 3> x;
      };
      std::vector<Placed> mine_placed(local_points.size());
      for (std::size_t k = 0; k < local_points.size(); ++k)
        mine_placed[k] = Placed{local_points[k], positions_.empty() ? std::array<double, 3>{} : positions_[k]};
      std::vector<int> counts;
      std::vector<std::vector<Placed>> to_all(n_ranks_, mine_placed);
      auto all = detail::exchange(comm_, to_all, counts);
      std::sort(all.begin(), all.end(), [](const Placed &a, const Placed &b) { return a.id < b.id; });
      all_ids_.resize(all.size());
      all_positions_.resize(all.size());
      for (std::size_t k = 0; k < all.size(); ++k)
        all_ids_[k] = all[k].id, all_positions_[k] = all[k].x;
      if (std::adjacent_find(all_ids_.begin(), all_ids_.end()) != all_ids_.end())
        throw std::logic_error("material point ids are not unique across ranks");
      owned_.clear();
      owner_.assign(all_ids_.size(), 0);
      for (int r = 0; r < n_ranks_; ++r)
        for (std::size_t k = first_of(r); k < first_of(r + 1); ++k)
          owner_[k] = r;
      // Setting points up can take minutes (a DEM RVE compacts its packing): rank 0 reports progress.
      const auto   start    = std::chrono::steady_clock::now();
      const std::size_t mine = first_of(rank_ + 1) - first_of(rank_);
      double       reported = 0;
      std::string failure; // this rank's first point that could not be set up; 'I' input error, 'E' other
      for (std::size_t k = first_of(rank_); k < first_of(rank_ + 1); ++k)
        {
          try
            {
              owned_.push_back(Entry{all_ids_[k], configured(factory_(all_ids_[k], all_positions_[k])), false, false, {}, {}, {}, {}, {}, {}, 0.0});
            }
          catch (const std::exception &e)
            {
              failure = (dynamic_cast<const base::InputError *>(&e) ? "I" : "E") + std::string("material point (") +
                        point_name(all_ids_[k]) + ") on rank " + std::to_string(rank_) + ": " + e.what();
              break;
            }
          const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          if (rank_ == 0 && seconds > reported + 30)
            {
              reported = seconds;
              std::printf("  %s: %zu of %zu points set up on rank 0 (%.0f s)\n", name_.c_str(), owned_.size(), mine,
                          seconds);
              std::fflush(stdout);
            }
        }
      // Collective verdict, so that no rank waits in the solver for another that gave up (issue 28, 4).
      if (failure = detail::first_message(comm_, failure); !failure.empty())
        {
          if (failure[0] == 'I')
            throw base::InputError(failure.substr(1));
          throw std::runtime_error(failure.substr(1));
        }
      for (auto &e : owned_)
        {
          e.committed_strain = Tensor2<dim>{};
          e.committed_answer = e.point.committed_answer();
        }
    }

    void evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                  std::vector<MaterialResponse<dim>> &responses) override
    {
      std::vector<std::vector<WireRequest>> buckets(n_ranks_);
      std::vector<std::vector<std::size_t>> origin(n_ranks_);
      for (std::size_t k = 0; k < requests.size(); ++k)
        {
          const int owner = owner_of(requests[k].id);
          const TangentRequest tangent = !need_tangent      ? TangentRequest::none
                                         : refresh_tangents_ ? TangentRequest::fresh
                                                             : TangentRequest::as_strategy_allows;
          buckets[owner].push_back(WireRequest{requests[k].id.cell, requests[k].id.q, tangent, requests[k].strain});
          origin[owner].push_back(k);
        }
      if (need_tangent)
        refresh_tangents_ = false;
      std::vector<int> from_counts;
      const auto       incoming = detail::exchange(comm_, buckets, from_counts);

      std::vector<std::vector<WireResponse>> answers(n_ranks_);
      std::size_t                            at = 0;
      for (int r = 0; r < n_ranks_; ++r)
        for (int c = 0; c < from_counts[r]; ++c, ++at)
          answers[r].push_back(answer(incoming[at]));

      std::vector<int> counts;
      const auto       back = detail::exchange(comm_, answers, counts);
      responses.resize(requests.size());
      at = 0;
      for (int r = 0; r < n_ranks_; ++r)
        for (int c = 0; c < counts[r]; ++c, ++at)
          {
            const WireResponse &w   = back[at];
            auto               &out = responses[origin[r][c]];
            out.stress              = w.stress;
            out.tangent             = w.tangent;
            out.status              = static_cast<MaterialStatus>(w.status);
            out.message             = w.message;
          }
    }

    void refresh_tangents() override { refresh_tangents_ = true; }

    void commit() override
    {
      std::string failure; // of a quiet point's run: said on every rank, so that none waits for another
      for (auto &e : owned_)
        {
          // Probes start from the committed state: a new one needs new probes. A point the step left
          // at its committed strain keeps its state and the tangent probed there.
          const bool unchanged = !e.has_trial && e.tangent_strain == e.committed_strain;
          if (e.has_trial && e.quiet && failure.empty())
            failure = run_quiet_trial(e);
          if (!failure.empty())
            continue;
          if (e.has_trial)
            {
              e.was_quiet = e.quiet;
              e.quiet     = false;
              e.point.commit();
              e.committed_strain = e.trial_strain;
              e.committed_answer = e.trial_answer;
            }
          e.has_trial     = false;
          e.tangent_valid = e.tangent_valid && unchanged;
        }
      if (failure = detail::first_message(comm_, failure); !failure.empty())
        throw base::SimulationError(failure);
      ++n_commits_;
      if (parameters_.rebalance_every > 0 && n_commits_ % parameters_.rebalance_every == 0)
        rebalance();
    }

    /// Reassigns the points by their measured cost and moves the committed states of those that
    /// change owner (collective, after a commit). A point's own cost is the CPU time of its
    /// evaluations and probes; a rank's slowness is its wall time over its CPU time on them (above 1
    /// when its core is shared with other load); both are smoothed over the intervals (mean with the
    /// previous value), and a rank's predicted time is the sum of its points' costs times its
    /// slowness. Points stay where they are while the current owners' predicted slowest rank is
    /// within `tolerance` of the mean, or when no new assignment would be better.
    void rebalance(double tolerance = 0.05)
    {
      struct Cost
      {
        std::uint64_t index;
        double        seconds;
      };
      double local[2] = {0, 0};
      for (const auto &e : owned_)
        local[0] += e.seconds, local[1] += e.cpu_seconds;
      if (local[0] > 0 && local[1] > 0)
        {
          const double measured = std::max(1.0, local[0] / local[1]);
          slowness_             = slowness_ > 0 ? 0.5 * (slowness_ + measured) : measured;
        }
      const double mine = slowness_ > 0 ? slowness_ : 1.0;
      std::vector<double> slowness(n_ranks_);
      MPI_Allgather(&mine, 1, MPI_DOUBLE, slowness.data(), 1, MPI_DOUBLE, comm_);
      std::vector<std::vector<Cost>> to_all(n_ranks_);
      for (auto &e : owned_)
        {
          const double own = e.cpu_seconds > 0 ? e.cpu_seconds : e.seconds / mine;
          e.cost           = e.cost > 0 ? 0.5 * (e.cost + own) : own;
          for (auto &bucket : to_all)
            bucket.push_back(Cost{index_of(e.id), e.cost});
        }
      std::vector<int> counts;
      const auto       costs_in = detail::exchange(comm_, to_all, counts);
      std::vector<double> cost(all_ids_.size(), 0.0);
      for (const auto &c : costs_in)
        cost[c.index] = c.seconds;
      // From the current owners (few moves), unless a fresh assignment is clearly better.
      const double current = predicted_imbalance(cost, owner_, slowness, n_ranks_);
      auto         next    = refine_assignment(cost, owner_, n_ranks_, slowness);
      const auto   fresh   = balance_by_cost(cost, n_ranks_, slowness);
      if (predicted_imbalance(cost, fresh, slowness, n_ranks_) < predicted_imbalance(cost, next, slowness, n_ranks_) - 0.5 * tolerance)
        next = fresh;
      if (current <= 1 + tolerance || predicted_imbalance(cost, next, slowness, n_ranks_) >= current)
        {
          for (auto &e : owned_)
            e.seconds = e.cpu_seconds = 0;
          return;
        }
      reassign(next);
    }

    /// Seconds this rank spent on its points (evaluations and probes) since setup.
    double work_seconds() const override { return work_seconds_; }

    /// Moves every point to next[k], the new owner of the k-th point of the sorted id list (collective;
    /// the same vector on every rank). Committed states travel as bytes: answers do not change.
    void reassign(const std::vector<int> &next)
    {
      if (next.size() != all_ids_.size())
        throw std::logic_error("reassign: one owner per material point is needed");
      std::vector<int> counts;

      std::vector<std::vector<char>> outgoing(n_ranks_);
      std::vector<Entry>             kept;
      for (auto &e : owned_)
        {
          const int to = next[index_of(e.id)];
          if (to == rank_)
            {
              kept.push_back(std::move(e));
              continue;
            }
          const std::vector<char> bytes = pack(e);
          outgoing[to].insert(outgoing[to].end(), bytes.begin(), bytes.end());
          ++stats_.migrated;
        }
      const auto incoming = detail::exchange(comm_, outgoing, counts);
      for (std::size_t at = 0; at < incoming.size();)
        {
          const auto record = decode_point_state<dim>(incoming, at, &at);
          Entry      e{record.id, configured((loading_factory_ ? loading_factory_ : factory_)(record.id, all_positions_[index_of(record.id)])), false, false, {}, {}, {}, {}, {}, {}, 0.0};
          unpack(record, e);
          kept.push_back(std::move(e));
        }
      std::sort(kept.begin(), kept.end(), [](const Entry &a, const Entry &b) { return a.id < b.id; });
      owned_ = std::move(kept);
      owner_ = next;
      for (auto &e : owned_)
        e.seconds = e.cpu_seconds = 0;
    }

    void rollback() override
    {
      for (auto &e : owned_)
        {
          if (e.has_trial)
            e.point.rollback();
          e.has_trial     = false;
          e.quiet         = false;
          e.tangent_valid = false;
        }
    }

    std::vector<std::string> diagnostic_names() const override { return Point::diagnostic_names(); }

    void diagnostics(const std::vector<MaterialPointId> &points, std::vector<double> &values) const override
    {
      const std::size_t                      n_fields = Point::diagnostic_names().size();
      std::vector<std::vector<MaterialPointId>> buckets(n_ranks_);
      std::vector<std::vector<std::size_t>>  origin(n_ranks_);
      for (std::size_t k = 0; k < points.size(); ++k)
        {
          const int owner = owner_of(points[k]);
          buckets[owner].push_back(points[k]);
          origin[owner].push_back(k);
        }
      std::vector<int> counts;
      const auto       incoming = detail::exchange(comm_, buckets, counts);
      std::vector<std::vector<double>> replies(n_ranks_);
      std::size_t                      at = 0;
      for (int r = 0; r < n_ranks_; ++r)
        for (int c = 0; c < counts[r]; ++c, ++at)
          {
            std::vector<double> v(n_fields);
            entry(incoming[at]).point.diagnostics(v.data());
            replies[r].insert(replies[r].end(), v.begin(), v.end());
          }
      const auto back = detail::exchange(comm_, replies, counts);
      values.assign(points.size() * n_fields, 0.0);
      at = 0;
      for (int r = 0; r < n_ranks_; ++r)
        for (int c = 0; c < counts[r] / static_cast<int>(std::max<std::size_t>(n_fields, 1)); ++c)
          for (std::size_t f = 0; f < n_fields; ++f, ++at)
            values[origin[r][c] * n_fields + f] = back[at];
    }

    std::vector<std::pair<std::string, double>> step_statistics() override
    {
      double local[4] = {stats_.work, stats_.seconds, stats_.asymmetry, stats_.forward_backward};
      double sum[2], max[4];
      MPI_Allreduce(local, sum, 2, MPI_DOUBLE, MPI_SUM, comm_);
      MPI_Allreduce(local, max, 4, MPI_DOUBLE, MPI_MAX, comm_);
      double apart_committed = 0; // points whose committed answer came apart: a state, not per step
      for (const auto &e : owned_)
        apart_committed += e.committed_answer.apart ? 1.0 : 0.0;
      double counts_local[13] = {stats_.evaluations, stats_.probes,   stats_.not_converged, stats_.one_sided,
                                 stats_.migrated,    stats_.raised,   stats_.relaxed,       stats_.relaxed_fallbacks,
                                 stats_.quiet,       stats_.quiet_violations, stats_.apart, stats_.skipped,
                                 apart_committed};
      double counts[13];
      MPI_Allreduce(counts_local, counts, 13, MPI_DOUBLE, MPI_SUM, comm_);
      stats_ = Statistics{};
      const double mean_seconds = sum[1] / n_ranks_;
      return {{parameters_.work_name, sum[0]},
              {"point_evaluations", counts[0]},
              {"tangent_probes", counts[1]},
              {"unexcited_probe_directions", counts[11]},
              {"points_not_converged", counts[2]},
              {"points_apart", counts[10]},
              {"points_apart_committed", counts[12]},
              {"one_sided_tangents", counts[3]},
              {"raised_tangents", counts[5]},
              {"relaxed_tangents", counts[6]},
              {"relaxed_tangent_fallbacks", counts[7]},
              {"quiet_answers", counts[8]},
              {"quiet_violations", counts[9]},
              {"migrated_points", counts[4]},
              {"point_seconds_total", sum[1]},
              {"point_seconds_slowest_rank", max[1]},
              {"rank_imbalance", mean_seconds > 0 ? max[1] / mean_seconds : 1.0},
              {"rank_work_imbalance", sum[0] > 0 ? max[0] * n_ranks_ / sum[0] : 1.0},
              {"tangent_asymmetry_max", max[2]},
              {"tangent_forward_backward_max", max[3]}};
    }

    std::vector<MaterialPointId> held_points() const override
    {
      std::vector<MaterialPointId> ids;
      for (const auto &e : owned_)
        ids.push_back(e.id);
      return ids;
    }

    /// The committed state of an owned point, in the format that moves points between ranks.
    std::vector<char> save_point(const MaterialPointId &id) const override { return pack(entry(id)); }

    void load_point(const MaterialPointId &id, const std::vector<char> &bytes) override
    {
      Entry      &e    = entry(id);
      std::size_t end  = 0;
      const auto  record = decode_point_state<dim>(bytes, 0, &end);
      if (!(record.id == id))
        throw std::runtime_error("a saved material point state belongs to another point");
      if (end != bytes.size())
        throw std::runtime_error("a saved material point state has trailing data (from another build?)");
      unpack(record, e);
      e.has_trial = false;
      e.seconds     = 0;
      e.cpu_seconds = 0;
    }

    std::string loaded_parameter_differences() const override
    {
      if constexpr (has_setup_differences<Point>::value)
        for (const auto &e : owned_)
          if (const std::string d = e.point.setup_differences(); !d.empty())
            return d;
      return {};
    }

    /// The point's own bytes (Point::save) in a state save_point returned, and the committed stress.
    static std::vector<char> point_bytes(const std::vector<char> &saved, Tensor2<dim> *committed_stress = nullptr)
    {
      std::size_t end    = 0;
      auto        record = decode_point_state<dim>(saved, 0, &end);
      if (end != saved.size())
        throw std::runtime_error("a saved material point state has the wrong size (corrupt, or from another build?)");
      if (committed_stress)
        *committed_stress = record.committed_stress;
      return std::move(record.point_bytes);
    }

    std::size_t  n_owned() const { return owned_.size(); }
    int          owner(const MaterialPointId &id) const { return owner_of(id); }
    std::size_t  n_points() const { return all_ids_.size(); }
    const Point &owned_point(std::size_t k) const { return owned_[k].point; }

  private:
    /// What a request asks of the tangent (sent as bytes: a 32-bit enum).
    enum class TangentRequest : std::uint32_t
    {
      none,
      as_strategy_allows, ///< the strategy's (modified Newton reuses the step's first)
      fresh               ///< probed afresh (refresh_tangents())
    };
    struct WireRequest
    {
      std::uint64_t  cell;
      std::uint32_t  q;
      TangentRequest need_tangent;
      Tensor2<dim>   strain;
    };
    struct WireResponse
    {
      Tensor2<dim> stress;
      Tensor4<dim> tangent;
      int          status;
      char         message[196];
    };
    struct Entry
    {
      MaterialPointId  id;
      Point            point;
      bool             has_trial = false, tangent_valid = false;
      Tensor2<dim>     committed_strain{}, trial_strain{}, tangent_strain{};
      PointAnswer<dim> committed_answer, trial_answer;
      Tensor4<dim>     tangent{};
      double           seconds = 0; ///< measured seconds of this point since the last rebalance
      double           cpu_seconds = 0; ///< its CPU time in the same time
      double           cost    = 0; ///< smoothed own cost per rebalance interval (0: none yet)
      bool             quiet = false;     ///< the trial answer is the point's linear model's
      bool             was_quiet = false; ///< the last committed step's was
      Tensor4<dim>     quiet_tangent{};
    };
    struct Statistics : ProbeStatistics // work: of the evaluations and the probes
    {
      double seconds = 0, evaluations = 0, not_converged = 0;
      double migrated = 0; ///< points sent to another rank by rebalance()
      double relaxed = 0, relaxed_fallbacks = 0; ///< relaxed tangents given, and none there (probed or affine)
      double quiet = 0, quiet_violations = 0; ///< trials answered quietly, commits whose DEM answer differed
      double apart = 0; ///< answers of packings that came apart (DemRveParameters::apart_rule)
    };

    /// A new point with the pool's kinematics.
    Point configured(Point point) const
    {
      if constexpr (has_finite_strain<Point>::value)
        point.set_kinematics(this->kinematics());
      return point;
    }

    /// An entry's committed state as bytes (moves and checkpoints: point_state_codec.h).
    static std::vector<char> pack(const Entry &e)
    {
      PointStateRecord<dim> r;
      r.id               = e.id;
      r.committed_strain = e.committed_strain;
      r.committed_stress = e.committed_answer.stress;
      r.committed_status = e.committed_answer.status;
      r.committed_work   = e.committed_answer.work;
      r.tangent_valid    = e.tangent_valid;
      r.tangent_strain   = e.tangent_strain;
      r.tangent          = e.tangent;
      r.cost             = e.cost;
      r.quiet            = e.was_quiet;
      r.apart            = e.committed_answer.apart;
      r.point_bytes      = e.point.save();
      return encode_point_state<dim>(r);
    }

    /// Restores the committed state of a record into e (whose point is of the same kind).
    static void unpack(const PointStateRecord<dim> &r, Entry &e)
    {
      e.point.load(r.point_bytes);
      e.committed_strain        = r.committed_strain;
      e.committed_answer        = PointAnswer<dim>{};
      e.committed_answer.stress = r.committed_stress;
      e.committed_answer.status = r.committed_status;
      e.committed_answer.work   = r.committed_work;
      e.committed_answer.apart  = r.apart;
      e.tangent_valid           = r.tangent_valid;
      e.tangent_strain          = r.tangent_strain;
      e.tangent                 = r.tangent;
      e.cost                    = r.cost;
      e.was_quiet               = r.quiet;
    }

    /// The DEM run a quiet trial deferred: the state moves to the converged strain (the answer the
    /// solver used was the model's; one farther from this run's than quiet_tolerance is counted).
    /// Returns why the run failed (empty: it did not).
    std::string run_quiet_trial(Entry &e)
    {
      const auto   start = std::chrono::steady_clock::now();
      const double cpu   = thread_cpu_seconds();
      const auto   a     = e.point.apply(e.trial_strain);
      stats_.work += a.work;
      ++stats_.evaluations;
      if (a.status == MaterialStatus::failed)
        return "material point (" + point_name(e.id) + ") on rank " + std::to_string(rank_) +
               ": the run of its quiet trial to the converged strain failed: " + a.message;
      double difference = 0, size = 0;
      for (std::size_t k = 0; k < a.stress.size(); ++k)
        difference += (a.stress[k] - e.trial_answer.stress[k]) * (a.stress[k] - e.trial_answer.stress[k]),
          size += a.stress[k] * a.stress[k];
      if (!(difference <= parameters_.quiet_tolerance * parameters_.quiet_tolerance * size))
        ++stats_.quiet_violations;
      e.trial_answer = a;
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      e.seconds += seconds, e.cpu_seconds += thread_cpu_seconds() - cpu;
      stats_.seconds += seconds, work_seconds_ += seconds;
      return {};
    }

    /// CPU time of the calling thread (POSIX CLOCK_THREAD_CPUTIME_ID): what a point costs whether or
    /// not the core is shared.
    static double thread_cpu_seconds()
    {
      timespec t{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
      return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
    }

    std::size_t index_of(const MaterialPointId &id) const
    {
      const auto it = std::lower_bound(all_ids_.begin(), all_ids_.end(), id);
      if (it == all_ids_.end() || !(*it == id))
        throw std::logic_error("a material point that was not set up was requested");
      return static_cast<std::size_t>(it - all_ids_.begin());
    }

    std::size_t first_of(int rank) const { return all_ids_.size() * static_cast<std::size_t>(rank) / n_ranks_; }

    int owner_of(const MaterialPointId &id) const { return owner_[index_of(id)]; }

    Entry &entry(const MaterialPointId &id) const
    {
      const auto it = std::lower_bound(owned_.begin(), owned_.end(), id,
                                       [](const Entry &e, const MaterialPointId &i) { return e.id < i; });
      if (it == owned_.end() || !(it->id == id))
        throw std::logic_error("a material point was routed to a rank that does not own it");
      return const_cast<Entry &>(*it);
    }

    static void set_message(WireResponse &w, const std::string &m)
    {
      std::memset(w.message, 0, sizeof w.message);
      std::strncpy(w.message, m.c_str(), sizeof w.message - 1);
    }

    WireResponse answer(const WireRequest &request)
    {
      const auto   start = std::chrono::steady_clock::now();
      const double cpu   = thread_cpu_seconds();
      Entry       &e     = entry(MaterialPointId{request.cell, request.q});
      WireResponse w{};
      // The committed strain is answered by the committed state itself: no work for an unchanged point.
      if (request.strain == e.committed_strain)
        {
          if (e.has_trial)
            e.point.rollback();
          e.has_trial   = false;
          e.quiet       = false;
          e.trial_answer = e.committed_answer;
        }
      else if (!(e.has_trial && request.strain == e.trial_strain)) // the same trial again: its answer
        {
          e.quiet = false;
          if constexpr (has_quiet_answer<Point>::value)
            if (parameters_.skip_quiet_points)
              if (auto q = e.point.quiet_answer(request.strain, parameters_.quiet_margin))
                {
                  e.trial_answer  = q->first;
                  e.quiet_tangent = q->second;
                  e.quiet         = true;
                  ++stats_.quiet;
                }
          if (!e.quiet)
            {
              e.trial_answer = e.point.apply(request.strain);
              stats_.work += e.trial_answer.work;
              ++stats_.evaluations;
              if (nan_at_evaluation_ == stats_.evaluations) // the test hook, once: this answer's stress is NaN
                e.trial_answer.stress[0] = std::numeric_limits<double>::quiet_NaN(), nan_at_evaluation_ = 0;
            }
          e.trial_strain = request.strain;
          e.has_trial    = true;
        }
      const PointAnswer<dim> &a = e.trial_answer;
      w.stress                  = a.stress;
      w.status                  = static_cast<int>(a.status);
      set_message(w, a.message);
      if (a.status == MaterialStatus::not_converged)
        ++stats_.not_converged;
      const bool wants_tangent = request.need_tangent != TangentRequest::none;
      bool answered = false;
      if (a.apart)
        ++stats_.apart;
      if (a.stress_free) // a packing that came apart, answered stress free: no stiffness, no probes
        w.tangent = Tensor4<dim>{}, answered = true;
      if constexpr (has_quiet_answer<Point>::value)
        if (wants_tangent && parameters_.skip_quiet_points)
          {
            // a quiet trial: its model's tangent; the step's start of a point that was quiet: the model's
            // at zero increment, no probes (quiet points mostly stay quiet: unloading past a peak)
            if (e.quiet)
              w.tangent = e.quiet_tangent, answered = true;
            else if (e.was_quiet && !e.has_trial)
              if (auto q = e.point.quiet_answer(request.strain, parameters_.quiet_margin))
                w.tangent = q->second, answered = true;
          }
      if (!answered && wants_tangent && a.status != MaterialStatus::failed && parameters_.strategy == TangentStrategy::affine)
        w.tangent = e.point.affine_tangent(), answered = true;
      if constexpr (has_relaxed_tangent<Point>::value)
        if (!answered && wants_tangent && a.status != MaterialStatus::failed && parameters_.strategy == TangentStrategy::relaxed)
          {
            if (const auto relaxed = e.point.relaxed_tangent())
              {
                w.tangent = *relaxed, answered = true;
                ++stats_.relaxed;
                if (this->kinematics() == Kinematics::finite_strain
                      ? floor_piola_tangent_eigenvalues<dim>(w.tangent, a.stress, request.strain, parameters_.tangent_floor)
                      : floor_tangent_eigenvalues<dim>(w.tangent, parameters_.tangent_floor))
                  ++stats_.raised;
              }
            else
              ++stats_.relaxed_fallbacks; // probed below, or the affine tangent of a packing that came apart
          }
      // a packing that came apart and answers its own stress (ApartRule::relaxed_stress) without a network
      // tangent: the affine one of the contacts it has left, not probes of a gas that does not come to rest
      if (!answered && wants_tangent && a.apart && a.status != MaterialStatus::failed)
        w.tangent = e.point.affine_tangent(), answered = true;
      if (wants_tangent && a.status != MaterialStatus::failed && !answered)
        {
          const bool fresh = parameters_.strategy == TangentStrategy::full_newton ||
                             parameters_.strategy == TangentStrategy::relaxed ||
                             request.need_tangent == TangentRequest::fresh;
          if (!e.tangent_valid || (fresh && !(e.tangent_strain == request.strain)))
            {
              e.tangent = probed_tangent<dim>(e.point, request.strain, a.stress, parameters_.probe_size,
                                              parameters_.scheme, parameters_.tangent_floor, stats_, this->kinematics(),
                                              parameters_.excited_fraction);
              e.tangent_valid  = true;
              e.tangent_strain = request.strain;
            }
          w.tangent = e.tangent;
        }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      e.seconds += seconds;
      e.cpu_seconds += thread_cpu_seconds() - cpu;
      stats_.seconds += seconds;
      work_seconds_ += seconds;
      return w;
    }

    MPI_Comm                     comm_;
    int                          rank_ = 0, n_ranks_ = 1;
    static PlacedFactory placed(Factory f)
    {
      return [f = std::move(f)](const MaterialPointId &id, const std::array<double, 3> &) { return f(id); };
    }

    PlacedFactory                factory_, loading_factory_;
    PoolParameters               parameters_;
    std::string                  name_;
    std::vector<MaterialPointId> all_ids_;
    std::vector<std::array<double, 3>> all_positions_;  ///< of all_ids_[k]
    std::vector<std::array<double, 3>> positions_;      ///< of this rank's points, in setup's order
    std::vector<int>             owner_; ///< owner rank of all_ids_[k]
    std::vector<Entry>           owned_;
    unsigned long                n_commits_ = 0;
    double                       work_seconds_ = 0;
    double                       slowness_     = 0; ///< this rank's smoothed wall over CPU time (0: none yet)
    bool                         refresh_tangents_ = false; ///< the next tangent request probes afresh
    Statistics                   stats_;
    /// Test hook of a non-finite RVE answer (tests/apps/fe2dem_rank_errors.sh, issue 29): with
    /// FE2DEM_NAN_AT="N RANK", the N-th point evaluation of the first step on that rank answers a NaN
    /// stress, once (0: never).
    unsigned long nan_at_evaluation_ = 0;
  };
} // namespace fe2dem::coupling
