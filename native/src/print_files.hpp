// Internal: writing whole files with every error checked (a full disk shows up in fwrite or
// fclose, not in fopen), shared by the print writers.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "strata/status.hpp"

namespace strata::detail {

inline Status write_error(const std::string& path, int error) {
  std::string why = std::strerror(error);
  if (error == ENOSPC) why += " (the disk is full)";
  if (error == EACCES || error == EROFS || error == EPERM) why += " (the folder is not writable)";
  return Status::io("cannot write '" + path + "': " + why);
}

inline Status write_whole_file(const std::string& path, const void* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return write_error(path, errno);
  const std::size_t written = size ? std::fwrite(data, 1, size, f) : 0;
  int error = written == size ? 0 : errno;
  if (std::fflush(f) != 0 && !error) error = errno;
  if (std::fclose(f) != 0 && !error) error = errno;
  if (written != size && !error) error = EIO;
  return error ? write_error(path, error) : Status{};
}

}  // namespace strata::detail
