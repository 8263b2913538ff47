// PyTorch interchange: state_dict .npy import (shape inferred), export, model files, errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "nn_test_util.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/cnn.h"

namespace {

std::string temp_dir(const char* name) {
  const std::string d = std::string(::testing::TempDir()) + "/slowfeat_net_io_" + name;
  sf::host::make_directories(d);
  return d;
}

TEST(NetIo, ImportsTheScriptsStateDict) {
  const sf::host::CnnModel m = sf::host::import_cnn_npy(sf::test::data_path("cnn/compact/weights"));
  const sf::nn::CnnShape s = sf::nn::kCompactCnn;
  EXPECT_EQ(m.shape.conv1, s.conv1);
  EXPECT_EQ(m.shape.in_size, 64u);
  EXPECT_EQ(m.shape.hidden, s.hidden);
  EXPECT_EQ(m.shape.extra, 0u);
  std::vector<float> mine(s.param_floats());
  sf::Pcg32 rng(1234);
  sf::nn::cnn_init_params(s, mine.data(), rng);
  ASSERT_EQ(m.params.size(), mine.size());
  EXPECT_EQ(0, std::memcmp(m.params.data(), mine.data(), mine.size() * sizeof(float)));
}

TEST(NetIo, ExportModelFileRoundTrip) {
  sf::host::CnnModel m;
  m.shape = sf::nn::with_extra(sf::nn::kCompactCnn, 3);
  m.params.assign(m.shape.param_floats(), 0.0f);
  sf::Pcg32 rng(8);
  sf::nn::cnn_init_params(m.shape, m.params.data(), rng);
  const std::string dir = temp_dir("roundtrip");
  sf::host::export_cnn_npy(dir, m);
  const sf::host::NpyArray w = sf::host::read_npy(dir + "/9.weight.npy");
  EXPECT_EQ(w.shape, (std::vector<size_t>{9, 67}));  // out x (hidden + k)
  const sf::host::NpyArray c = sf::host::read_npy(dir + "/2.weight.npy");
  EXPECT_EQ(c.shape, (std::vector<size_t>{16, 8, 3, 3}));  // OIHW
  const sf::host::CnnModel back = sf::host::import_cnn_npy(dir);
  EXPECT_EQ(back.shape.extra, 3u);
  EXPECT_EQ(back.params, m.params);
  sf::host::write_cnn_model(dir + "/m.sfb", m);
  EXPECT_EQ(sf::host::read_cnn_model(dir + "/m.sfb").params, m.params);
}

TEST(NetIo, ErrorsNameTheFile) {
  const std::string dir = temp_dir("bad");
  sf::host::CnnModel m;
  m.shape = sf::nn::kCompactCnn;
  m.params.assign(m.shape.param_floats(), 0.5f);
  sf::host::export_cnn_npy(dir, m);
  const float wrong[5] = {};
  sf::host::write_npy<float>(dir + "/4.bias.npy", {5}, wrong);  // conv3 has 16 channels
  try {
    sf::host::import_cnn_npy(dir);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("4.bias.npy"), std::string::npos) << e.what();
  }
  std::remove((dir + "/7.bias.npy").c_str());
  EXPECT_THROW(sf::host::import_cnn_npy(dir), std::runtime_error);
  sf::host::write_cnn_model(dir + "/m.sfb", m);
  std::vector<uint8_t> bytes = sf::host::read_file(dir + "/m.sfb");
  bytes[100] ^= 1;
  sf::host::write_file_atomic(dir + "/m.sfb", bytes.data(), bytes.size());
  try {
    sf::host::read_cnn_model(dir + "/m.sfb");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("m.sfb"), std::string::npos) << e.what();
  }
}

}  // namespace
