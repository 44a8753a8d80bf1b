#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// Writes `content` to `file` whole or not at all: to a temporary file beside it, flushed, then
/// renamed over the target. Throws RunError naming the file.
FDI_EXPORT void WriteFileAtomically(const std::filesystem::path& file, std::string_view content);

/// Reads a whole (small) text file; throws DataError naming it.
FDI_EXPORT std::string ReadTextFile(const std::filesystem::path& file);

/// `target.TAG.PID`: a name beside `target` that only this process uses, for what is written
/// before it is renamed into place.
FDI_EXPORT std::filesystem::path Sibling(const std::filesystem::path& target, std::string_view tag);

}  // namespace fdi
