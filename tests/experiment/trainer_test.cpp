// The training stage: a run stopped and resumed equals an uninterrupted one bit for bit, a
// torn resume state falls back to the previous one, a run directory with another
// configuration is refused.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "slowfeat/experiment/trainer.h"
#include "slowfeat/host/files.h"

namespace fs = std::filesystem;
using namespace sf::experiment;

namespace {

std::string fresh_dir(const std::string& name) {
  const std::string d = testing::TempDir() + "/slowfeat_trainer_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(d);
  return d;
}

// A tiny but complete configuration: compact network, small replay, short episodes budget.
TrainConfig tiny(uint32_t episodes) {
  TrainConfig c;
  c.network = "compact";
  c.episodes = episodes;
  c.configs = 3;
  c.checkpoint_every = 4;
  c.resume_every = 3;
  c.dqn.replay_capacity = 3000;
  c.dqn.learning_starts = 200;
  c.evaluation.validation_configs = 2;
  c.evaluation.test_configs = 2;
  return c;
}

std::vector<std::string> log_without_wall(const std::string& path) {
  std::vector<std::string> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) rows.push_back(line.substr(0, line.rfind(',')));
  return rows;
}

// Stops the trainer once `episodes` log rows exist (a watcher thread plays the signal).
struct StopAfter {
  StopAfter(const std::string& log, size_t episodes) : thread([this, log, episodes] {
      while (!done.load()) {
        if (log_without_wall(log).size() > episodes) flag.store(2);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    }) {}
  ~StopAfter() {
    done.store(true);
    thread.join();
  }
  std::atomic<int> flag{0};
  std::atomic<bool> done{false};
  std::thread thread;
};

TEST(Trainer, StopAndResumeEqualsAnUninterruptedRun) {
  const TrainConfig c = tiny(8);
  const std::string a = fresh_dir("a"), b = fresh_dir("b");
  {
    RunDir dir(a);
    const TrainOutcome r = train(c, dir, {});
    EXPECT_TRUE(r.completed);
    EXPECT_EQ(r.episodes_done, 8u);
  }
  uint32_t stopped_at = 0;
  {
    RunDir dir(b);
    StopAfter stop(b + "/episodes.csv", 4);
    TrainHooks hooks;
    hooks.stop = &stop.flag;
    const TrainOutcome r = train(c, dir, hooks);
    EXPECT_TRUE(r.interrupted);
    EXPECT_FALSE(r.completed);
    stopped_at = r.episodes_done;
    EXPECT_GE(stopped_at, 4u);
    EXPECT_LT(stopped_at, 8u);
    EXPECT_TRUE(fs::exists(b + "/" + RunDir::resume_name(stopped_at)));
  }
  {
    RunDir dir(b);
    std::vector<std::string> messages;
    TrainHooks hooks;
    hooks.log = [&](const std::string& m) { messages.push_back(m); };
    const TrainOutcome r = train(c, dir, hooks);
    EXPECT_TRUE(r.completed);
    EXPECT_EQ(r.resumed_from, stopped_at);
    ASSERT_FALSE(messages.empty());
    EXPECT_NE(messages[0].find("resuming"), std::string::npos);
  }
  for (uint32_t ep : {4u, 8u}) {
    const auto x = sf::host::read_file(a + "/" + RunDir::checkpoint_name(ep));
    const auto y = sf::host::read_file(b + "/" + RunDir::checkpoint_name(ep));
    EXPECT_EQ(x, y) << "checkpoint " << ep;
  }
  EXPECT_EQ(log_without_wall(a + "/episodes.csv"), log_without_wall(b + "/episodes.csv"));
  EXPECT_EQ(log_without_wall(a + "/episodes.csv").size(), 9u);  // header + 8 episodes
  // Completed: the resume states are gone; running again does nothing.
  EXPECT_TRUE(RunDir(a).resume_states().empty());
  RunDir again(a);
  EXPECT_TRUE(train(c, again, {}).already_complete);
}

TEST(Trainer, ACorruptResumeStateFallsBackToThePreviousOne) {
  TrainConfig c = tiny(8);
  c.resume_every = 2;
  const std::string a = fresh_dir("ref"), b = fresh_dir("torn");
  {
    RunDir dir(a);
    train(c, dir, {});
  }
  {
    RunDir dir(b);
    StopAfter stop(b + "/episodes.csv", 5);
    TrainHooks hooks;
    hooks.stop = &stop.flag;
    train(c, dir, hooks);
  }
  const std::vector<CheckpointFile> states = RunDir(b).resume_states();
  ASSERT_EQ(states.size(), 2u);
  {
    // Tear the newest state (as a crash in the middle of a write without rename would not,
    // but a disk error could): flip a byte.
    std::fstream f(states[1].path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(1000);
    f.put('\x55');
  }
  RunDir dir(b);
  std::vector<std::string> messages;
  TrainHooks hooks;
  hooks.log = [&](const std::string& m) { messages.push_back(m); };
  const TrainOutcome r = train(c, dir, hooks);
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.resumed_from, states[0].episode);
  ASSERT_GE(messages.size(), 2u);
  EXPECT_NE(messages[0].find("unusable"), std::string::npos) << messages[0];
  EXPECT_EQ(sf::host::read_file(a + "/" + RunDir::checkpoint_name(8)), sf::host::read_file(b + "/" + RunDir::checkpoint_name(8)));
}

TEST(Trainer, RefusesARunDirectoryWithAnotherConfiguration) {
  const std::string d = fresh_dir("other");
  {
    RunDir dir(d);
    train(tiny(2), dir, {});
  }
  TrainConfig other = tiny(2);
  other.seed = 5;
  other.dqn.double_dqn = false;
  RunDir dir(d);
  try {
    train(other, dir, {});
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("seed: 1 -> 5"), std::string::npos) << m;
    EXPECT_NE(m.find("dqn.double_dqn: true -> false"), std::string::npos) << m;
    EXPECT_NE(m.find("new --out directory"), std::string::npos) << m;
  }
}

}  // namespace
