// Settings table and the training configuration: JSON round trip, overrides, refusals.
#include <gtest/gtest.h>

#include <string>

#include "slowfeat/experiment/seeds.h"
#include "slowfeat/experiment/settings.h"
#include "slowfeat/experiment/train_config.h"

namespace {

using sf::experiment::TrainConfig;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Settings, ResolvedJsonRoundTripsExactly) {
  TrainConfig c;
  c.episodes = 700;
  c.dqn.adam.eps = 1.5e-4f;
  c.dqn.n_step = 3;
  const nlohmann::json j = sf::experiment::to_json(c);
  EXPECT_EQ(j["dqn"]["adam_eps"].get<double>(), 0.00015);  // shortest decimal, not 0.000150000007...
  EXPECT_EQ(j["dqn"]["epsilon_decay_steps"].get<uint64_t>(), 700u * 200 / 4);  // auto resolved
  const TrainConfig back = sf::experiment::train_config_from_json(j, "run.json");
  EXPECT_EQ(back.dqn.adam.eps, c.dqn.adam.eps);
  EXPECT_EQ(sf::experiment::to_json(back), j);
}

TEST(Settings, ErrorsNameTheSourceAndTheKey) {
  TrainConfig c;
  sf::experiment::Settings s = sf::experiment::settings_of(c);
  EXPECT_NE(error_of([&] { s.apply_assignment("episodes=0", "--episodes"); }).find("--episodes: episodes = 0 is outside 1.."),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("dqn.targte_update_every=5", "--set"); })
                .find("--set: unknown key 'dqn.targte_update_every'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("network=huge", "--set"); }).find("network = 'huge' is not one of paper | compact"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("dqn.gamma=1.5", "--set"); }).find("dqn.gamma"), std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("dqn.double_dqn=1", "--set"); }).find("true or false"), std::string::npos);
  EXPECT_NE(error_of([&] { s.apply(nlohmann::json{{"dqn", {{"batch", -3}}}}, "f.json"); }).find("f.json: dqn.batch"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("episodes", "--set"); }).find("not key=value"), std::string::npos);
  // A bare word that is not UTF-8 (found by fuzz_settings): a clear error, not nlohmann's
  // type_error from dumping it, and nothing stored that run.json could not be written with.
  EXPECT_NE(error_of([&] { s.apply_assignment("dqn.batch=3\"\x9d", "--set"); }).find("--set: the value of dqn.batch is not valid UTF-8"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.apply_assignment("transfer.source=\xff", "--set"); }).find("not valid UTF-8"), std::string::npos);
  EXPECT_TRUE(c.transfer.source.empty());
  // A good override lands in the struct.
  s.apply_assignment("dqn.double_dqn=false", "--set");
  s.apply_assignment("task=secondary", "--set");
  EXPECT_FALSE(c.dqn.double_dqn);
  EXPECT_EQ(c.task, "secondary");
  c.dqn.replay_capacity = 8;
  EXPECT_NE(error_of([&] { sf::experiment::validate(c, "settings"); }).find("dqn.replay_capacity"), std::string::npos);
}

TEST(Settings, DeepNestingIsRefusedNotRecursedInto) {
  nlohmann::json deep = 1;
  for (int i = 0; i < 200; ++i) deep = nlohmann::json{{"a", std::move(deep)}};
  TrainConfig c;
  sf::experiment::Settings s = sf::experiment::settings_of(c);
  EXPECT_NE(error_of([&] { s.apply(deep, "deep.json"); }).find("nest deeper than 32 levels"), std::string::npos);
  EXPECT_NE(error_of([&] { (void)sf::experiment::flatten_json(deep); }).find("nest deeper"), std::string::npos);
}

TEST(Settings, DifferingKeysListsEveryChange) {
  TrainConfig a, b;
  b.seed = 2;
  b.dqn.double_dqn = false;
  const auto diff = sf::experiment::differing_keys(sf::experiment::to_json(a), sf::experiment::to_json(b));
  ASSERT_EQ(diff.size(), 2u);
  EXPECT_EQ(diff[0], "dqn.double_dqn: true -> false");
  EXPECT_EQ(diff[1], "seed: 1 -> 2");
  // Evaluation settings are not part of a run's identity.
  b = a;
  b.evaluation.test_results = 3;
  EXPECT_TRUE(sf::experiment::differing_keys(sf::experiment::identity_of(sf::experiment::to_json(a)),
                                             sf::experiment::identity_of(sf::experiment::to_json(b)))
                  .empty());
}

