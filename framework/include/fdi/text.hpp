#pragma once

// Text as the parsers read it and as their messages show it: every message that echoes a value
// of an input goes through Quote or Printable, so a NUL cannot cut it short and a control
// character cannot garble the terminal; LineProblem is the rule every text input (INI configs,
// scenario files, CSV headers) keeps.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// How many bytes of a value a message shows before it writes "...".
inline constexpr std::size_t kQuotedBytes = 200;

/// `text` for a message: printable ASCII and valid UTF-8 as they are; tab, line feed and
/// carriage return as \t, \n and \r; every other C0 control, DEL and every byte that is not part
/// of valid UTF-8 as \xNN (a NUL is \x00); C1 controls and invisible characters (zero-width
/// spaces, direction overrides, the byte order mark) as \uXXXX. Text longer than `max_bytes` is
/// cut at a character boundary and ends in "...".
FDI_EXPORT std::string Printable(std::string_view text, std::size_t max_bytes = kQuotedBytes);

/// Printable(text) between single quotes: 'value'.
FDI_EXPORT std::string Quote(std::string_view text, std::size_t max_bytes = kQuotedBytes);

/// What is wrong with one line of a text input (without its line end), or "" when nothing is:
/// the text is UTF-8 and holds no control character (C0, DEL, C1) but the tab. The problem names
/// the column (counted in bytes from 1) and the byte, e.g. "holds a NUL byte (\x00) at column 5".
FDI_EXPORT std::string LineProblem(std::string_view line);

/// The UTF-8 byte order mark some editors write at the start of a file.
inline constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

/// `text` without a leading UTF-8 byte order mark.
inline std::string_view StripBom(std::string_view text) {
  return text.starts_with(kUtf8Bom) ? text.substr(kUtf8Bom.size()) : text;
}

/// A byte count as messages write a limit: "16 MiB", "64 KiB", "1000 bytes".
FDI_EXPORT std::string ByteSize(std::uint64_t bytes);

}  // namespace fdi
