// A tiny fork-join interface so that firmware_core can use both host cores for one training
// step without depending on threads: the controller (and the default) runs tasks in order on
// the calling thread; the host supplies a std::thread implementation
// (slowfeat/host/thread_pool.h). Work is split into a fixed number of tasks whose results are
// combined in a fixed order, so results depend on the task count, never on timing.
#pragma once

#include <cstdint>

namespace sf {
namespace nn {

class ParallelFor {
 public:
  using TaskFn = void (*)(void* context, uint32_t task);
  virtual ~ParallelFor() = default;
  // Number of tasks the caller should split its work into (1 = serial).
  virtual uint32_t workers() const = 0;
  // Runs fn(context, i) for i in [0, tasks) and returns when all have finished.
  virtual void run(TaskFn fn, void* context, uint32_t tasks) = 0;
};

class SerialFor final : public ParallelFor {
 public:
  uint32_t workers() const override { return 1; }
  void run(TaskFn fn, void* context, uint32_t tasks) override {
    if (fn == nullptr) return;
    for (uint32_t i = 0; i < tasks; ++i) fn(context, i);
  }
};

}  // namespace nn
}  // namespace sf
