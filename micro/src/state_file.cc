#include <fe2dem/micro/state_file.h>
#include <fe2dem/base/files.h>

#include <hdf5.h>

#include <cstdio>
#include <cstring>
#include <type_traits>
#include <vector>

namespace fe2dem::micro
{
  namespace
  {
    [[noreturn]] void fail(const std::string &path, const std::string &why)
    {
      throw InputError("state file " + path + ": " + why);
    }

    template <class T>
    hid_t native_type()
    {
      if constexpr (std::is_same_v<T, double>)
        return H5T_NATIVE_DOUBLE;
      else if constexpr (std::is_same_v<T, uint32_t>)
        return H5T_NATIVE_UINT32;
      else if constexpr (std::is_same_v<T, uint8_t>)
        return H5T_NATIVE_UINT8;
      else
        return H5T_NATIVE_UINT8; // opaque bytes of a plain struct
    }

    /// One HDF5 file; datasets are named by their path, groups created on the way.
    class File
    {
    public:
      File(const std::string &path, bool write) : path_(path)
      {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // errors become messages, not stderr dumps
        id_ = write ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)
                    : H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
        if (id_ < 0)
          fail(path, write ? "cannot create the file" : "cannot open the file (missing or not HDF5)");
      }
      ~File() { H5Fclose(id_); }
      File(const File &) = delete;
      File &operator=(const File &) = delete;

