#include "fdi/error.hpp"

#include <cstdio>
#include <cstdlib>

namespace fdi {

Error::Error(const std::string& message) : std::runtime_error(message) {}
Error::~Error() = default;
ConfigError::ConfigError(const std::string& message) : Error(message) {}
ConfigError::~ConfigError() = default;
DataError::DataError(const std::string& message) : Error(message) {}
DataError::~DataError() = default;
RunError::RunError(const std::string& message) : Error(message) {}
RunError::~RunError() = default;

namespace detail {
void DemandFailed(const char* condition, const char* file, int line, const char* message) {
  std::fprintf(stderr, "fdi: internal error at %s:%d: %s (%s)\n", file, line, message, condition);
  std::abort();
}
}  // namespace detail

}  // namespace fdi
