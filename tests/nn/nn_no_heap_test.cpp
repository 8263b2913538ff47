// Heap policy of the network and the learner: after init, forward, backward, Adam, the
// agent's act/observe/train step and a checkpoint save make no allocation, on the paper
// network at batch 32 (whose GEMM panels exceed Eigen's 128 KiB stack limit, the case where
// Eigen's own product operator would allocate) and with the two-thread split.
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.h"
#include "corridor.h"
#include "nn_test_util.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/optim.h"
#include "slowfeat/rl/dqn.h"

namespace {

using sf::nn::CnnShape;

TEST(NnNoHeap, PaperForwardBackwardAdam) {
  const CnnShape s = sf::nn::kPaperCnn;
  const uint32_t n = 32;
  sf::test::OwnedArena mem(sf::nn::CnnWorkspace::arena_bytes(s, n, true) + sf::nn::CnnWorkspace::arena_bytes(s, 1, false));
  sf::nn::CnnWorkspace learn, act;
  ASSERT_TRUE(learn.init(s, n, true, mem.arena).is_ok());
  ASSERT_TRUE(act.init(s, 1, false, mem.arena).is_ok());
  std::vector<float> params(s.param_floats()), grads(s.param_floats()), m(s.param_floats(), 0.0f),
      v(s.param_floats(), 0.0f);
  sf::Pcg32 rng(1);
  sf::nn::cnn_init_params(s, params.data(), rng);
  std::vector<uint8_t> frames(static_cast<size_t>(n) * s.frame_bytes());
  for (uint8_t& b : frames) b = static_cast<uint8_t>(rng.next_u32());
  std::vector<const uint8_t*> ptrs(n);
  for (uint32_t i = 0; i < n; ++i) ptrs[i] = frames.data() + static_cast<size_t>(i) * s.frame_bytes();

  sf::test::AllocationScope scope;
  for (int rep = 0; rep < 2; ++rep) {
    sf::nn::cnn_load_frames(s, ptrs.data(), n, learn.x0);
    sf::nn::cnn_forward(s, params.data(), n, nullptr, learn);
    for (size_t i = 0; i < static_cast<size_t>(n) * s.actions; ++i) learn.dq[i] = learn.q[i] * 0.01f;
    sf::nn::cnn_backward(s, params.data(), n, learn, grads.data());
    const float scale = sf::nn::clip_scale(sf::nn::grad_norm_f32(grads.data(), grads.size()), 10.0f);
    sf::nn::adam_f32_step(sf::nn::AdamConfig{}, static_cast<uint64_t>(rep + 1), scale, params.data(), grads.data(),
                          m.data(), v.data(), params.size());
    sf::nn::cnn_load_frames(s, ptrs.data(), 1, act.x0);
    sf::nn::cnn_forward(s, params.data(), 1, nullptr, act);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(NnNoHeap, AgentStepsAndSaves) {
  for (uint32_t tasks : {1u, 2u}) {
    const CnnShape s{3, 64, 4, 8, 8, 32, 4, 9};  // small: this test is about the heap, not capacity
    sf::rl::DqnConfig c;
    c.replay_capacity = 256;
    c.learning_starts = 40;
    c.train_every = 2;
    c.target_update_every = 25;
    c.double_dqn = true;
    c.n_step = 3;
    c.epsilon_decay_steps = 100;
    c.tasks = tasks;
    sf::host::ThreadPool pool(tasks);
    sf::test::OwnedArena mem(sf::rl::DqnAgent::arena_bytes(s, c));
    sf::rl::DqnAgent agent;
    sf::Pcg32 init(2), rng(3), env_rng(4);
    ASSERT_TRUE(agent.init(s, c, mem.arena, init, rng, &pool).is_ok());
    std::vector<uint8_t> blob(sf::rl::DqnAgent::state_blob_bytes(s, c, true));
    sf::test::Corridor env;
    float feats[4] = {0.1f, -0.2f, 0.3f, 0.0f};

    sf::test::AllocationScope scope;
    bool in_ep = false;
    for (int i = 0; i < 120; ++i) {
      if (!in_ep) {
        env.reset(env_rng);
        agent.begin_episode(env.frame(), feats);
        in_ep = true;
      }
      const uint32_t a = agent.act(env.frame(), feats);
      bool term, trunc;
      const float r = env.step(a, term, trunc);
      feats[3] = r;
      agent.observe(a, r, env.frame(), feats, term);
      in_ep = !(term || trunc);
    }
    (void)agent.train_step();
    const sf::Result<size_t> saved = agent.save(sf::Span<uint8_t>(blob.data(), blob.size()), true);
    EXPECT_EQ(scope.allocations(), 0u) << "tasks " << tasks;
    EXPECT_TRUE(saved.is_ok());
    EXPECT_GT(agent.grad_steps(), 30u);
  }
}

}  // namespace
