#include <fe2dem/base/errors.h>
#include <fe2dem/base/files.h>

#include <cstdio>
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
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw InputError("cannot rename '" + temporary + "' to '" + path + "'");
  }

  void create_directories(const std::string &path)
  {
    std::error_code error;
    std::filesystem::create_directories(path, error);
    if (error)
      throw InputError("cannot create the output folder '" + path + "': " + error.message());
  }
} // namespace fe2dem::base
