#include "slowfeat/host/thread_pool.h"

#include "slowfeat/core/fpu.h"

namespace sf {
namespace host {

ThreadPool::ThreadPool(uint32_t workers) : workers_(workers < 1 ? 1 : workers) {
  threads_.reserve(workers_ - 1);
  for (uint32_t i = 1; i < workers_; ++i) threads_.emplace_back([this, i] { loop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void ThreadPool::loop(uint32_t index) {
  // Workers compute like the caller: denormals flushed (Adam moments decay into them).
  sf::enable_flush_to_zero();
  uint64_t seen = 0;
  for (;;) {
    TaskFn fn;
    void* ctx;
    uint32_t tasks;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      fn = fn_;
      ctx = context_;
      tasks = tasks_;
    }
    for (uint32_t t = index; t < tasks; t += workers_) fn(ctx, t);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }
}

void ThreadPool::run(TaskFn fn, void* context, uint32_t tasks) {
  if (workers_ == 1 || tasks <= 1) {
    for (uint32_t t = 0; t < tasks; ++t) fn(context, t);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    context_ = context;
    tasks_ = tasks;
    pending_ = workers_ - 1;
    ++generation_;
  }
  start_.notify_all();
  for (uint32_t t = 0; t < tasks; t += workers_) fn(context, t);
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return pending_ == 0; });
}

}  // namespace host
}  // namespace sf
