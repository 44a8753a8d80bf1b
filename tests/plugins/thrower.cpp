// Test plugin: a residual generator that throws a plugin-defined exception at sample `at`
// (counted from 0 after each Reset), to check the chain names stage and plugin in the error.
// Built with FDI_THROWER_IN_SCHEMA, it throws while declaring its parameters, when it is opened.

#include <stdexcept>

#include "fdi/plugin.hpp"

namespace {

#ifdef FDI_THROWER_IN_SCHEMA
constexpr bool kThrowInSchema = true;
#else
constexpr bool kThrowInSchema = false;
#endif

struct ThrowerFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Thrower final : public fdi::ResidualGenerator {
 public:
  static void DeclareParams(fdi::ParamSchema& s) {
    if (kThrowInSchema) throw ThrowerFailure("the parameter declarations refused");
    s.Required("input", fdi::ParamType::kString, "", "Channel passed through");
    s.Add("at", 3, "samples", "Throw at this sample").Min(0);
    s.Add("in_constructor", false, "", "Throw while being created instead");
  }
  explicit Thrower(const fdi::Params& p) : ResidualGenerator(p), at_(p.GetInt("at")) {
    if (p.GetBool("in_constructor")) throw ThrowerFailure("the constructor refused");
    input_ = DeclareInput(p.GetString("input"));
    output_ = DeclareOutput(section() + ".out");
  }

 private:
  void DoReset() override { k_ = 0; }
  void DoCompute(std::span<const double> in, std::span<double> out) override {
    if (k_++ == at_) throw ThrowerFailure("deliberate failure for the test");
    out[output_] = in[input_];
  }
  fdi::InputSlot input_;
  fdi::OutputSlot output_;
  std::int64_t at_;
  std::int64_t k_ = 0;
};

}  // namespace

FDI_PLUGIN(Thrower, "0.1.0", "Test plugin: throws at a given sample")
