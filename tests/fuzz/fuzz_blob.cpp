// libFuzzer target: the slowfeat blob reader (firmware_core/core/blob.h) and the readers of
// our formats built on it: feature projections (`features apply --projection`, transfer) and
// model blobs / learner checkpoints (`net forward --weights`, source networks).
//
// Each input is read twice: as it is (magic, version, sizes and CRC all under the fuzzer's
// control) and with its total-size field and CRC-32 recomputed, so that mutations reach the
// record walk and the readers behind it instead of dying at the checksum.
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_check.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/host/feature_fit.h"
#include "slowfeat/host/net_io.h"

namespace {

const char* const kName = "fuzz-input.sfb";

void read_blob(const uint8_t* data, size_t size) {
  const sf::Result<sf::BlobReader> r = sf::BlobReader::open(sf::Span<const uint8_t>(data, size), nullptr);
  if (!r.is_ok()) {
    if (r.status().code() == sf::StatusCode::kOk || r.status().message()[0] == '\0')
      sf::fuzz::fail("blob rejected without a status code and message");
  } else {
    // An accepted blob: every record lies inside the input, and reading it back through
    // find() and read() gives the same bytes (ASan checks each byte touched is ours).
    const sf::BlobReader& b = r.value();
    for (uint32_t i = 0; i < b.record_count(); ++i) {
      const sf::BlobTensor t = b.record(i);
      if (t.data < data || t.data + t.data_bytes > data + size) sf::fuzz::fail("record outside the input");
      if (t.shape.size() * sf::dtype_size(t.dtype) != t.data_bytes) sf::fuzz::fail("record shape and size disagree");
      const sf::Result<sf::BlobTensor> found = b.find(t.name);
      if (!found.is_ok()) sf::fuzz::fail("find() misses a record the walk saw");
      const sf::BlobTensor& first = found.value();
      if (first.data != t.data) sf::fuzz::fail("two records of one name accepted");
      std::vector<uint8_t> copy(first.data_bytes);
      if (b.read(first.name, first.dtype, first.shape, copy.data()).is_ok() && first.data_bytes != 0 &&
          std::memcmp(copy.data(), first.data, first.data_bytes) != 0)
        sf::fuzz::fail("read() copied other bytes than the record holds");
    }
  }
  sf::fuzz::accepted([&] { (void)sf::host::projection_from_blob(data, size, kName); }, kName);
  sf::fuzz::accepted([&] { (void)sf::host::cnn_model_from_blob(data, size, kName); }, kName);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  read_blob(data, size);
  if (size >= sf::kBlobHeaderBytes + sf::kBlobTrailerBytes && std::memcmp(data, "SFBL", 4) == 0) {
    std::vector<uint8_t> sealed(data, data + size);
    const uint32_t total = static_cast<uint32_t>(size);
    std::memcpy(sealed.data() + 28, &total, 4);
    const uint32_t crc = sf::crc32(sealed.data(), size - 4);
    std::memcpy(sealed.data() + size - 4, &crc, 4);
    read_blob(sealed.data(), sealed.size());
  }
  return 0;
}
