// Test plugin built with FDI_ABI_VERSION=999, to check the loader refuses a mismatched ABI before
// it calls anything else in the library.

#include "fdi/plugin.hpp"

namespace {
class BadAbi final : public fdi::ResidualGenerator {
 public:
  static void DeclareParams(fdi::ParamSchema&) {}
  explicit BadAbi(const fdi::Params& p) : ResidualGenerator(p) {}

 private:
  void DoCompute(std::span<const double>, std::span<double>) override {}
};
}  // namespace

FDI_PLUGIN(BadAbi, "0.1.0", "Test plugin: built for another ABI")
