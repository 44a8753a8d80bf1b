#include "fdi/io.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/error.hpp"
#include "fdi/text.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {
std::string Errno() {
  return std::strerror(errno);
}

constexpr std::string_view kSiblingTags[] = {"partial", "tmp", "old"};

// The process id of a name Sibling made ("x.fdi-partial.123"), or 0.
pid_t SiblingPid(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot + 1 >= name.size()) return 0;
  pid_t pid = 0;
  const char* first = name.data() + dot + 1;
  const char* last = name.data() + name.size();
  const auto [end, ec] = std::from_chars(first, last, pid);
  if (ec != std::errc() || end != last || pid <= 0) return 0;
  const std::string_view stem(name.data(), dot);
  for (const std::string_view tag : kSiblingTags) {
    const std::string suffix = ".fdi-" + std::string(tag);
    if (stem.size() > suffix.size() && stem.ends_with(suffix)) return pid;
  }
  return 0;
}

bool ProcessGone(pid_t pid) {
  return ::kill(pid, 0) != 0 && errno == ESRCH;
}

// The registry of live Temporary paths.
struct Temporaries {
  std::mutex mutex;
  std::condition_variable never;
  std::map<std::uint64_t, fs::path> paths;
  std::uint64_t next = 0;
  bool interrupted = false;
};

Temporaries& Registry() {
  static Temporaries* registry = new Temporaries;  // outlives every static destructor
  return *registry;
}

// `p` absolute, with the links of its existing part resolved (a relative path that does not
// exist yet is taken from the current folder, not left relative).
fs::path Absolute(const fs::path& p) {
  std::error_code ec;
  const fs::path absolute = fs::absolute(p, ec).lexically_normal();
  fs::path a = fs::weakly_canonical(absolute, ec);
  return ec ? absolute : a;
}

bool Inside(const fs::path& file, const fs::path& folder) {
  const fs::path f = Absolute(file);
  const fs::path d = Absolute(folder);
  auto fi = f.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++fi) {
    if (di->empty()) continue;  // a trailing separator
    if (fi == f.end() || *fi != *di) return false;
  }
  return true;
}
}  // namespace

fs::path Sibling(const fs::path& target, std::string_view tag) {
  fs::path p = target;
  p += ".fdi-";
  p += tag;
  p += ".";
  p += std::to_string(::getpid());
  return p;
}

bool IsFdiFolder(const fs::path& folder) {
  std::error_code ec;
  return fs::is_directory(folder, ec) && fs::is_regular_file(folder / kFolderMarker, ec);
}

int RemoveLeftovers(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  const fs::path where = dir.empty() ? fs::path(".") : dir;
  for (fs::directory_iterator it(where, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path path = it->path();
    const pid_t pid = SiblingPid(path.filename().string());
    if (pid == 0 || pid == ::getpid() || !ProcessGone(pid)) continue;
    std::error_code status;
    if (it->is_directory(status)) {
      if (!IsFdiFolder(path) && !fs::is_empty(path, status)) continue;
      fs::remove_all(path, status);
    } else if (it->is_regular_file(status)) {
      fs::remove(path, status);
    } else {
      continue;
    }
    if (!status) {
      ++removed;
      std::cerr << "fdi: removed '" << path.string()
                << "', left by an fdi process that was stopped (pid " << pid << ").\n";
    }
  }
  return removed;
}

Temporary::Temporary(fs::path path) {
  Temporaries& r = Registry();
  std::unique_lock lock(r.mutex);
  // After an interruption nothing new is started: the process exits.
  r.never.wait(lock, [&] { return !r.interrupted; });
  id_ = r.next++;
  r.paths.emplace(id_, Absolute(path));
}

Temporary::~Temporary() {
  Temporaries& r = Registry();
  const std::lock_guard lock(r.mutex);
  r.paths.erase(id_);
}

int RemoveTemporaries() noexcept {
  Temporaries& r = Registry();
  const std::lock_guard lock(r.mutex);
  r.interrupted = true;
  int removed = 0;
  for (const auto& [id, path] : r.paths) {
    std::error_code ec;
    // Another thread may still add files to a folder being removed: try again.
    for (int attempt = 0; attempt < 5; ++attempt) {
      ec.clear();
      if (fs::remove_all(path, ec) > 0 && !ec) ++removed;
      if (!ec && !fs::exists(path, ec)) break;
    }
  }
  r.paths.clear();
  return removed;
}

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (Absolute(a) == Absolute(b)) return true;
  return fs::equivalent(a, b, ec) && !ec;
}

