// A DemSystem state as bytes (the members of visit_state, the same list the HDF5 state file uses),
// for moving an RVE between ranks: load(save(s)) continues bitwise like s.
#pragma once

#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace fe2dem::micro
{
  namespace detail
  {
    struct ByteWriter
    {
      std::vector<char> &out;
      void raw(const void *p, std::size_t n)
      {
        const char *c = static_cast<const char *>(p);
        out.insert(out.end(), c, c + n);
      }
      // Members are numbers, fixed-size Eigen matrices or plain structs of them: copied as bytes,
      // as the HDF5 state file stores plain structs.
      template <class T>
      void operator()(const char *, const std::vector<T> &v)
      {
        const std::size_t n = v.size();
        raw(&n, sizeof n);
        raw(v.data(), n * sizeof(T));
      }
      template <class T>
      void operator()(const char *, const T &t)
      {
        raw(&t, sizeof t);
      }
    };

    struct ByteReader
    {
      const std::vector<char> &in;
      std::size_t              at = 0;
      void raw(void *p, std::size_t n)
      {
        if (at + n > in.size())
          throw std::runtime_error("a DEM state in bytes ends early (corrupt or from another build)");
        std::memcpy(p, in.data() + at, n);
        at += n;
      }
      template <class T>
      void operator()(const char *, std::vector<T> &v)
      {
        std::size_t n;
        raw(&n, sizeof n);
        if (n > (in.size() - at) / sizeof(T)) // before the allocation: a damaged length is not a size
          throw std::runtime_error("a DEM state in bytes announces more entries than it holds (corrupt?)");
        v.resize(n);
        raw(v.data(), n * sizeof(T));
      }
      template <class T>
      void operator()(const char *, T &t)
      {
        raw(&t, sizeof t);
      }
    };
  } // namespace detail

  template <class System>
  std::vector<char> save_state_bytes(const System &system)
  {
    std::vector<char> bytes;
    System            copy = system; // visit_state is one routine for save and load
    detail::ByteWriter writer{bytes};
    copy.visit_state(writer);
    return bytes;
  }

  /// `system` must have the same law and dimension (it is overwritten member by member).
  template <class System>
  void load_state_bytes(System &system, const std::vector<char> &bytes)
  {
    detail::ByteReader reader{bytes};
    system.visit_state(reader);
    if (reader.at != bytes.size())
      throw std::runtime_error("a DEM state in bytes has trailing data (from another build?)");
    system.check_state();
  }
} // namespace fe2dem::micro
