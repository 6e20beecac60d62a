// Files are written under a temporary name and renamed, so a crash loses nothing (DESIGN.md, conventions).
#pragma once

#include <string>

namespace fe2dem::base
{
  /// Writes content to path atomically (path.tmp, then rename); throws InputError naming the path.
  void write_file_atomically(const std::string &path, const std::string &content);
  /// Renames a written file into place durably (fsync of the file before, of its folder after); throws
  /// InputError naming the path.
  void rename_durably(const std::string &temporary, const std::string &path);
  /// Creates the directory and its parents; throws InputError naming the path.
  void create_directories(const std::string &path);
} // namespace fe2dem::base
