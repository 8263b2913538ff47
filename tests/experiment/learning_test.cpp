// The trainer learns a small version of the real task far above the random policy (Release
// builds only: under the sanitizers the same code paths run in trainer_test, and the learning
// itself would take minutes).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/evaluator.h"
#include "slowfeat/experiment/trainer.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/config_files.h"

using namespace sf::experiment;

namespace {

// The small real task: 4 fixed primary configurations (2 blocked, 2 free), the compact
// network; after training the greedy policy covers far more of the path on them than the
// random policy does.
TEST(Trainer, LearnsAFewConfigurationsFarAboveTheRandomPolicy) {
  sf::enable_flush_to_zero();
  TrainConfig c;
  c.network = "compact";
  c.configs = 4;
  c.episodes = 120;
  c.checkpoint_every = 120;
  c.resume_every = 1000;
  c.seed = 3;
  c.dqn.replay_capacity = 20000;
  // Pinned (not the study's defaults): a run of ~10k steps needs frequent target copies.
  c.dqn.target_update_every = 1000;
  c.dqn.double_dqn = false;
  c.dqn.n_step = 1;
  c.evaluation.validation_configs = 2;
  c.evaluation.test_configs = 2;
  const std::string d = testing::TempDir() + "/slowfeat_learn_" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  RunDir dir(d);
  const TrainOutcome r = train(c, dir, {});
  ASSERT_TRUE(r.completed);
  sf::sim::Task task;
  const std::vector<sf::sim::Config> configs = sf::sim::load_configs(d + "/configs/train.json", &task);
  sf::host::CnnModel m = sf::host::read_cnn_model(d + "/" + RunDir::checkpoint_name(c.episodes));
  QNetworkPolicy learned(m.shape, m.params, 4);
  RandomPolicy random;
  double got = 0.0, baseline = 0.0;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    got += summarize(run_result(learned, configs, seed, 0.05f), seed).path_pct[0] / 3;
    baseline += summarize(run_result(random, configs, seed, 0.05f), seed).path_pct[0] / 3;
  }
  std::printf("learned %.1f%% of the path vs random %.1f%% (%llu env steps, %.1f s)\n", got, baseline,
              static_cast<unsigned long long>(r.env_steps), r.wall_s);
  EXPECT_GT(got, baseline + 40.0);
}

}  // namespace
