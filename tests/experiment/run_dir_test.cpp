// experiment::RunDir's refusal of someone else's directory: what counts as "holds files"
// (a stage killed before its first run.json leaves only a lock and the temporary file of an
// atomic write, and must be able to start again in the same directory).
#include "slowfeat/experiment/run_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "slowfeat/host/files.h"

namespace {

namespace fs = std::filesystem;
using sf::experiment::RunDir;

std::string fresh_dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "slowfeat_run_dir_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void touch(const std::string& path) { std::ofstream(path) << "x"; }

TEST(RunDir, AtomicWriteLeftoversAreRecognisedByName) {
  EXPECT_TRUE(sf::host::is_atomic_write_leftover("run.json.tmp-5803"));
  EXPECT_TRUE(sf::host::is_atomic_write_leftover("projection.sfb.tmp-1"));
  EXPECT_FALSE(sf::host::is_atomic_write_leftover("run.json"));
  EXPECT_FALSE(sf::host::is_atomic_write_leftover("run.json.tmp-"));
  EXPECT_FALSE(sf::host::is_atomic_write_leftover("run.json.tmp-12a"));
  EXPECT_FALSE(sf::host::is_atomic_write_leftover(".tmp-12"));
  EXPECT_FALSE(sf::host::is_atomic_write_leftover("data.csv"));
}

TEST(RunDir, MissingEmptyOrInterruptedDirectoriesAreOurs) {
  EXPECT_NO_THROW(RunDir(fresh_dir("missing") + "/not_there").refuse_if_foreign());
  const std::string empty = fresh_dir("empty");
  EXPECT_NO_THROW(RunDir(empty).refuse_if_foreign());
  const std::string killed = fresh_dir("killed");
  touch(killed + "/.lock");
  touch(killed + "/run.json.tmp-5803");
  EXPECT_NO_THROW(RunDir(killed).refuse_if_foreign());
}

TEST(RunDir, ADirectoryWithDataAndNoManifestIsRefusedByName) {
  const std::string other = fresh_dir("other");
  touch(other + "/.lock");
  touch(other + "/notes.txt");
  try {
    RunDir(other).refuse_if_foreign();
    FAIL() << "a directory holding notes.txt and no run.json was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(other), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("holds no run.json"), std::string::npos) << e.what();
  }
  touch(other + "/run.json");
  EXPECT_NO_THROW(RunDir(other).refuse_if_foreign());
}

}  // namespace
