// Files written whole (write_file.hpp).
#include "io/write_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace flagella {

bool WriteFileWhole(const std::string &path, const std::string &content) {
  const std::string tmp = path + ".tmp";
  FILE *f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  int err = 0;
  errno = 0;
  if (std::fwrite(content.data(), 1, content.size(), f) != content.size() || std::fflush(f) != 0)
    err = errno ? errno : EIO;
  if (std::fclose(f) != 0 && !err) err = errno;
  if (!err && std::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (!err) return true;
  std::remove(tmp.c_str());
  errno = err;
  return false;
}

std::string WriteFailure(const std::string &path, int err) {
  if (err == ENOSPC) return "no space left writing " + path;
  return "cannot write " + path + " (" + std::strerror(err) + ")";
}

} // namespace flagella
