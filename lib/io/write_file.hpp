// Files written whole: into <path>.tmp, every write checked up to the close, then renamed, so
// that a full disk or a crash never leaves a truncated file under its final name.
#pragma once

#include <string>

namespace flagella {

// Writes `content` to `path` through <path>.tmp. Returns false, with errno saying why and no
// file left, when a write, the close or the rename fails.
bool WriteFileWhole(const std::string &path, const std::string &content);

// The message of a failed write of `path` with errno `err`: "no space left writing PATH", or
// "cannot write PATH (strerror)".
std::string WriteFailure(const std::string &path, int err);

} // namespace flagella