TEST(Settings, PrecisionReachesTheLearnerAndOldRunsStayFp32) {
  TrainConfig c;
  sf::experiment::Settings s = sf::experiment::settings_of(c);
  EXPECT_EQ(c.resolved_dqn().precision, sf::nn::Precision::kF32);
  EXPECT_NE(error_of([&] { s.apply_assignment("dqn.precision=fp16", "--set"); })
                .find("dqn.precision = 'fp16' is not one of fp32 | bf16"),
            std::string::npos);
  s.apply_assignment("dqn.precision=bf16", "--set");
  EXPECT_EQ(c.resolved_dqn().precision, sf::nn::Precision::kBf16);
  const nlohmann::json j = sf::experiment::to_json(c);
  EXPECT_EQ(j["dqn"]["precision"], "bf16");
  EXPECT_EQ(sf::experiment::train_config_from_json(j, "run.json").resolved_dqn().precision, sf::nn::Precision::kBf16);
  // bf16 is a different job; a run.json written before the key existed is the fp32 one.
  TrainConfig fp32;
  nlohmann::json old = sf::experiment::to_json(fp32);
  old["dqn"].erase("precision");
  EXPECT_TRUE(sf::experiment::differing_keys(sf::experiment::identity_of(old),
                                             sf::experiment::identity_of(sf::experiment::to_json(fp32)))
                  .empty());
  EXPECT_FALSE(sf::experiment::differing_keys(sf::experiment::identity_of(old), sf::experiment::identity_of(j)).empty());
}

// Advantage learning is on by default (the learning study); a run.json written before the key
// existed trained plain targets: it loads as alpha 0 and is a different job from today's
// default, the same job as --set dqn.advantage_alpha=0.
TEST(Settings, AdvantageAlphaDefaultsOnAndOldRunsLoadAsPlainTargets) {
  TrainConfig now;
  EXPECT_EQ(now.dqn.advantage_alpha, 0.9f);
  EXPECT_EQ(sf::experiment::train_config_from_json(sf::experiment::to_json(now), "run.json").dqn.advantage_alpha, 0.9f);
  nlohmann::json old = sf::experiment::to_json(now);
  old["dqn"].erase("advantage_alpha");
  EXPECT_EQ(sf::experiment::train_config_from_json(old, "run.json").dqn.advantage_alpha, 0.0f);
  TrainConfig plain;
  sf::experiment::settings_of(plain).apply_assignment("dqn.advantage_alpha=0", "--set");
  EXPECT_TRUE(sf::experiment::differing_keys(sf::experiment::identity_of(old),
                                             sf::experiment::identity_of(sf::experiment::to_json(plain)))
                  .empty());
  EXPECT_FALSE(sf::experiment::differing_keys(sf::experiment::identity_of(old),
                                              sf::experiment::identity_of(sf::experiment::to_json(now)))
                   .empty());
}

TEST(Seeds, DerivationIsStatelessAndSeparatesPurposes) {
  using sf::experiment::derive_seed;
  using sf::experiment::Purpose;
  EXPECT_EQ(derive_seed(1, Purpose::kEpisodeEnv, 1234), derive_seed(1, Purpose::kEpisodeEnv, 1234));
  EXPECT_NE(derive_seed(1, Purpose::kEpisodeEnv, 1234), derive_seed(1, Purpose::kEpisodeConfig, 1234));
  EXPECT_NE(derive_seed(1, Purpose::kEpisodeEnv, 1234), derive_seed(2, Purpose::kEpisodeEnv, 1234));
  EXPECT_NE(derive_seed(1, Purpose::kEpisodeEnv, 0), derive_seed(1, Purpose::kEpisodeEnv, 1));
  // Pinned: run directories record seeds, so the derivation must never change silently.
  EXPECT_EQ(derive_seed(1, Purpose::kWeights, 0), 0x5775264a9a7e1b09ull) << std::hex << derive_seed(1, Purpose::kWeights, 0);
}

}  // namespace
