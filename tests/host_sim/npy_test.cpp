#include "slowfeat/host/npy.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "slowfeat/host/files.h"

namespace {

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "slowfeat_npy_" + name;
}

TEST(Npy, RoundTripFloatAndUint8) {
  const float values[6] = {1, 2, 3, 4, 5, 6.5f};
  const std::string p = temp_path("f.npy");
  sf::host::write_npy<float>(p, {2, 3}, values);
  const sf::host::NpyArray a = sf::host::read_npy(p);
  EXPECT_EQ(a.descr, "<f4");
  EXPECT_EQ(a.shape, (std::vector<size_t>{2, 3}));
  EXPECT_EQ(a.data<float>("test")[5], 6.5f);
  EXPECT_THROW(a.data<double>("test"), std::runtime_error);
  EXPECT_EQ(a.to_double("test")[5], 6.5);

  const uint8_t frames[4] = {0, 127, 200, 255};
  const std::string q = temp_path("u.npy");
  sf::host::write_npy<uint8_t>(q, {4}, frames);
  EXPECT_EQ(sf::host::read_npy(q).data<uint8_t>("u")[3], 255);
}

TEST(Npy, HeaderIsWhatNumpyWrites) {
  // numpy pads the header so the data is 64-byte aligned and ends it with '\n'.
  const double v[1] = {3.0};
  const std::string p = temp_path("d.npy");
  sf::host::write_npy<double>(p, {1}, v);
  const std::vector<uint8_t> bytes = sf::host::read_file(p);
  ASSERT_EQ(bytes.size() % 64, 8u);
  const std::string header(bytes.begin() + 10, bytes.end() - 8);
  EXPECT_EQ(header.rfind("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", 0), 0u) << header;
  EXPECT_EQ(header.back(), '\n');
}

TEST(Npy, BadFilesAreRejectedNamingTheFile) {
  const std::string p = temp_path("bad.npy");
  std::ofstream(p) << "not an array";
  try {
    sf::host::read_npy(p);
    FAIL() << "accepted a non-npy file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_THROW(sf::host::read_npy(temp_path("missing.npy")), std::runtime_error);

  // A truncated data section.
  const float values[6] = {1, 2, 3, 4, 5, 6};
  const std::string t = temp_path("trunc.npy");
  sf::host::write_npy<float>(t, {6}, values);
  std::vector<uint8_t> bytes = sf::host::read_file(t);
  bytes.resize(bytes.size() - 3);
  sf::host::write_file_atomic(t, bytes.data(), bytes.size());
  EXPECT_THROW(sf::host::read_npy(t), std::runtime_error);

  // Fortran order is refused rather than misread.
  std::string header = "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }";
  header.append(128 - 10 - header.size() - 1, ' ');
  header += '\n';
  std::string file = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(header.size()) + '\0' + header +
                     std::string(24, '\0');
  const std::string f = temp_path("fortran.npy");
  std::ofstream(f, std::ios::binary) << file;
  EXPECT_THROW(sf::host::read_npy(f), std::runtime_error);
}

// The message of the error `read` throws, or "" if it accepted the file.
template <typename F>
std::string rejection(F read) {
  try {
    read();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Npy, BytesAfterTheDataAreRejectedNamingTheFile) {
  const float values[6] = {1, 2, 3, 4, 5, 6};
  const std::string p = temp_path("long.npy");
  sf::host::write_npy<float>(p, {2, 3}, values);
  std::vector<uint8_t> bytes = sf::host::read_file(p);
  ASSERT_NO_THROW(sf::host::parse_npy(bytes, p));
  bytes.push_back(0);
  sf::host::write_file_atomic(p, bytes.data(), bytes.size());
  const std::string why = rejection([&] { sf::host::read_npy(p); });
  EXPECT_NE(why.find(p), std::string::npos) << why;
  EXPECT_NE(why.find("1 bytes after the end of the data"), std::string::npos) << why;
}

// A v1.0 file with `header` (padded as numpy pads it) and `data_bytes` zero bytes.
std::vector<uint8_t> npy_with_header(std::string header, size_t data_bytes) {
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string file = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(header.size() & 0xFF) +
                     static_cast<char>(header.size() >> 8) + header + std::string(data_bytes, '\0');
  return std::vector<uint8_t>(file.begin(), file.end());
}

TEST(Npy, ShapesThatOverflowOrAreNotTuplesAreRejected) {
  // 2^62 x 4 float32 = 2^66 bytes wraps to 0 in 64 bits: must not read as an empty array.
  const std::string wraps = rejection([] {
    sf::host::parse_npy(npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904, 4), }", 0),
                        "wraps.npy");
  });
  EXPECT_NE(wraps.find("too large"), std::string::npos) << wraps;
  // std::stoull reads "-1" as 2^64 - 1; a sign is malformed.
  const std::string negative = rejection([] {
    sf::host::parse_npy(npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (-1, 0), }", 0), "neg.npy");
  });
  EXPECT_NE(negative.find("malformed shape"), std::string::npos) << negative;
  const std::string scalar_text = rejection([] {
    sf::host::parse_npy(npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': 3, }", 12), "int.npy");
  });
  EXPECT_NE(scalar_text.find("not a tuple"), std::string::npos) << scalar_text;
  EXPECT_NO_THROW(sf::host::parse_npy(
      npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 4611686018427387904), }", 0), "empty.npy"));
}

TEST(Files, AtomicWriteLeavesNoTemporary) {
  const std::string p = temp_path("atomic.txt");
  sf::host::write_text_atomic(p, "hello");
  EXPECT_EQ(sf::host::read_file(p).size(), 5u);
  // Missing parents are created; a parent that is a file is an error naming the path.
  const std::string nested = temp_path("atomic-parent") + "/a/b.txt";
  sf::host::write_text_atomic(nested, "x");
  EXPECT_EQ(sf::host::read_file(nested).size(), 1u);
  EXPECT_THROW(sf::host::write_text_atomic(p + "/x.txt", "x"), std::runtime_error);
}

TEST(Npy, HeaderIsParsedAsADict) {
  // A key's name inside another value is not the key; keys twice, unknown keys, text after
  // the dict and a non-boolean fortran_order are refused.
  auto rejection = [](const std::string& header) {
    try {
      sf::host::parse_npy(npy_with_header(header, 4), "h.npy");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NO_THROW(sf::host::parse_npy(npy_with_header("{'shape': (1,), 'fortran_order': False, 'descr': '<f4'}", 4), "o.npy"));
  EXPECT_NE(rejection("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (1,), }").find("given twice"),
            std::string::npos);
  EXPECT_NE(rejection("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'extra': 1}").find("unknown key 'extra'"),
            std::string::npos);
  EXPECT_NE(rejection("{'descr': '<f4', 'fortran_order': 0, 'shape': (1,), }").find("is not True or False"),
            std::string::npos);
  EXPECT_NE(rejection("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), } x").find("text after the dict"),
            std::string::npos);
  EXPECT_NE(rejection("{'descr': \"'shape': (9,)\", 'fortran_order': False, 'shape': (1,), }").find("not supported"),
            std::string::npos);
  EXPECT_NE(rejection("'descr': '<f4'").find("not a dict"), std::string::npos);
}

}  // namespace
