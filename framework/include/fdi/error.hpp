#pragma once

#include <stdexcept>
#include <string>

#include "fdi/export.hpp"

namespace fdi {

/// Base of every exception fdi throws for something a user, a config or a data file can cause.
/// The message is a full sentence naming the stage, plugin, key, channel or file and the
/// offending value. The key function lives in framework/src so the type info is unique across
/// plugins.
class FDI_EXPORT Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  ~Error() override;
};

/// Bad configuration or usage: unknown key, bad value, missing plugin, wrong role, bad command
/// line. The `fdi` command exits with status 2.
class FDI_EXPORT ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& message);
  ~ConfigError() override;
};

/// A data file (CSV, model file) that cannot be read: names the file, line and column.
class FDI_EXPORT DataError : public Error {
 public:
  explicit DataError(const std::string& message);
  ~DataError() override;
};

/// A failure while running: a stage threw, a file could not be written.
class FDI_EXPORT RunError : public Error {
 public:
  explicit RunError(const std::string& message);
  ~RunError() override;
};

namespace detail {
[[noreturn]] FDI_EXPORT void DemandFailed(const char* condition, const char* file, int line,
                                          const char* message);
}  // namespace detail

}  // namespace fdi

/// Aborts with a message when an internal invariant is broken (a bug in fdi or a plugin, never
/// something a user can cause: those throw fdi::Error).
#define FDI_DEMAND(condition, message)                                                      \
  do {                                                                                      \
    if (!(condition)) ::fdi::detail::DemandFailed(#condition, __FILE__, __LINE__, message); \
  } while (false)
