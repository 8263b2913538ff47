// Host implementation of sf::nn::ParallelFor: worker threads created once (at construction),
// then each run() hands task i to worker i % workers and waits for all of them. Task 0 runs
// on the calling thread. No allocation happens in run(), so a training step stays heap-free.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "slowfeat/nn/parallel.h"

namespace sf {
namespace host {

class ThreadPool final : public nn::ParallelFor {
 public:
  explicit ThreadPool(uint32_t workers);
  ~ThreadPool() override;
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  uint32_t workers() const override { return workers_; }
  void run(TaskFn fn, void* context, uint32_t tasks) override;

 private:
  void loop(uint32_t index);

  uint32_t workers_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  TaskFn fn_ = nullptr;
  void* context_ = nullptr;
  uint32_t tasks_ = 0;
  uint64_t generation_ = 0;
  uint32_t pending_ = 0;
  bool stop_ = false;
};

}  // namespace host
}  // namespace sf
