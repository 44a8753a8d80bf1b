#pragma once

// The loader's look at a plugin library before the dynamic loader maps it: the ELF header, the
// program headers and the section header table checked against the file itself, with plain
// reads. The dynamic loader maps each segment as far as its header says; a library shorter than
// that is mapped past its end, and the first touch of such a page kills the process (SIGBUS), so
// a damaged file has to be refused before it is mapped.

#include <cstdint>
#include <string>

namespace fdi::detail {

/// Checks the file open on `fd`, `size` bytes long, against itself and this host: an ELF shared
/// library of the host's class, byte order and machine whose headers and loaded segments lie
/// within the file. Throws a ConfigError that names the file by `label` (its quoted path) and
/// says what is wrong.
void CheckElfLibrary(int fd, std::uint64_t size, const std::string& label);

}  // namespace fdi::detail
