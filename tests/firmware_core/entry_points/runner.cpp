// Runs the bad-argument cases of every module (entry_points.h) and checks that the modules'
// tables together name each function once.
#include "entry_points.h"

#include "slowfeat/nn/precision.h"

namespace sf_entry_points {
namespace {

std::vector<ModuleTables> modules() {
  return {core_entry_points(), features_entry_points(), nn_entry_points(), rl_entry_points()};
}

// Written while branches int8 and bf16 add firmware_core code (issue 11 landed in parallel):
// their functions and new source files are listed here so that merging them keeps CI green,
// and each still needs a row in kCases. Remove an entry once it has one; add nothing new here.
const CannotFail kPendingOtherBranches[] = {
    {"pending-source:kernels.cpp", "branch int8: sf::quant kernels (return Status already)"},
    {"pending-source:kernels_arm_dsp.cpp", "branch int8"},
    {"pending-source:kernels_avx512.cpp", "branch int8"},
    {"pending-source:model.cpp", "branch int8"},
    {"pending-source:policy_runner.cpp", "branch int8"},
    {"pending-source:quantize.cpp", "branch int8"},
    {"pending-source:requant.cpp", "branch int8"},
    {"pending-source:cnn_bf16.cpp", "branch bf16"},
    {"pending-source:layers_bf16.cpp", "branch bf16"},
    {"pending-source:bf16.cpp", "branch bf16"},
    {"pending-source:gemm_bf16.cpp", "branch bf16"},
    {"pending-source:optim_bf16.cpp", "branch bf16"},
    {"pending-source:precision.cpp", "branch bf16"},
    {"sf::nn::cnn_flatten", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_unflatten", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_hidden_forward", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_hidden_backward", "branch bf16 (cnn.cpp)"},
    {"sf::nn::AdamCoefficients::at", "branch bf16 (optim.cpp)"},
    {"sf::nn::adam_f32_apply", "branch bf16 (optim.cpp)"},
    {"sf::rl::DqnAgent::refresh_bf16", "branch bf16 (dqn.cpp)"},
    {"sf::rl::DqnAgent::saved_precision", "branch bf16 (dqn.cpp)"},
};

TEST(EntryPoints, EveryCaseRejectsBadArgumentsAndLeavesOutputsUntouched) {
  for (const ModuleTables& m : modules())
    for (const EntryPointCase& c : m.cases) {
      SCOPED_TRACE(c.entry_point);
      c.run();
    }
}

TEST(EntryPoints, TablesNameEachFunctionOnce) {
  std::vector<const char*> names;
  for (const ModuleTables& m : modules()) {
    for (const EntryPointCase& c : m.cases) names.push_back(c.entry_point);
    for (const EntryPointCase& c : m.hardware_cases) names.push_back(c.entry_point);
    for (const CannotFail& c : m.cannot_fail) {
      EXPECT_NE(std::strlen(c.reason), 0u) << c.entry_point;
      names.push_back(c.entry_point);
    }
  }
  for (const CannotFail& c : kPendingOtherBranches) names.push_back(c.entry_point);
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = i + 1; j < names.size(); ++j) EXPECT_STRNE(names[i], names[j]) << "listed twice";
}

}  // namespace
}  // namespace sf_entry_points
