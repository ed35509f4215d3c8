#pragma once
// A line of console text (semihosting) built without printf: newlib's stdio would bring malloc.
#include <cstddef>
#include <cstdint>

#include "hal/cortex_m/semihosting.hpp"

namespace swarm::hal::cortex_m {

class ConsoleLine {
 public:
  ConsoleLine& operator<<(const char* s) {
    while (*s != '\0' && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
    buf_[n_] = '\0';
    return *this;
  }
  ConsoleLine& operator<<(std::uint32_t v) {
    char digits[10];
    std::size_t k = 0;
    do {
      digits[k++] = static_cast<char>('0' + v % 10u);
      v /= 10u;
    } while (v != 0 && k < sizeof digits);
    while (k > 0 && n_ + 1 < sizeof buf_) buf_[n_++] = digits[--k];
    buf_[n_] = '\0';
    return *this;
  }
  void print() const { semihosting::write_console(buf_); }

 private:
  char buf_[192]{};
  std::size_t n_ = 0;
};

}  // namespace swarm::hal::cortex_m
