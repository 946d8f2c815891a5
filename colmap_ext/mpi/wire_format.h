// The one wire format of our MPI jobs (mpi_jobs.h carries the bytes): values
// in the sender's byte order, as every rank of a job runs the same binary on
// the same kind of node; a reader that runs past the end, or finds a count
// larger than what is left, throws std::runtime_error.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "feature/types.h"

namespace colmap_ext {

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutMatches(const colmap::FeatureMatches& matches) {
    Put<uint32_t>(static_cast<uint32_t>(matches.size()));
    for (const auto& m : matches) {
      Put<uint32_t>(m.point2D_idx1);
      Put<uint32_t>(m.point2D_idx2);
    }
  }
  // Bytes as they are (their reader knows their length).
  void PutBytes(const std::string& bytes) { bytes_ += bytes; }
  void PutString(const std::string& text) {
    Put<uint32_t>(static_cast<uint32_t>(text.size()));
    bytes_ += text;
  }
  template <typename Matrix>
  void PutMatrix(const Matrix& matrix) {
    for (int i = 0; i < matrix.size(); ++i) Put<double>(matrix.data()[i]);
  }
  std::string Bytes() && { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (offset_ + sizeof(T) > bytes_.size()) {
      throw std::runtime_error("a truncated message from an MPI rank");
    }
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  colmap::FeatureMatches GetMatches() {
    const uint32_t n = Get<uint32_t>();
    if (n > (bytes_.size() - offset_) / 8) {
      throw std::runtime_error("a malformed matching result from an MPI rank");
    }
    colmap::FeatureMatches matches(n);
    for (auto& m : matches) {
      m.point2D_idx1 = Get<uint32_t>();
      m.point2D_idx2 = Get<uint32_t>();
    }
    return matches;
  }
  std::string GetString() {
    const uint32_t n = Get<uint32_t>();
    if (n > bytes_.size() - offset_) {
      throw std::runtime_error("a malformed message from an MPI rank");
    }
    offset_ += n;
    return bytes_.substr(offset_ - n, n);
  }
  template <typename Matrix>
  void GetMatrix(Matrix* matrix) {
    for (int i = 0; i < matrix->size(); ++i) matrix->data()[i] = Get<double>();
  }
  bool AtEnd() const { return offset_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  size_t offset_ = 0;
};

}  // namespace colmap_ext
