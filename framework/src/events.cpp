#include "fdi/events.hpp"

#include <cerrno>
#include <cstring>
#include <string>

#include "fdi/error.hpp"
#include "fdi/params.hpp"

namespace fdi {

EventWriter::EventWriter(const std::filesystem::path& file) : file_(file) {
  stream_ = std::fopen(file.c_str(), "wb");
  if (stream_ == nullptr) {
    throw RunError("Cannot write '" + file.string() + "': " + std::strerror(errno) + ".");
  }
  std::fputs("sample,t,event,source,detail\n", stream_);
}

EventWriter::~EventWriter() {
  if (stream_ != nullptr) std::fclose(stream_);
}

void EventWriter::Write(std::int64_t sample, double t, std::string_view event,
                        std::string_view source, std::string_view detail) {
  std::fprintf(stream_, "%lld,%s,%.*s,%.*s,%.*s\n", static_cast<long long>(sample),
               parse::Format(t).c_str(), static_cast<int>(event.size()), event.data(),
               static_cast<int>(source.size()), source.data(), static_cast<int>(detail.size()),
               detail.data());
}

void EventWriter::Close() {
  if (stream_ == nullptr) return;
  const bool ok = std::ferror(stream_) == 0;
  const bool closed = std::fclose(stream_) == 0;
  stream_ = nullptr;
  if (!ok || !closed) throw RunError("Cannot write '" + file_.string() + "'.");
}

}  // namespace fdi
