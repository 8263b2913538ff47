// Moving the Q-network between PyTorch and slowfeat: one .npy per tensor named as PyTorch's
// state_dict of the equivalent nn.Sequential names it ("0.weight" ... "9.bias", OIHW conv
// weights, out x in linear weights; see docs/network.md), and the model blob (kind
// "cnn-model": a "shape" record plus the ten tensors under the same names). Host code:
// errors are std::runtime_error naming the file and the problem.
#pragma once

#include <string>
#include <vector>

#include "slowfeat/nn/cnn_shape.h"

namespace sf {
namespace host {

struct CnnModel {
  nn::CnnShape shape{};
  std::vector<float> params;  // shape.param_floats(), layout of cnn_shape.h
};

// Reads DIR/<name>.npy for the ten tensors; the shape is inferred from them (and checked for
// consistency: every tensor must have exactly the shape the inferred network needs).
CnnModel import_cnn_npy(const std::string& dir);
// Writes DIR/<name>.npy (creating DIR).
void export_cnn_npy(const std::string& dir, const CnnModel& model);

// Model blob: write (atomically) and read. read_cnn_model also accepts a learner checkpoint
// ("dqn-learner") and returns its online network.
void write_cnn_model(const std::string& path, const CnnModel& model);
CnnModel read_cnn_model(const std::string& path);
// Either form: a directory holding 0.weight.npy is read as .npy tensors, anything else as a
// model blob or learner checkpoint.
CnnModel load_cnn_weights(const std::string& path);

}  // namespace host
}  // namespace sf
