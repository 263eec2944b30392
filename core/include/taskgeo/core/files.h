#pragma once
// Atomic file output: every file taskgeo writes goes to "<path>.tmp.<pid>"
// first and is renamed over <path> only once complete and flushed, so an
// interrupted run never leaves a half-written output behind.
#include <string>

namespace taskgeo {

// Writes bytes to path atomically (temporary file + fsync + rename).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Reads a whole file; throws Error naming the path if it cannot be read.
std::string ReadFile(const std::string& path);

bool FileExists(const std::string& path);

// Creates a directory and its parents if missing.
void MakeDirectories(const std::string& path);

}  // namespace taskgeo
