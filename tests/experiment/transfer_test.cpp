// What a transfer run pins its frozen source by: a content id that tells two models of one
// shape apart (the CRC-32 of a whole blob cannot: each blob ends with its own CRC-32), a
// replaced source refused, and run.json files written with the old CRC-32 still read and
// checked as they were.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "slowfeat/core/rng.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/nn/cnn.h"

namespace fs = std::filesystem;
using namespace sf;

namespace {

std::string fresh_dir(const std::string& name) {
  const std::string d = testing::TempDir() + "/slowfeat_transfer_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(d);
  host::make_directories(d);
  return d;
}

void write_model(const std::string& path, uint64_t seed) {
  host::CnnModel m;
  m.shape = nn::kCompactCnn;
  m.params.assign(m.shape.param_floats(), 0.0f);
  Pcg32 rng(seed);
  nn::cnn_init_params(m.shape, m.params.data(), rng);
  host::write_cnn_model(path, m);
}

TEST(Transfer, TwoModelsOfOneShapeHaveTheSameCrcButNotTheSameContentId) {
  const std::string d = fresh_dir("ids");
  write_model(d + "/a.sfb", 1);
  write_model(d + "/b.sfb", 2);
  // Why the CRC-32 is no identity: the same constant for both (and for every valid blob).
  EXPECT_EQ(host::file_crc32(d + "/a.sfb"), host::file_crc32(d + "/b.sfb"));
  EXPECT_NE(host::file_content_id(d + "/a.sfb"), host::file_content_id(d + "/b.sfb"));
  EXPECT_EQ(host::file_content_id(d + "/a.sfb"), host::content_id(host::read_file(d + "/a.sfb")));
  // A state_dict directory: its files' bytes in name order, so a changed tensor shows.
  host::export_cnn_npy(d + "/npy", host::read_cnn_model(d + "/a.sfb"));
  const uint32_t before = host::file_content_id(d + "/npy");
  host::export_cnn_npy(d + "/npy", host::read_cnn_model(d + "/b.sfb"));
  EXPECT_NE(before, host::file_content_id(d + "/npy"));
}

TEST(Transfer, ASourceReplacedByAnotherModelOfTheSameShapeIsRefused) {
  const std::string d = fresh_dir("replaced");
  write_model(d + "/source.sfb", 1);
  write_model(d + "/other.sfb", 2);
  experiment::TransferSettings s;
  s.mode = "full";
  s.source = d + "/source.sfb";
  const experiment::TransferInputs t = experiment::resolve_transfer(s);
  EXPECT_EQ(t.source_id, host::file_content_id(s.source));
  const nlohmann::json j = experiment::to_json(t);
  EXPECT_TRUE(j.contains("source_id"));
  EXPECT_FALSE(j.contains("source_crc"));
  const experiment::TransferInputs back = experiment::transfer_inputs_from_json(j);
  EXPECT_NO_THROW(experiment::check_unchanged(back, "run"));
  fs::copy_file(d + "/other.sfb", s.source, fs::copy_options::overwrite_existing);
  try {
    experiment::check_unchanged(back, "run");
    FAIL() << "a replaced source model was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("source model " + s.source + " changed since this run started"),
              std::string::npos)
        << e.what();
  }
}

TEST(Transfer, ARunJsonWithTheOldCrcIsReadCheckedByItAndWrittenBackAsItWas) {
  const std::string d = fresh_dir("legacy");
  write_model(d + "/source.sfb", 1);
  const std::string src = d + "/source.sfb";
  const nlohmann::json old = {{"mode", "full"}, {"source_model", src}, {"source_crc", host::file_crc32(src)},
                              {"projection", ""}, {"projection_crc", 0}, {"k", 64}};
  const experiment::TransferInputs t = experiment::transfer_inputs_from_json(old);
  EXPECT_TRUE(t.by_crc32);
  EXPECT_NO_THROW(experiment::check_unchanged(t, "run"));
  EXPECT_EQ(experiment::to_json(t), old);  // a resumed old run keeps the manifest it had
  fs::remove(src);
  EXPECT_THROW(experiment::check_unchanged(t, "run"), std::runtime_error);  // a missing source still is
}

}  // namespace
