#include <fe2dem/coupling/checkpoint.h>
#include <fe2dem/base/errors.h>
#include <fe2dem/base/files.h>
#include <fe2dem/coupling/exchange.h>

#include <boost/crc.hpp>
#include <hdf5.h>

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <type_traits>

namespace fe2dem::coupling
{
  namespace
  {
    using base::InputError;

    template <class T>
    hid_t native_type()
    {
      if constexpr (std::is_same_v<T, double>)
        return H5T_NATIVE_DOUBLE;
      else if constexpr (std::is_same_v<T, std::uint64_t>)
        return H5T_NATIVE_UINT64;
      else if constexpr (std::is_same_v<T, std::uint32_t>)
        return H5T_NATIVE_UINT32;
      else if constexpr (std::is_same_v<T, std::int32_t>)
        return H5T_NATIVE_INT32;
      else
        {
          static_assert(sizeof(T) == 1);
          return H5T_NATIVE_UINT8;
        }
    }

    /// One HDF5 file opened by every rank of comm through MPI-IO. Dataset creation is collective;
    /// each rank writes its own range of a dataset (independent transfers). MPI_COMM_NULL: opened by
    /// this process alone, without MPI (reading only).
    class ParallelFile
    {
    public:
      ParallelFile(MPI_Comm comm, const std::string &path, bool write) : path_(path)
      {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // errors become messages, not stderr dumps
        const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
        if (comm != MPI_COMM_NULL)
          H5Pset_fapl_mpio(access, comm, MPI_INFO_NULL);
        if (write) // object headers and B-trees of version 2 carry checksums of their own
          H5Pset_libver_bounds(access, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
        id_ = write ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access)
                    : H5Fopen(path.c_str(), H5F_ACC_RDONLY, access);
        H5Pclose(access);
        if (id_ < 0)
          fail(write ? "cannot create the file" : "not an HDF5 file, or truncated");
      }
      ~ParallelFile()
      {
        if (id_ >= 0)
          H5Fclose(id_);
      }
      ParallelFile(const ParallelFile &)            = delete;
      ParallelFile &operator=(const ParallelFile &) = delete;

      /// Closes the file (collective) and reports a failure to flush it.
      void close()
      {
        const herr_t status = H5Fclose(id_);
        id_                 = -1;
        if (status < 0)
          fail("cannot close the file (disk full?)");
      }

      [[noreturn]] void fail(const std::string &why) const { throw InputError("checkpoint " + path_ + ": " + why); }

      void group(const std::string &name)
      {
        const hid_t g = H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (g < 0)
          fail("cannot create the group '" + name + "'");
        H5Gclose(g);
      }

      /// Collective: a 1D dataset of `total` values; this rank writes `count` of them at `offset`.
      /// Collective transfers and no fill values: a rank still filling a dataset it does not write
      /// would otherwise race with the rank that writes it.
      template <class T>
      void write(const std::string &name, std::uint64_t total, std::uint64_t offset, const T *data, std::uint64_t count)
      {
        const hsize_t dims[1] = {total};
        const hid_t   space   = H5Screate_simple(1, dims, nullptr);
        const hid_t   create  = H5Pcreate(H5P_DATASET_CREATE);
        if (total > 0)
          {
            // Every chunk carries a Fletcher-32 checksum that H5Dread verifies (issue 28, 6): a damaged
            // file is refused naming the dataset. Filters need chunks; 1 MiB ones.
            const hsize_t chunk[1] = {std::min<hsize_t>(total, std::max<hsize_t>(1, (1u << 20) / sizeof(T)))};
            H5Pset_chunk(create, 1, chunk);
            H5Pset_fletcher32(create);
          }
        else
          H5Pset_fill_time(create, H5D_FILL_TIME_NEVER);
        const hid_t set = H5Dcreate2(id_, name.c_str(), native_type<T>(), space, H5P_DEFAULT, create, H5P_DEFAULT);
        H5Pclose(create);
        herr_t status = set < 0 ? -1 : 0;
        if (status == 0 && total > 0)
          {
            const hsize_t start[1] = {offset}, n[1] = {std::max<std::uint64_t>(count, 1)};
            const hid_t   memory   = H5Screate_simple(1, n, nullptr);
            if (count > 0)
              H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, n, nullptr);
            else
              H5Sselect_none(space), H5Sselect_none(memory);
            const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
            H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
            status = H5Dwrite(set, native_type<T>(), memory, space, transfer, count > 0 ? data : nullptr);
            H5Pclose(transfer), H5Sclose(memory);
          }
        if (set >= 0)
          H5Dclose(set);
        H5Sclose(space);
        if (status < 0)
          fail("cannot write '" + name + "'");
      }

