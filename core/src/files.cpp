#include "taskgeo/core/files.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "taskgeo/core/error.h"

namespace taskgeo {

namespace {

std::string TemporaryName(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

// Writes and flushes the pieces `produce` hands over to tmp; on failure
// removes it and throws.
void WriteFlushed(const std::string& tmp, const std::string& path, const FileProducer& produce) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  auto write = [&](std::string_view bytes) {
    size_t written = 0;
    while (written < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw Error("cannot write '" + path + "': " + std::strerror(errno));
      }
      written += static_cast<size_t>(n);
    }
  };
  try {
    produce(write);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw Error("cannot flush '" + path + "': " + std::strerror(errno));
  }
}

FileProducer Whole(const std::string& bytes) {
  return [&bytes](const std::function<void(std::string_view)>& write) { write(bytes); };
}

void RenameInto(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error("cannot rename onto '" + path + "': " + why);
  }
}

// Removes "<path>.tmp.<pid>" files that a killed writer (its pid no longer
// running) left behind.
void RemoveStaleTemporaries(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string prefix = p.filename().string() + ".tmp.";
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) ::unlink(it->path().c_str());
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  RemoveStaleTemporaries(path);
  const std::string tmp = TemporaryName(path);
  WriteFlushed(tmp, path, Whole(bytes));
  RenameInto(tmp, path);
}

void WriteFileSetAtomically(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<StreamedFile> streamed;
  for (const auto& [path, bytes] : files) streamed.push_back({path, Whole(bytes)});
  WriteFileSetAtomically(streamed);
}

void WriteFileSetAtomically(const std::vector<StreamedFile>& files) {
  if (files.empty()) return;
  for (const auto& file : files) RemoveStaleTemporaries(file.path);
  std::vector<std::string> written;
  try {
    for (const auto& [path, produce] : files) {
      WriteFlushed(TemporaryName(path), path, produce);
      written.push_back(TemporaryName(path));
    }
    const std::string& last = files.back().path;
    if (::unlink(last.c_str()) != 0 && errno != ENOENT)
      throw Error("cannot replace '" + last + "': " + std::strerror(errno));
    for (size_t i = 0; i < files.size(); ++i) {
      RenameInto(written[i], files[i].path);
      written[i].clear();
    }
  } catch (...) {
    for (const std::string& tmp : written)
      if (!tmp.empty()) ::unlink(tmp.c_str());
    throw;
  }
}

void RequireWritable(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(path);
  const fs::file_status status = fs::status(p, ec);
  if (fs::exists(status))
    Require(fs::is_regular_file(status), what + " '" + path + "' exists and is not a regular file");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  Require(fs::is_directory(dir, ec), what + " '" + path + "': directory '" + dir.string() + "' does not exist");
  Require(::access(dir.c_str(), W_OK) == 0, what + " '" + path + "': directory '" + dir.string() + "' is not writable");
}

namespace {

bool SameFile(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec)) return true;
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return a == b;
  const fs::path cb = fs::weakly_canonical(b, ec);
  return ec ? a == b : ca == cb;
}

}  // namespace

void RequireOutputsAreNotInputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const NamedPath& out : outputs)
    for (const NamedPath& in : inputs)
      if (!out.path.empty() && !in.path.empty() && SameFile(out.path, in.path))
        throw Error(out.flag + " '" + out.path + "' is the input " + in.flag + " '" + in.path +
                    "': it would be overwritten; write elsewhere");
}

int64_t RegularFileSize(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error("cannot read '" + path + "': no such file");
  if (fs::is_directory(status)) throw Error("cannot read '" + path + "': it is a directory, not a file");
  if (!fs::is_regular_file(status))
    throw Error("cannot read '" + path + "': not a regular file (a device or a pipe, which may never end)");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error("cannot read '" + path + "': " + ec.message());
  return static_cast<int64_t>(size);
}

std::string ReadFile(const std::string& path) {
  RegularFileSize(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool FileExists(const std::string& path) { return std::filesystem::exists(path); }

void MakeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw Error("cannot create directory '" + path + "': " + ec.message());
}

}  // namespace taskgeo
