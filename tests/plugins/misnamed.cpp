// Test plugin whose library file (libfdi_misnamed.so) differs from the name it registers.

#include "fdi/plugin.hpp"

namespace {
class Misnamed final : public fdi::ResidualGenerator {
 public:
  static void DeclareParams(fdi::ParamSchema&) {}
  explicit Misnamed(const fdi::Params& p) : ResidualGenerator(p) {}

 private:
  void DoCompute(std::span<const double>, std::span<double>) override {}
};
}  // namespace

FDI_PLUGIN(Misnamed, "0.1.0", "Test plugin: registers another name than its file")
