// Numerical faults during training: finite checks of the learner's tensors, named so that a
// failed run says where it went wrong, and the one fault-injection switch the tests use to
// prove the checks fire.
//
// What the trainer checks, and how often (cheap against a gradient step):
//   loss and gradient norm   every gradient step (two floats);
//   transferred features     every environment step (k floats, the frozen source's output);
//   online weights           at the end of every episode, tensor by tensor (one integer pass
//                            over the parameter block: 2.1 M floats for the paper's network,
//                            against the ~50 gradient steps of an episode), so no checkpoint
//                            or state ever stores a NaN;
//   activations              at the end of every episode: the Q-values of a forward pass of
//                            the episode's last frame (a non-finite hidden unit reaches them;
//                            one batch-1 forward, 0.21 ms, docs/experiment.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "slowfeat/nn/cnn_shape.h"

namespace sf {
namespace experiment {

struct NonFinite {
  std::string tensor;  // e.g. "online network tensor 7.weight", "Q-values"
  size_t index;        // first non-finite element (kScalar: the tensor is one number)
  bool nan;            // NaN (else +-infinity)
  static constexpr size_t kScalar = static_cast<size_t>(-1);
  std::string describe() const;  // "the online network tensor 7.weight[0] is NaN", "the loss is infinite"
};

// First non-finite element of v[0..n), if any.
std::optional<NonFinite> first_non_finite(const char* tensor, const float* v, size_t n);
// First non-finite parameter of a network's parameter block, named by its state_dict tensor.
std::optional<NonFinite> first_non_finite_param(const char* network, const nn::CnnShape& shape, const float* params);

// Test-only fault injection: SLOWFEAT_TEST_INJECT_NAN=EPISODE[@PATH_PART] makes the trainer
// write a NaN into the online network's weights (7.weight[0], the last hidden layer's) at the
// end of episode EPISODE, in run directories whose path contains PATH_PART (all if omitted).
// It exists so that a test can prove, from outside the program, that a fault stops the job
// with a diagnostic and that a grid keeps its other jobs running. Safe to ship: nothing
// happens unless the variable is set, a malformed value is refused, and when it applies the
// trainer says so on its log before the first episode.
struct NanInjection {
  uint32_t episode = 0;  // 0: inactive
  std::string path_part;
  static NanInjection from_environment();  // throws on a malformed value (naming it)
  bool applies_to(const std::string& run_dir) const {
    return episode > 0 && run_dir.find(path_part) != std::string::npos;
  }
};

}  // namespace experiment
}  // namespace sf
