// Writing result files so that a reader (or a resumed sweep) never sees half
// of one: the text goes to "<file>.tmp.<pid>.<n>" and is renamed over the
// target (atomic on POSIX file systems).
#pragma once

#include <string>

namespace berm_sim {

/// Writes `text` to `file` atomically. Throws AssetError(file) when the
/// temporary file cannot be written or renamed (it is then removed).
void writeFileAtomically(const std::string& file, const std::string& text);

/// Creates `dir` and its missing parents (like mkdir -p). Throws
/// AssetError(dir) if it does not exist as a folder afterwards.
void makeDirectories(const std::string& dir);

/// The whole of a short text file (a message, an id list) without its
/// trailing whitespace. Throws AssetError(file) when it cannot be read.
std::string readTextFile(const std::string& file);

/// True if `file` exists as a regular file.
bool fileExists(const std::string& file);

}  // namespace berm_sim
