// Test plugin whose build fingerprint differs from the host's (as if built with another compiler
// or other Boost/Eigen versions), to check the loader refuses it and shows both.

#include "fdi/plugin.hpp"

#undef FDI_BUILD_FINGERPRINT
#define FDI_BUILD_FINGERPRINT "gcc 0.0.1; boost 0_0; eigen 0.0.0; eigen-align 0"

namespace {
class BadFingerprint final : public fdi::ResidualGenerator {
 public:
  static void DeclareParams(fdi::ParamSchema&) {}
  explicit BadFingerprint(const fdi::Params& p) : ResidualGenerator(p) {}

 private:
  void DoCompute(std::span<const double>, std::span<double>) override {}
};
}  // namespace

FDI_PLUGIN(BadFingerprint, "0.1.0", "Test plugin: built with another toolchain")
