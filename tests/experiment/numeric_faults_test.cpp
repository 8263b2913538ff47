// The finite checks behind the trainer's numerical-fault stop, and the test-only injection
// switch's parsing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

#include "slowfeat/experiment/numeric_faults.h"
#include "slowfeat/nn/cnn_shape.h"

namespace {

using namespace sf::experiment;

TEST(NumericFaults, FindsTheFirstNonFiniteElement) {
  std::vector<float> v(1000, 1.5f);
  v[3] = std::numeric_limits<float>::max();  // large but finite
  v[7] = -0.0f;
  v[10] = std::numeric_limits<float>::denorm_min();
  EXPECT_FALSE(first_non_finite("x", v.data(), v.size()));
  v[700] = -std::numeric_limits<float>::infinity();
  v[900] = std::nanf("");
  auto f = first_non_finite("x", v.data(), v.size());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 700u);
  EXPECT_FALSE(f->nan);
  EXPECT_EQ(f->describe(), "the x[700] is infinite");
  v[700] = 0.0f;
  f = first_non_finite("x", v.data(), v.size());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 900u);
  EXPECT_TRUE(f->nan);
  EXPECT_EQ((NonFinite{"loss", NonFinite::kScalar, true}.describe()), "the loss is NaN");
}

TEST(NumericFaults, NamesTheParameterTensor) {
  const sf::nn::CnnShape shape{3, 64, 4, 4, 4, 8, 2, 9};
  std::vector<float> p(shape.param_floats(), 0.25f);
  EXPECT_FALSE(first_non_finite_param("online network tensor", shape, p.data()));
  // Padding between tensors is not a parameter: garbage there is not a fault.
  p[shape.tensor_offset(1) - 1] = std::nanf("");
  ASSERT_LT(shape.tensor_count(0), shape.tensor_offset(1));
  EXPECT_FALSE(first_non_finite_param("n", shape, p.data()));
  p[shape.tensor_offset(8) + 5] = std::numeric_limits<float>::infinity();
  const auto f = first_non_finite_param("online network tensor", shape, p.data());
  ASSERT_TRUE(f);
  EXPECT_EQ(f->describe(), "the online network tensor 9.weight[5] is infinite");
}

TEST(NumericFaults, InjectionSwitchParses) {
  ::unsetenv("SLOWFEAT_TEST_INJECT_NAN");
  EXPECT_FALSE(NanInjection::from_environment().applies_to("/any"));
  ::setenv("SLOWFEAT_TEST_INJECT_NAN", "4@targets/sfa", 1);
  const NanInjection i = NanInjection::from_environment();
  EXPECT_EQ(i.episode, 4u);
  EXPECT_TRUE(i.applies_to("/r/targets/sfa-N20-s1"));
  EXPECT_FALSE(i.applies_to("/r/targets/pca-N20-s1"));
  for (const char* bad : {"0", "x", "3x", "@sfa", "-1"}) {
    ::setenv("SLOWFEAT_TEST_INJECT_NAN", bad, 1);
    EXPECT_THROW(NanInjection::from_environment(), std::runtime_error) << bad;
  }
  ::unsetenv("SLOWFEAT_TEST_INJECT_NAN");
}

}  // namespace
