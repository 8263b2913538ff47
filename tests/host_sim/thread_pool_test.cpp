// host::ThreadPool, the fork-join pool of a training step's tasks: every task runs exactly once
// per run(), what the tasks wrote is visible to the caller when run() returns, and many runs in
// a row (each a new generation the workers must see exactly once) neither lose nor repeat a
// task. Also run under ThreadSanitizer (preset host-tsan), which checks the happens-before
// edges these plain (non-atomic) writes rely on.
#include "slowfeat/host/thread_pool.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace {

struct Slots {
  std::vector<uint64_t> value;  // one slot per task, written by that task only
  uint64_t round = 0;           // written by the caller between runs, read by the tasks
};

void add_round(void* context, uint32_t task) {
  Slots* s = static_cast<Slots*>(context);
  s->value[task] += s->round * 1000 + task;
}

TEST(ThreadPool, EveryTaskRunsOnceAndItsWritesAreVisible) {
  for (uint32_t workers : {1u, 2u, 3u}) {
    sf::host::ThreadPool pool(workers);
    EXPECT_EQ(pool.workers(), workers);
    for (uint32_t tasks : {0u, 1u, 2u, 3u, 7u}) {
      Slots s;
      s.value.assign(tasks, 0);
      uint64_t want_sum_round = 0;
      for (uint64_t round = 1; round <= 200; ++round) {
        s.round = round;  // the caller's write before run() must be seen by every task
        pool.run(&add_round, &s, tasks);
        want_sum_round += round;
      }
      for (uint32_t t = 0; t < tasks; ++t)
        ASSERT_EQ(s.value[t], want_sum_round * 1000 + 200ull * t) << workers << " workers, " << tasks << " tasks, task " << t;
    }
  }
}

TEST(ThreadPool, ZeroWorkersMeansOneAndAnIdlePoolShutsDown) {
  sf::host::ThreadPool serial(0);
  EXPECT_EQ(serial.workers(), 1u);
  Slots s;
  s.value.assign(4, 0);
  s.round = 1;
  serial.run(&add_round, &s, 4);
  EXPECT_EQ(s.value[3], 1003u);
  // Created and destroyed without ever running: the workers must wake up and leave.
  for (int i = 0; i < 20; ++i) sf::host::ThreadPool idle(2);
}

}  // namespace
