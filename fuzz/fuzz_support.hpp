#pragma once

// What the harnesses share: temporary files and folders of the process, in $TMPDIR (or /tmp),
// and a check that aborts, so that libFuzzer keeps the input that broke it.

#include <cstdio>
#include <cstdlib>
#include <string>

namespace fdi::fuzz {

/// "$TMPDIR/fdi_fuzz_STEM_XXXXXX", a template for mkstemp and mkdtemp.
inline std::string TempTemplate(const char* stem) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = dir != nullptr && *dir != '\0' ? dir : "/tmp";
  return path + "/fdi_fuzz_" + stem + "_XXXXXX";
}

/// Aborts with `what` when `condition` is false: a property of the parser's result that must hold
/// for every input it accepts.
inline void Require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "fuzz: broken property: %s\n", what);
  std::abort();
}

}  // namespace fdi::fuzz
