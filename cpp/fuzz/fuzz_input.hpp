// Reads a fuzzer's bytes as typed values, front to back; past the end every value is zero.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace cad::fuzz {

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  template <typename T>
  T take() {
    T value{};
    if (pos_ + sizeof(T) <= size_) std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  // What is left after the header, as the payload.
  const std::uint8_t* rest() const { return pos_ < size_ ? data_ + pos_ : data_ + size_; }
  std::size_t rest_size() const { return pos_ < size_ ? size_ - pos_ : 0; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace cad::fuzz
