// Test tool: damages one material point's state in a checkpoint, in place (tests/apps/fe2dem_rank_errors.sh).
// usage: fe2dem-test-damage-checkpoint FILE POINT MODE
//   POINT: index in the file's point order (rank order of the run that wrote it; -1 the last point)
//   MODE:  id     the record's cell key is changed through HDF5, checksums kept (the state "belongs to
//                 another point")
//          bytes  64 bytes of the point's state (512 bytes in) set to 0xff in the file itself, as a
//                 damaged disk would: the chunk's checksum no longer matches
#include <boost/crc.hpp>
#include <hdf5.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace
{
  std::vector<std::uint64_t> read_u64(hid_t file, const char *name)
  {
    const hid_t   set   = H5Dopen2(file, name, H5P_DEFAULT);
    const hid_t   space = H5Dget_space(set);
    hsize_t       n     = 0;
    H5Sget_simple_extent_dims(space, &n, nullptr);
    std::vector<std::uint64_t> v(n);
    H5Dread(set, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(space), H5Dclose(set);
    return v;
  }

  /// Overwrites n bytes of /material/state at `at`.
  void write_state(hid_t file, std::uint64_t at, const unsigned char *bytes, hsize_t n)
  {
    const hid_t   set      = H5Dopen2(file, "/material/state", H5P_DEFAULT);
    const hid_t   space    = H5Dget_space(set);
    const hsize_t start[1] = {at}, count[1] = {n};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t memory = H5Screate_simple(1, count, nullptr);
    const hid_t type   = H5Dget_type(set); // the bytes as stored, no conversion
    if (H5Dwrite(set, type, memory, space, H5P_DEFAULT, bytes) < 0)
      std::fprintf(stderr, "damage_checkpoint: the write failed\n"), std::exit(1);
    H5Tclose(type), H5Sclose(memory), H5Sclose(space), H5Dclose(set);
  }
} // namespace

int main(int argc, char **argv)
{
  if (argc != 4)
    return std::fprintf(stderr, "usage: %s FILE POINT id|bytes\n", argv[0]), 2;
  const hid_t file = H5Fopen(argv[1], H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0)
    return std::fprintf(stderr, "damage_checkpoint: cannot open %s\n", argv[1]), 1;
  const auto offsets = read_u64(file, "/material/offset");
  const long k       = std::atol(argv[2]) < 0 ? static_cast<long>(offsets.size()) - 1 : std::atol(argv[2]);
  if (k < 0 || k >= static_cast<long>(offsets.size()))
    return std::fprintf(stderr, "damage_checkpoint: no point %s\n", argv[2]), 1;
  const std::string mode = argv[3];
  if (mode == "id")
    {
      // the header starts with the cell key; the point's checksum made again, as an editor would
      const std::uint64_t other = read_u64(file, "/material/cell")[k] + 12345;
      write_state(file, offsets[k], reinterpret_cast<const unsigned char *>(&other), sizeof other);
      const hid_t   set      = H5Dopen2(file, "/material/state", H5P_DEFAULT);
      const hid_t   space    = H5Dget_space(set);
      const hsize_t start[1] = {offsets[k]}, count[1] = {read_u64(file, "/material/size")[k]};
      std::vector<unsigned char> state(count[0]);
      H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
      const hid_t memory = H5Screate_simple(1, count, nullptr), type = H5Dget_type(set);
      H5Dread(set, type, memory, space, H5P_DEFAULT, state.data());
      H5Tclose(type), H5Sclose(memory), H5Sclose(space), H5Dclose(set);
      boost::crc_32_type crc;
      crc.process_bytes(state.data(), state.size());
      const hid_t   sums       = H5Dopen2(file, "/material/checksum", H5P_DEFAULT);
      const hid_t   sums_space = H5Dget_space(sums);
      const hsize_t at[1] = {static_cast<hsize_t>(k)}, one[1] = {1};
      H5Sselect_hyperslab(sums_space, H5S_SELECT_SET, at, nullptr, one, nullptr);
      const hid_t        one_space = H5Screate_simple(1, one, nullptr);
      const std::uint32_t sum      = crc.checksum();
      H5Dwrite(sums, H5T_NATIVE_UINT32, one_space, sums_space, H5P_DEFAULT, &sum);
      H5Sclose(one_space), H5Sclose(sums_space), H5Dclose(sums);
    }
  else if (mode == "bytes")
    {
      // the file address of the chunk that holds the byte, then the bytes written past HDF5
      const hid_t   set     = H5Dopen2(file, "/material/state", H5P_DEFAULT);
      const hid_t   create  = H5Dget_create_plist(set);
      hsize_t       chunk   = 0;
      const hsize_t at      = offsets[k] + 512;
      H5Pget_chunk(create, 1, &chunk);
      const hsize_t chunk_start[1] = {at / chunk * chunk};
      unsigned      mask           = 0;
      haddr_t       address        = 0;
      hsize_t       stored         = 0;
      if (chunk == 0 || H5Dget_chunk_info_by_coord(set, chunk_start, &mask, &address, &stored) < 0)
        return std::fprintf(stderr, "damage_checkpoint: /material/state is not chunked\n"), 1;
      H5Pclose(create), H5Dclose(set), H5Fclose(file);
      std::FILE *raw = std::fopen(argv[1], "r+b");
      if (!raw || std::fseek(raw, static_cast<long>(address + (at - chunk_start[0])), SEEK_SET) != 0)
        return std::fprintf(stderr, "damage_checkpoint: cannot write %s\n", argv[1]), 1;
      const std::vector<unsigned char> ff(64, 0xff);
      std::fwrite(ff.data(), 1, ff.size(), raw);
      std::fclose(raw);
      std::printf("damaged point %ld (%s) of %s\n", k, argv[3], argv[1]);
      return 0;
    }
  else
    return std::fprintf(stderr, "damage_checkpoint: unknown mode %s\n", argv[3]), 2;
  H5Fclose(file);
  std::printf("damaged point %ld (%s) of %s\n", k, argv[3], argv[1]);
  return 0;
}
