#include "fdi/text.hpp"

#include <cstdio>

namespace fdi {

namespace {

// The length of the valid UTF-8 sequence of two or more bytes at text[i], or 0 (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF).
std::size_t Utf8Sequence(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  std::size_t length = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) lo = 0xA0;
    if (lead == 0xED) hi = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) lo = 0x90;
    if (lead == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < length; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return length;
}

// The code point of the valid sequence of `length` bytes at text[i].
char32_t CodePoint(std::string_view text, std::size_t i, std::size_t length) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char lead_bits[] = {0, 0, 0x1F, 0x0F, 0x07};
  char32_t cp = byte(0) & lead_bits[length];
  for (std::size_t k = 1; k < length; ++k) cp = (cp << 6) | (byte(k) & 0x3F);
  return cp;
}

// C1 controls (U+0080 to U+009F).
bool IsC1(char32_t cp) {
  return cp >= 0x80 && cp <= 0x9F;
}

// Characters a terminal shows as nothing or that turn the text around: zero-width spaces and
// joiners, direction marks and overrides, the byte order mark.
bool IsInvisible(char32_t cp) {
  return (cp >= 0x200B && cp <= 0x200F) || (cp >= 0x202A && cp <= 0x202E) ||
         (cp >= 0x2060 && cp <= 0x2064) || (cp >= 0x2066 && cp <= 0x2069) || cp == 0xFEFF;
}

std::string U(char32_t cp) {
  char out[12];
  std::snprintf(out, sizeof out, "\\u%04X", static_cast<unsigned>(cp));
  return out;
}

std::string Hex(unsigned char c) {
  char out[5];
  std::snprintf(out, sizeof out, "\\x%02x", c);
  return out;
}

std::string Escape(unsigned char c) {
  switch (c) {
    case '\t': return "\\t";
    case '\n': return "\\n";
    case '\r': return "\\r";
    default: return Hex(c);
  }
}

}  // namespace

std::string Printable(std::string_view text, std::size_t max_bytes) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t length = 1;
    if (c >= 0x80) {
      const std::size_t sequence = Utf8Sequence(text, i);
      if (sequence > 0) length = sequence;
    }
    if (i + length > max_bytes) {
      out += "...";
      break;
    }
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
    } else if (length > 1) {
      const char32_t cp = CodePoint(text, i, length);
      if (IsC1(cp) || IsInvisible(cp)) {
        out += U(cp);
      } else {
        out.append(text.substr(i, length));
      }
    } else {
      for (std::size_t k = 0; k < length; ++k) {
        out += Escape(static_cast<unsigned char>(text[i + k]));
      }
    }
    i += length;
  }
  return out;
}

std::string Quote(std::string_view text, std::size_t max_bytes) {
  return "'" + Printable(text, max_bytes) + "'";
}

std::string LineProblem(std::string_view line) {
  for (std::size_t i = 0; i < line.size();) {
    const auto c = static_cast<unsigned char>(line[i]);
    const std::string at = " at column " + std::to_string(i + 1);
    if (c == '\t' || (c >= 0x20 && c < 0x7F)) {
      ++i;
      continue;
    }
    if (c == 0) return "holds a NUL byte (\\x00)" + at;
    if (c == '\r') {
      return "holds a carriage return (\\r)" + at +
             " that does not end the line (lines end in LF or CR LF)";
    }
    if (c < 0x80) return "holds the control character " + Escape(c) + at;
    const std::size_t length = Utf8Sequence(line, i);
    if (length == 0) return "is not valid UTF-8" + at + " (byte " + Hex(c) + ")";
    if (const char32_t cp = CodePoint(line, i, length); IsC1(cp)) {
      return "holds the control character " + U(cp) + at;
    }
    i += length;
  }
  return "";
}

std::string ByteSize(std::uint64_t bytes) {
  constexpr std::uint64_t kKiB = 1024;
  if (bytes >= kKiB * kKiB * kKiB && bytes % (kKiB * kKiB * kKiB) == 0) {
    return std::to_string(bytes / (kKiB * kKiB * kKiB)) + " GiB";
  }
  if (bytes >= kKiB * kKiB && bytes % (kKiB * kKiB) == 0) {
    return std::to_string(bytes / (kKiB * kKiB)) + " MiB";
  }
  if (bytes >= kKiB && bytes % kKiB == 0) return std::to_string(bytes / kKiB) + " KiB";
  return std::to_string(bytes) + " bytes";
}

}  // namespace fdi
