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
}  // namespace

fs::path Sibling(const fs::path& target, std::string_view tag) {
  fs::path p = target;
  p += ".";
  p += tag;
  p += ".";
  p += std::to_string(::getpid());
  return p;
}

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

}  // namespace fdi
