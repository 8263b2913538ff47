// Runs the bad-argument cases of every module (entry_points.h) and checks that the modules'
// tables together name each function once.
#include "entry_points.h"

#include "slowfeat/nn/precision.h"

namespace sf_entry_points {
namespace {

std::vector<ModuleTables> modules() {
  return {core_entry_points(),    features_entry_points(), nn_entry_points(),
          nn_bf16_entry_points(), quant_entry_points(),    rl_entry_points()};
}

TEST(EntryPoints, EveryCaseRejectsBadArgumentsAndLeavesOutputsUntouched) {
  for (const ModuleTables& m : modules())
    for (const EntryPointCase& c : m.cases) {
      SCOPED_TRACE(c.entry_point);
      c.run();
    }
}

// The cases whose entry points need bf16 hardware (nn_bf16.cpp): skipped, with the reason,
// where precision_supported(kBf16) is not ok (a build without SF_NN_BF16, a CPU or OS
// without AVX512-BF16), never left out silently.
TEST(EntryPoints, EveryBf16CaseRejectsBadArgumentsAndLeavesOutputsUntouched) {
  const Status bf16 = sf::nn::precision_supported(sf::nn::Precision::kBf16);
  size_t cases = 0;
  for (const ModuleTables& m : modules()) cases += m.hardware_cases.size();
  ASSERT_GT(cases, 0u);
  if (!bf16.is_ok()) GTEST_SKIP() << cases << " bf16 entry-point cases need bf16 hardware: " << bf16.message();
  for (const ModuleTables& m : modules())
    for (const EntryPointCase& c : m.hardware_cases) {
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
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = i + 1; j < names.size(); ++j) EXPECT_STRNE(names[i], names[j]) << "listed twice";
}

}  // namespace
}  // namespace sf_entry_points
