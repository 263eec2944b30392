#pragma once
// Atomic file output: every file taskgeo writes goes to "<path>.tmp.<pid>"
// first and is renamed over <path> only once complete and flushed, so an
// interrupted run never leaves a half-written output behind.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace taskgeo {

// Writes bytes to path atomically (temporary file + fsync + rename).
// Temporary files of this name that a killed writer left are removed first.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Writes a set of files so that the last one appears only once all are
// complete: every file goes to its temporary name first (written and
// flushed), then the last file's old copy is removed, the others are renamed
// into place and the last one follows. Whatever interrupts it, an existing
// last file belongs to the set beside it. On failure the temporary files are
// removed and Error names the file; temporary files of these names that a
// killed writer left are removed first.
void WriteFileSetAtomically(const std::vector<std::pair<std::string, std::string>>& files);

// A file's bytes in consecutive pieces: the producer calls `write` once per
// piece, so that a file larger than memory allows need not be held whole.
using FileProducer = std::function<void(const std::function<void(std::string_view)>& write)>;
struct StreamedFile {
  std::string path;
  FileProducer produce;
};
// As above, the files' producers called in order (a later one may use what
// an earlier one computed, such as its checksum).
void WriteFileSetAtomically(const std::vector<StreamedFile>& files);

// Throws Error naming `what` and the path unless path can be written: its
// directory exists and is writable, and path is absent or a regular file.
// For checking an output before a long computation rather than after it.
void RequireWritable(const std::string& path, const std::string& what);

// A file a command reads or writes, with the flag that named it.
struct NamedPath {
  std::string flag;  // "--out", "--field (companion)"
  std::string path;
};
// Throws Error "<output flag> '<o>' is the input <input flag> '<i>': it
// would be overwritten" when an output names an input: the same path, or the
// same file under another name (a relative path, a link). Empty paths are
// skipped. For checking before anything is computed.
void RequireOutputsAreNotInputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

// The size in bytes of a regular file, from its metadata (nothing is read);
// throws Error naming the path when it does not exist, is a directory or is
// not a regular file (a device such as /dev/zero, or a pipe, has no size and
// may never end).
int64_t RegularFileSize(const std::string& path);

// Reads a whole regular file (refused as RegularFileSize says); throws Error
// naming the path if it cannot be read.
std::string ReadFile(const std::string& path);

bool FileExists(const std::string& path);

// Creates a directory and its parents if missing.
void MakeDirectories(const std::string& path);

}  // namespace taskgeo