      /// Collective: rank 0's values (other ranks' copies may differ, e.g. their own wall times in
      /// the history rows; rank 0's are the ones in history.csv).
      template <class T>
      void write_replicated(MPI_Comm comm, const std::string &name, std::vector<T> values)
      {
        int rank = 0;
        MPI_Comm_rank(comm, &rank);
        std::uint64_t n = values.size();
        MPI_Bcast(&n, 1, MPI_UINT64_T, 0, comm);
        values.resize(n);
        MPI_Bcast(values.data(), static_cast<int>(n * sizeof(T)), MPI_BYTE, 0, comm);
        write(name, n, 0, values.data(), rank == 0 ? n : 0);
      }

      bool has(const std::string &name) const { return H5Lexists(id_, name.c_str(), H5P_DEFAULT) > 0; }

      std::uint64_t size(const std::string &name) const
      {
        const hid_t set = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
        if (set < 0)
          fail("no dataset '" + name + "' (not an fe2dem checkpoint, or truncated)");
        const hid_t space   = H5Dget_space(set);
        hsize_t     dims[1] = {0};
        const int   rank    = H5Sget_simple_extent_ndims(space);
        if (rank == 1)
          H5Sget_simple_extent_dims(space, dims, nullptr);
        H5Sclose(space), H5Dclose(set);
        if (rank != 1)
          fail("'" + name + "' is not one-dimensional");
        return dims[0];
      }

      /// verify = false: the chunks' checksums are not checked (the caller checks its own).
      template <class T>
      void read(const std::string &name, std::uint64_t offset, T *data, std::uint64_t count, bool verify = true) const
      {
        if (offset + count > size(name))
          fail("'" + name + "' is shorter than its index says (corrupt?)");
        if (count == 0)
          return;
        const hid_t   set      = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
        const hid_t   space    = H5Dget_space(set);
        const hsize_t start[1] = {offset}, n[1] = {count};
        const hid_t   memory   = H5Screate_simple(1, n, nullptr);
        H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, n, nullptr);
        const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
        if (!verify)
          H5Pset_edc_check(transfer, H5Z_DISABLE_EDC);
        const herr_t status = H5Dread(set, native_type<T>(), memory, space, transfer, data);
        H5Pclose(transfer), H5Sclose(memory), H5Sclose(space), H5Dclose(set);
        if (status < 0)
          fail("cannot read '" + name + "': damaged (its checksum does not match) or truncated");
      }

      template <class T>
      std::vector<T> read_all(const std::string &name) const
      {
        std::vector<T> v(size(name));
        read(name, 0, v.data(), v.size());
        return v;
      }

      template <class T>
      T read_scalar(const std::string &name) const
      {
        const auto v = read_all<T>(name);
        if (v.size() != 1)
          fail("'" + name + "' is not a single value");
        return v[0];
      }

