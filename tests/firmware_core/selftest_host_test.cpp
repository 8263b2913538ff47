// The controller self-test suites, run on the host: the same checks must pass on both.
#include <cstdio>

#include <gtest/gtest.h>

#include "check.h"
#include "suites.h"

TEST(SelftestOnHost, AllSuitesPass) {
  sf::selftest::Checker checker([](const char* text) { std::fputs(text, stdout); });
  sf::selftest::run_all_suites(checker);
  EXPECT_GT(checker.checks(), 0u);
  EXPECT_EQ(checker.failures(), 0u);
}

TEST(SelftestOnHost, FailingCheckIsCountedAndReported) {
  static std::string captured;
  captured.clear();
  sf::selftest::Checker checker([](const char* text) { captured += text; });
  checker.begin_suite("demo");
  EXPECT_TRUE(SF_CHECK(checker, 2 + 2 == 4));
  EXPECT_FALSE(SF_CHECK(checker, 2 + 2 == 5));
  EXPECT_FALSE(SF_CHECK_NEAR(checker, 1.0, 1.5, 0.1));
  EXPECT_EQ(checker.checks(), 3u);
  EXPECT_EQ(checker.failures(), 2u);
  EXPECT_NE(captured.find("FAIL demo: 2 + 2 == 5"), std::string::npos);
  EXPECT_NE(captured.find("values: 1.00000 vs 1.50000"), std::string::npos) << captured;
}