      template <class T>
      void write(const std::string &name, const T *data, hsize_t count, hsize_t width)
      {
        make_groups(name);
        const hsize_t dims[2] = {count, width};
        const hid_t   space   = H5Screate_simple(width > 1 ? 2 : 1, dims, nullptr);
        const hid_t   set = H5Dcreate2(id_, name.c_str(), native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        const herr_t  status = count * width == 0 ? 0 : H5Dwrite(set, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
        H5Dclose(set), H5Sclose(space);
        if (set < 0 || status < 0)
          fail(path_, "cannot write '" + name + "'");
      }

      /// Number of elements of the dataset (product of its dimensions).
      hsize_t size(const std::string &name)
      {
        const hid_t set = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
        if (set < 0)
          fail(path_, "no dataset '" + name + "' (truncated or not an fe2dem state)");
        const hid_t space = H5Dget_space(set);
        hsize_t     dims[2] = {0, 1};
        const int   rank    = H5Sget_simple_extent_dims(space, dims, nullptr);
        H5Sclose(space), H5Dclose(set);
        return rank == 2 ? dims[0] * dims[1] : dims[0];
      }

      template <class T>
      void read(const std::string &name, T *data, hsize_t expected)
      {
        if (size(name) != expected)
          fail(path_, "'" + name + "' has " + std::to_string(size(name)) + " values, " + std::to_string(expected) +
                        " expected");
        const hid_t  set    = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
        const herr_t status = expected == 0 ? 0 : H5Dread(set, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
        H5Dclose(set);
        if (status < 0)
          fail(path_, "cannot read '" + name + "'");
      }

    private:
      void make_groups(const std::string &name)
      {
        for (std::size_t slash = name.find('/'); slash != std::string::npos; slash = name.find('/', slash + 1))
          {
            const std::string group = name.substr(0, slash);
            if (H5Lexists(id_, group.c_str(), H5P_DEFAULT) <= 0)
              H5Gclose(H5Gcreate2(id_, group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
          }
      }
      std::string path_;
      hid_t       id_;
    };

    /// Element type and width of a member: numbers are stored as numbers, plain structs as bytes.
    template <class T, class = void>
    struct Layout
    {
      using element                  = uint8_t;
      static constexpr hsize_t width = sizeof(T);
      static const element    *data(const T &t) { return reinterpret_cast<const element *>(&t); }
      static element          *data(T &t) { return reinterpret_cast<element *>(&t); }
    };
    template <class T>
    struct Layout<T, std::enable_if_t<std::is_same_v<T, double> || std::is_same_v<T, uint32_t> ||
                                      std::is_same_v<T, uint8_t>>>
    {
      using element                  = T;
      static constexpr hsize_t width = 1;
      static const T          *data(const T &t) { return &t; }
      static T                *data(T &t) { return &t; }
    };
    template <int rows, int cols>
    struct Layout<Eigen::Matrix<double, rows, cols>>
    {
      using element                  = double;
      static constexpr hsize_t width = rows * cols;
      static const double     *data(const Eigen::Matrix<double, rows, cols> &t) { return t.data(); }
      static double           *data(Eigen::Matrix<double, rows, cols> &t) { return t.data(); }
    };

    struct Writer
    {
      File &file;
      template <class T>
      void operator()(const std::string &name, const std::vector<T> &v)
      {
        static_assert(std::is_trivially_destructible_v<T>);
        using L = Layout<T>;
        std::vector<typename L::element> flat(v.size() * L::width);
        for (std::size_t k = 0; k < v.size(); ++k)
          std::memcpy(&flat[k * L::width], L::data(v[k]), L::width * sizeof(typename L::element));
        file.write(name, flat.data(), v.size(), L::width);
      }
      template <class T>
      void operator()(const std::string &name, const T &t)
      {
        using L = Layout<T>;
        file.write(name, L::data(t), 1, L::width);
      }
    };

    struct Reader
    {
      File &file;
      template <class T>
      void operator()(const std::string &name, std::vector<T> &v)
      {
        using L = Layout<T>;
        const hsize_t n = file.size(name) / L::width;
        std::vector<typename L::element> flat(n * L::width);
        file.read(name, flat.data(), n * L::width);
        v.resize(n);
        for (std::size_t k = 0; k < n; ++k)
          std::memcpy(L::data(v[k]), &flat[k * L::width], L::width * sizeof(typename L::element));
      }
      template <class T>
      void operator()(const std::string &name, T &t)
      {
        using L = Layout<T>;
        file.read(name, L::data(t), L::width);
      }
    };

    template <int dim, class Law>
    std::vector<double> signature()
    {
      // format version, dimension, law (by name length and characters), sizes of the plain structs
      std::vector<double> s = {static_cast<double>(state_format_version), static_cast<double>(dim)};
      for (const char *c = Law::name; *c; ++c)
        s.push_back(static_cast<double>(*c));
      s.push_back(static_cast<double>(sizeof(typename Law::Parameters)));
      s.push_back(static_cast<double>(sizeof(typename DemSystem<dim, Law>::StoredHistory)));
      return s;
    }
  } // namespace

  template <int dim, class Law>
  void save_state(const std::string &path, const DemSystem<dim, Law> &system)
  {
    const std::string temporary = path + ".tmp";
    {
      File                file(temporary, true);
      Writer              writer{file};
      DemSystem<dim, Law> copy = system; // visit_state is one routine for save and load
      writer("format", signature<dim, Law>());
      copy.visit_state(writer);
    }
    try
      {
        base::rename_durably(temporary, path);
      }
    catch (const std::exception &e)
      {
        fail(path, e.what());
      }
  }

  template <int dim, class Law>
  void load_state(const std::string &path, DemSystem<dim, Law> &system)
  {
    File                file(path, false);
    Reader              reader{file};
    std::vector<double> format;
    reader("format", format);
    const std::vector<double> expected = signature<dim, Law>();
    if (format.empty() || format[0] != state_format_version)
      fail(path, "format version " + (format.empty() ? std::string("?") : std::to_string(int(format[0]))) +
                   " is not the supported version " + std::to_string(state_format_version));
    if (format != expected)
      fail(path, "the state is not a " + std::to_string(dim) + "D '" + std::string(Law::name) + "' system");
    DemSystem<dim, Law> loaded = system;
    loaded.visit_state(reader);
    try
      {
        loaded.check_state();
      }
    catch (const std::exception &e)
      {
        fail(path, e.what());
      }
    system = std::move(loaded); // all or nothing
  }

#define FE2DEM_INSTANTIATE(dim, Law)                                                                               \
  template void save_state<dim, Law>(const std::string &, const DemSystem<dim, Law> &);                             \
  template void load_state<dim, Law>(const std::string &, DemSystem<dim, Law> &);
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
