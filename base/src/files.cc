#include <fe2dem/base/errors.h>
#include <fe2dem/base/files.h>

#include <cstdio>
#include <fcntl.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace fe2dem::base
{
  void write_file_atomically(const std::string &path, const std::string &content)
  {
    const std::string temporary = path + ".tmp";
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out)
        throw InputError("cannot write the output file '" + temporary + "'");
      out << content;
      out.flush();
      if (!out)
        throw InputError("write to '" + temporary + "' failed (disk full?)");
    }
    rename_durably(temporary, path);
  }

  void rename_durably(const std::string &temporary, const std::string &path)
  {
    // fsync the file, rename, fsync its folder: after a power cut the name holds the whole file or
    // the one before (rename(2) alone may reach the disk before the data; ext4 and XFS both allow it)
    const auto sync = [](const std::string &name, int flags) {
      const int fd = ::open(name.c_str(), flags);
      if (fd < 0)
        return false;
      const bool ok = ::fsync(fd) == 0;
      return ::close(fd) == 0 && ok;
    };
    if (!sync(temporary, O_RDONLY))
      throw InputError("cannot flush '" + temporary + "' to the disk");
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw InputError("cannot rename '" + temporary + "' to '" + path + "'");
    const std::string folder = std::filesystem::path(path).parent_path().string();
    sync(folder.empty() ? "." : folder, O_RDONLY | O_DIRECTORY); // some file systems refuse: not an error
  }

  void create_directories(const std::string &path)
  {
    std::error_code error;
    std::filesystem::create_directories(path, error);
    if (error)
      throw InputError("cannot create the output folder '" + path + "': " + error.message());
  }
} // namespace fe2dem::base
