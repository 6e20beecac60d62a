// Files are written under a temporary name and renamed, so a crash loses nothing (DESIGN.md, conventions).
#pragma once

#include <string>

namespace fe2dem::base
{
  /// Writes content to path atomically (path.tmp, then rename); throws InputError naming the path.
  void write_file_atomically(const std::string &path, const std::string &content);
  /// Creates the directory and its parents; throws InputError naming the path.
  void create_directories(const std::string &path);
} // namespace fe2dem::base
