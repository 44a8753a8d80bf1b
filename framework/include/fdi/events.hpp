#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// Streams events (alarm on/off, gate closed/open, isolated fault) to `events.csv`:
/// `sample,t,event,source,detail`.
class FDI_EXPORT EventWriter {
 public:
  explicit EventWriter(const std::filesystem::path& file);
  ~EventWriter();
  EventWriter(const EventWriter&) = delete;
  EventWriter& operator=(const EventWriter&) = delete;
  void Write(std::int64_t sample, double t, std::string_view event, std::string_view source,
             std::string_view detail);
  /// Closes the file; throws RunError when anything could not be written.
  void Close();

 private:
  std::filesystem::path file_;
  std::FILE* stream_ = nullptr;
};

}  // namespace fdi