void RefuseInput(const fs::path& target, std::span<const InputFile> inputs, std::string_view what) {
  std::error_code ec;
  const bool folder = fs::is_directory(target, ec);
  for (const InputFile& input : inputs) {
    if (SameFile(target, input.path)) {
      throw ConfigError(std::string(what) + " '" + target.string() + "' is " + input.origin +
                        ", which the chain reads: fdi never writes over an input. Pick another "
                        "file.");
    }
    if (folder && Inside(input.path, target)) {
      throw ConfigError(std::string(what) + " '" + target.string() + "' holds " + input.origin +
                        " ('" + input.path.string() +
                        "'), which the chain reads: fdi never replaces a folder that holds an "
                        "input. Pick another with -o.");
    }
  }
}

void CheckReplace(std::string_view what, const fs::path& target, bool force, bool written_by_fdi,
                  std::string_view kind) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target, ec))) return;
  if (!force) {
    throw ConfigError(std::string(what) + " '" + target.string() +
                      "' exists already; pass --force to replace it, or -o to pick another.");
  }
  if (!written_by_fdi) {
    throw ConfigError(std::string(what) + " '" + target.string() + "' exists and is not " +
                      std::string(kind) +
                      ", so --force does not replace it: fdi replaces only what it wrote. "
                      "Remove it yourself, or pick another with -o.");
  }
}

std::string JsonFormat(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  std::ifstream in(file, std::ios::binary);
  char first = 0;
  while (in.get(first) && std::isspace(static_cast<unsigned char>(first))) {
  }
  if (!in || first != '{') return "";
  in.seekg(0);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object()) return "";
  const auto it = j.find("format");
  return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}

void CheckFreeSpace(const fs::path& file, std::uintmax_t bytes, std::string_view what) {
  std::error_code ec;
  const fs::path dir = Absolute(file).parent_path();
  const fs::space_info space = fs::space(dir, ec);
  if (ec || space.available >= bytes) return;
  const auto mb = [](std::uintmax_t b) { return std::to_string((b + 999999) / 1000000) + " MB"; };
  throw RunError("Not enough free space for '" + file.string() + "': " + std::string(what) +
                 " need about " + mb(bytes) + ", and " + dir.string() + " has " +
                 mb(space.available) + " free. Free some space or write elsewhere (-o).");
}

void WriteFileAtomically(const fs::path& file, std::string_view content) {
  const fs::path temporary = Sibling(file, "tmp");
  const Temporary registered(temporary);
  std::FILE* out = std::fopen(temporary.c_str(), "wb");
  if (out == nullptr) throw RunError("Cannot write '" + file.string() + "': " + Errno() + ".");
  const bool written = std::fwrite(content.data(), 1, content.size(), out) == content.size();
  const bool flushed = std::fflush(out) == 0 && ::fsync(::fileno(out)) == 0;
  const bool closed = std::fclose(out) == 0;
  if (!written || !flushed || !closed) {
    const std::string why = Errno();
    std::remove(temporary.c_str());
    throw RunError("Cannot write '" + file.string() + "': " + why + ".");
  }
  std::error_code ec;
  fs::rename(temporary, file, ec);
  if (ec) {
    std::remove(temporary.c_str());
    throw RunError("Cannot write '" + file.string() + "': " + ec.message() + ".");
  }
}

std::string ReadTextFile(const fs::path& file, std::uint64_t max_bytes) {
  std::error_code ec;
  if (fs::is_directory(file, ec))
    throw DataError("'" + file.string() + "' is a folder, not a file.");
  std::FILE* in = std::fopen(file.c_str(), "rb");
  if (in == nullptr) throw DataError("Cannot open '" + file.string() + "': " + Errno() + ".");
  const auto too_large = [&] {
    std::fclose(in);
    return DataError("'" + file.string() + "' is larger than " + ByteSize(max_bytes) +
                     ", the most fdi reads of such a file.");
  };
  std::string text;
  // A regular file tells its size up front; a FIFO or a device does not, so the size is also
  // checked at every read.
  struct stat info {};
  if (::fstat(::fileno(in), &info) == 0 && S_ISREG(info.st_mode)) {
    if (static_cast<std::uint64_t>(info.st_size) > max_bytes) throw too_large();
    text.reserve(static_cast<std::size_t>(info.st_size));
  }
  std::vector<char> buffer(std::size_t{1} << 16);
  while (true) {
    const std::size_t got = std::fread(buffer.data(), 1, buffer.size(), in);
    if (got > max_bytes - text.size()) throw too_large();
    text.append(buffer.data(), got);
    if (got < buffer.size()) break;
  }
  const bool failed = std::ferror(in) != 0;
  const std::string why = Errno();
  std::fclose(in);
  if (failed) throw DataError("Cannot read '" + file.string() + "': " + why + ".");
  return text;
}

}  // namespace fdi
