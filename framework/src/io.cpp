#include "fdi/io.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "fdi/error.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {
std::string Errno() {
  return std::strerror(errno);
}

fs::path Sibling(const fs::path& target, std::string_view tag) {
  fs::path p = target;
  p += ".";
  p += tag;
  p += ".";
  p += std::to_string(::getpid());
  return p;
}
}  // namespace

void WriteFileAtomically(const fs::path& file, std::string_view content) {
  const fs::path temporary = Sibling(file, "tmp");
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

std::string ReadTextFile(const fs::path& file) {
  std::error_code ec;
  if (fs::is_directory(file, ec))
    throw DataError("'" + file.string() + "' is a folder, not a file.");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError("Cannot open '" + file.string() + "': " + Errno() + ".");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw DataError("Cannot read '" + file.string() + "': " + Errno() + ".");
  return text.str();
}

namespace {
// `runs/x/` names the folder `runs/x`.
fs::path FolderName(fs::path target) {
  target = target.lexically_normal();
  if (!target.has_filename() && target.has_parent_path()) target = target.parent_path();
  return target;
}
}  // namespace

RunFolder::RunFolder(fs::path target, bool force)
    : target_(FolderName(std::move(target))), staging_(Sibling(target_, "partial")), force_(force) {
  std::error_code ec;
  if (fs::exists(target_, ec) && !force_) {
    throw ConfigError("The run folder '" + target_.string() +
                      "' exists already; pass --force to replace it, or -o to pick another.");
  }
  if (fs::exists(target_, ec) && !fs::is_directory(target_, ec)) {
    throw ConfigError("'" + target_.string() + "' exists and is not a folder; it is not replaced.");
  }
  const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec)) {
    throw RunError("Cannot create the run folder '" + staging_.string() + "': " + ec.message() +
                   ".");
  }
}

RunFolder::~RunFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path RunFolder::File(std::string_view name) const {
  return staging_ / name;
}

void RunFolder::Commit() {
  FDI_DEMAND(!committed_, "a run folder is committed once");
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_, ec)) {
    if (!force_) {
      committed_ = true;  // keep the staging folder: it holds the results
      throw RunError("The run folder '" + target_.string() +
                     "' appeared while the run went on; the results stay in '" + staging_.string() +
                     "'.");
    }
    old = Sibling(target_, "old");
    fs::remove_all(old, ec);
    fs::rename(target_, old, ec);
    if (ec) {
      throw RunError("Cannot move the old run folder '" + target_.string() +
                     "' aside: " + ec.message() + ".");
    }
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_, ec);
    throw RunError("Cannot rename '" + staging_.string() + "' to '" + target_.string() +
                   "': " + ec.message() + ".");
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace fdi