    private:
      std::string path_;
      hid_t       id_ = -1;
    };

    std::vector<char> join(const std::vector<std::string> &lines)
    {
      std::vector<char> text;
      for (const auto &l : lines)
        {
          text.insert(text.end(), l.begin(), l.end());
          text.push_back('\n');
        }
      return text;
    }

    std::vector<std::string> split(const std::vector<char> &text)
    {
      std::vector<std::string> lines;
      std::string              line;
      for (const char c : text)
        if (c == '\n')
          lines.push_back(line), line.clear();
        else
          line.push_back(c);
      return lines;
    }

    /// CRC-32 (IEEE 802.3) of a point's state bytes.
    std::uint32_t crc32(const std::vector<char> &bytes)
    {
      boost::crc_32_type crc;
      crc.process_bytes(bytes.data(), bytes.size());
      return crc.checksum();
    }

    std::vector<char> chars(const std::string &s) { return std::vector<char>(s.begin(), s.end()); }

    /// Sum of `count` over the ranks before this one, and over all ranks.
    std::pair<std::uint64_t, std::uint64_t> offset_and_total(MPI_Comm comm, std::uint64_t count)
    {
      std::uint64_t offset = 0, total = 0;
      MPI_Exscan(&count, &offset, 1, MPI_UINT64_T, MPI_SUM, comm);
      int rank = 0;
      MPI_Comm_rank(comm, &rank);
      if (rank == 0)
        offset = 0; // MPI_Exscan leaves rank 0's result undefined
      MPI_Allreduce(&count, &total, 1, MPI_UINT64_T, MPI_SUM, comm);
      return {offset, total};
    }

    void check_format_version(const ParallelFile &file)
    {
      const auto version = file.read_scalar<std::int32_t>("/format_version");
      if (version != checkpoint_format_version)
        file.fail("written in checkpoint format " + std::to_string(version) + ", this build reads format " +
                  std::to_string(checkpoint_format_version));
    }

    /// Where each material point's state lies in /material/state.
    class PointIndex
    {
    public:
      explicit PointIndex(const ParallelFile &file) : file_(file)
      {
        const auto cells = file.read_all<std::uint64_t>("/material/cell");
        const auto qs    = file.read_all<std::uint32_t>("/material/q");
        offsets_         = file.read_all<std::uint64_t>("/material/offset");
        sizes_           = file.read_all<std::uint64_t>("/material/size");
        if (file.has("/material/checksum")) // absent in files written before they were kept
          checksums_ = file.read_all<std::uint32_t>("/material/checksum");
        if (!checksums_.empty() && checksums_.size() != cells.size())
          file.fail("the material-point checksums do not match the index (corrupt?)");
        if (qs.size() != cells.size() || offsets_.size() != cells.size() || sizes_.size() != cells.size())
          file.fail("the material-point index is inconsistent (corrupt?)");
        for (std::size_t k = 0; k < cells.size(); ++k)
          of_[MaterialPointId{cells[k], qs[k]}] = k;
      }
      std::size_t size() const { return offsets_.size(); }
      bool        has(const MaterialPointId &id) const { return of_.count(id) > 0; }
      std::vector<char> state_of(const MaterialPointId &id) const
      {
        const std::size_t k = of_.at(id);
        std::vector<char> state(sizes_[k]);
        // each point's own checksum, so that the damaged point is the one named
        file_.read("/material/state", offsets_[k], state.data(), state.size(), checksums_.empty());
        if (!checksums_.empty() && crc32(state) != checksums_[k])
          throw std::runtime_error("its bytes in the file do not match their checksum (a damaged file)");
        return state;
      }

    private:
      const ParallelFile                    &file_;
      std::vector<std::uint64_t>             offsets_, sizes_;
      std::vector<std::uint32_t>             checksums_;
      std::map<MaterialPointId, std::size_t> of_;
    };
  } // namespace

  template <int dim>
  void write_checkpoint(MPI_Comm comm, const std::string &path, const CheckpointData &d,
                        const MaterialEvaluator<dim> &material)
  {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    const std::string temporary = path + ".partial";
    {
      ParallelFile file(comm, temporary, true);
      file.write_replicated(comm, "/format_version", std::vector<std::int32_t>{checkpoint_format_version});
      file.write_replicated(comm, "/dimension", std::vector<std::int32_t>{d.dimension});
      file.write_replicated(comm, "/n_ranks", std::vector<std::int32_t>{d.n_ranks});
      file.write_replicated(comm, "/step", std::vector<std::uint64_t>{d.step});
      file.write_replicated(comm, "/time", std::vector<double>{d.time});
      file.write_replicated(comm, "/step_size", std::vector<double>{d.step_size});
      file.write_replicated(comm, "/wall_time", std::vector<double>{d.wall_time});
      file.group("/text");
      file.write_replicated(comm, "/text/material", chars(d.material));
      file.write_replicated(comm, "/text/history_header", chars(d.history_header));
      file.write_replicated(comm, "/text/history_rows", join(d.history_rows));
      file.write_replicated(comm, "/text/newton_rows", join(d.newton_rows));
      std::vector<std::string> pvd;
      for (const auto &[time, name] : d.pvd_records)
        {
          char t[32];
          std::snprintf(t, sizeof t, "%.17g", time);
          pvd.push_back(std::string(t) + '\t' + name);
        }
      file.write_replicated(comm, "/text/pvd_records", join(pvd));
      file.write_replicated(comm, "/text/output_folder", chars(d.output_folder));

      file.group("/cells");
      const std::uint64_t n_cells = d.cell_keys.size();
      const auto [cell_offset, n_total_cells] = offset_and_total(comm, n_cells);
      file.write_replicated(comm, "/cells/values_per_cell", std::vector<std::uint32_t>{d.values_per_cell});
      file.write_replicated(comm, "/cells/coordinates_per_cell", std::vector<std::uint32_t>{d.coordinates_per_cell});
      file.write("/cells/key", n_total_cells, cell_offset, d.cell_keys.data(), n_cells);
      file.write("/cells/values", n_total_cells * d.values_per_cell, cell_offset * d.values_per_cell, d.cell_values.data(),
                 n_cells * d.values_per_cell);
      file.write("/cells/coordinates", n_total_cells * d.coordinates_per_cell, cell_offset * d.coordinates_per_cell,
                 d.cell_coordinates.data(), n_cells * d.coordinates_per_cell);

      // Material points: an index (id, offset, size) and the concatenated committed states.
      file.group("/material");
      const auto                 held = material.held_points();
      std::vector<std::uint64_t> cells, offsets, sizes;
      std::vector<std::uint32_t> qs, checksums;
      std::vector<char>          bytes;
      for (const auto &id : held)
        {
          const auto state = material.save_point(id);
          cells.push_back(id.cell);
          qs.push_back(id.q);
          offsets.push_back(bytes.size());
          sizes.push_back(state.size());
          checksums.push_back(crc32(state));
          bytes.insert(bytes.end(), state.begin(), state.end());
        }
      const auto [byte_offset, n_bytes]   = offset_and_total(comm, bytes.size());
      const auto [point_offset, n_points] = offset_and_total(comm, held.size());
      for (auto &o : offsets)
        o += byte_offset;
      file.write("/material/cell", n_points, point_offset, cells.data(), cells.size());
      file.write("/material/q", n_points, point_offset, qs.data(), qs.size());
      file.write("/material/offset", n_points, point_offset, offsets.data(), offsets.size());
      file.write("/material/size", n_points, point_offset, sizes.data(), sizes.size());
      file.write("/material/checksum", n_points, point_offset, checksums.data(), checksums.size());
      file.write("/material/state", n_bytes, byte_offset, bytes.data(), bytes.size());
      file.close();
    }
    MPI_Barrier(comm);
    int ok = 1;
    if (rank == 0)
      try
        {
          base::rename_durably(temporary, path);
        }
      catch (const std::exception &)
        {
          ok = 0;
        }
    MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
    if (!ok)
      throw InputError("checkpoint " + path + ": cannot rename " + temporary + " to it");
  }


  template <int dim>
  CheckpointData read_checkpoint(MPI_Comm comm, const std::string &path, MaterialEvaluator<dim> &material)
  {
    int readable = static_cast<bool>(std::ifstream(path)), all_readable = 0;
    MPI_Allreduce(&readable, &all_readable, 1, MPI_INT, MPI_MIN, comm);
    if (!all_readable)
      throw InputError("--restart: cannot open the checkpoint file '" + path + "'");
    ParallelFile file(comm, path, false);
    check_format_version(file);
    CheckpointData d;
    d.dimension = file.read_scalar<std::int32_t>("/dimension");
    if (d.dimension != dim)
      file.fail("a " + std::to_string(d.dimension) + "D run, the prm asks for " + std::to_string(dim) + "D");
    d.n_ranks   = file.read_scalar<std::int32_t>("/n_ranks");
    d.step      = static_cast<unsigned int>(file.read_scalar<std::uint64_t>("/step"));
    d.time      = file.read_scalar<double>("/time");
    d.step_size = file.read_scalar<double>("/step_size");
    d.wall_time = file.read_scalar<double>("/wall_time");
    const auto material_name = file.read_all<char>("/text/material");
    d.material               = std::string(material_name.begin(), material_name.end());
    if (d.material != checkpoint_material_name<dim>(material))
      file.fail("written with the material '" + d.material + "', the prm has '" + checkpoint_material_name<dim>(material) +
                "'");
    const auto header = file.read_all<char>("/text/history_header");
    d.history_header  = std::string(header.begin(), header.end());
    d.history_rows    = split(file.read_all<char>("/text/history_rows"));
    d.newton_rows     = split(file.read_all<char>("/text/newton_rows"));
    if (file.has("/text/output_folder")) // absent in the first files of format 1
      {
        const auto folder = file.read_all<char>("/text/output_folder");
        d.output_folder   = std::string(folder.begin(), folder.end());
      }
    for (const auto &line : split(file.read_all<char>("/text/pvd_records")))
      {
        const auto tab = line.find('\t');
        char      *end = nullptr;
        const double time = tab == std::string::npos ? 0.0 : std::strtod(line.c_str(), &end);
        if (tab == std::string::npos || end != line.c_str() + tab)
          file.fail("a malformed output record '" + line + "' (corrupt?)");
        d.pvd_records.emplace_back(time, line.substr(tab + 1));
      }

    d.values_per_cell      = file.read_scalar<std::uint32_t>("/cells/values_per_cell");
    d.coordinates_per_cell = file.read_scalar<std::uint32_t>("/cells/coordinates_per_cell");
    d.cell_keys            = file.read_all<std::uint64_t>("/cells/key");
    d.cell_values          = file.read_all<double>("/cells/values");
    d.cell_coordinates     = file.read_all<double>("/cells/coordinates");
    if (d.cell_values.size() != d.cell_keys.size() * d.values_per_cell ||
        d.cell_coordinates.size() != d.cell_keys.size() * d.coordinates_per_cell)
      file.fail("the cell data do not match the number of cells (corrupt?)");

    const PointIndex index(file);
    const auto          held     = material.held_points();
    const std::uint64_t n_held   = held.size();
    std::uint64_t       all_held = 0;
    MPI_Allreduce(&n_held, &all_held, 1, MPI_UINT64_T, MPI_SUM, comm);
    if (all_held != index.size())
      file.fail("it holds the states of " + std::to_string(index.size()) + " material points, this run has " +
                std::to_string(all_held) + " (another mesh, quadrature or material?)");
    std::string failure; // of this rank's first point that could not be loaded
    for (const auto &id : held)
      {
        if (!index.has(id))
          {
            failure = "no state for a material point of this mesh (cell key " + std::to_string(id.cell) + ", q " +
                      std::to_string(id.q) + ") (another mesh or quadrature?)";
            break;
          }
        try
          {
            material.load_point(id, index.state_of(id));
          }
        catch (const std::exception &e)
          {
            failure = "the state of material point (" + point_name(id) + ") cannot be loaded: " + e.what();
            break;
          }
      }
    // Collective verdict, so that no rank waits for another that gave up; every rank throws the same.
    failure = detail::first_message(comm, failure);
    if (!failure.empty())
      file.fail(failure);
    d.parameter_differences = detail::first_message(comm, material.loaded_parameter_differences());
    return d;
  }

  template void           write_checkpoint<2>(MPI_Comm, const std::string &, const CheckpointData &,
                                    const MaterialEvaluator<2> &);
  template void           write_checkpoint<3>(MPI_Comm, const std::string &, const CheckpointData &,
                                    const MaterialEvaluator<3> &);
  template CheckpointData read_checkpoint<2>(MPI_Comm, const std::string &, MaterialEvaluator<2> &);
  template CheckpointData read_checkpoint<3>(MPI_Comm, const std::string &, MaterialEvaluator<3> &);

  PointState read_point_state(const std::string &path, const MaterialPointId &id)
  {
    if (!std::ifstream(path))
      throw InputError("cannot open the checkpoint file '" + path + "'");
    ParallelFile file(MPI_COMM_NULL, path, false);
    check_format_version(file);
    PointState p;
    p.dimension            = file.read_scalar<std::int32_t>("/dimension");
    p.step                 = static_cast<unsigned int>(file.read_scalar<std::uint64_t>("/step"));
    p.time                 = file.read_scalar<double>("/time");
    const auto material    = file.read_all<char>("/text/material");
    p.material             = std::string(material.begin(), material.end());
    const PointIndex index(file);
    if (!index.has(id))
      file.fail("no material point (" + point_name(id) + ") among its " + std::to_string(index.size()) + " (cell: the key fe2dem prints in its messages)");
    p.bytes = index.state_of(id);
    return p;
  }
} // namespace fe2dem::coupling
