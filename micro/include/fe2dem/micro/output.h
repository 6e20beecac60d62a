// Output helpers: files are written under a temporary name and renamed, so a crash loses nothing
// (DESIGN.md, conventions).
#pragma once

#include <fe2dem/base/files.h>

namespace fe2dem::micro
{
  using base::create_directories;
  using base::write_file_atomically;
} // namespace fe2dem::micro
