#pragma once
// The project's one little-endian byte codec: the processor-in-the-loop trace files and the
// hosted nodes' plant link (sim_host/plant_link.hpp) are written and read with it.
// Freestanding: the same code reads and writes the files on the host (std::FILE adapters) and
// on the target (semihosting adapters). Every value is serialised byte by byte, never by
// copying a struct, so compiler layout differences between host and target cannot enter a
// file.
#include <bit>
#include <cstddef>
#include <cstdint>

namespace swarm::pil {

// Where bytes come from: returns how many were copied into dst (0 at the end or on error).
class ByteSource {
 public:
  virtual std::size_t read_some(std::uint8_t* dst, std::size_t max) = 0;

 protected:
  ~ByteSource() = default;
};

// Where bytes go: false when not all n bytes could be written.
class ByteSink {
 public:
  virtual bool write(const std::uint8_t* src, std::size_t n) = 0;

 protected:
  ~ByteSink() = default;
};

// Reads values from a source through a buffer. A short read sets a sticky error: every later
// value reads as zero, and ok() stays false.
class Reader {
 public:
  Reader(ByteSource& source, std::uint8_t* buffer, std::size_t capacity)
      : source_(&source), buf_(buffer), data_(buffer), cap_(capacity) {}
  // Reads the bytes of a span in place (no source, no copy).
  Reader(const std::uint8_t* bytes, std::size_t n) : data_(bytes), len_(n) {}

  bool ok() const { return ok_; }
  void fail() { ok_ = false; }
  // Total bytes consumed so far (for error messages: the offset of a bad field).
  std::size_t offset() const { return consumed_; }
  // True when the source has no further byte (reads ahead into the buffer).
  bool at_end() {
    if (pos_ < len_) return false;
    refill();
    return pos_ >= len_;
  }

  void bytes(std::uint8_t* dst, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) dst[i] = next();
  }
  std::uint8_t u8() { return next(); }
  std::uint16_t u16() {
    const std::uint16_t lo = next();
    return static_cast<std::uint16_t>(lo | static_cast<std::uint16_t>(next() << 8));
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (unsigned s = 0; s < 32; s += 8) v |= static_cast<std::uint32_t>(next()) << s;
    return v;
  }
  std::uint64_t u64() {
    const std::uint64_t lo = u32();
    return lo | (static_cast<std::uint64_t>(u32()) << 32);
  }
  float f32() { return std::bit_cast<float>(u32()); }
  // A bool is one byte, 0 or 1; anything else is a format error.
  bool flag() {
    const std::uint8_t b = next();
    if (b > 1) ok_ = false;
    return b == 1;
  }

 private:
  void refill() {
    pos_ = 0;
    len_ = ok_ && source_ != nullptr ? source_->read_some(buf_, cap_) : 0;
  }
  std::uint8_t next() {
    if (pos_ >= len_) {
      refill();
      if (len_ == 0) {
        ok_ = false;
        return 0;
      }
    }
    ++consumed_;
    return data_[pos_++];
  }

  ByteSource* source_ = nullptr;
  std::uint8_t* buf_ = nullptr;
  const std::uint8_t* data_;
  std::size_t cap_ = 0;
  std::size_t pos_ = 0;
  std::size_t len_ = 0;
  std::size_t consumed_ = 0;
  bool ok_ = true;
};

// Writes values to a sink through a buffer; flush() at the end. A failed write is sticky.
// With capacity 0 every byte goes straight to the sink (nothing to flush).
class Writer {
 public:
  Writer(ByteSink& sink, std::uint8_t* buffer, std::size_t capacity)
      : sink_(sink), buf_(buffer), cap_(capacity) {}

  bool ok() const { return ok_; }
  bool flush() {
    if (len_ > 0 && ok_) ok_ = sink_.write(buf_, len_);
    len_ = 0;
    return ok_;
  }

  void bytes(const std::uint8_t* src, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) put(src[i]);
  }
  void u8(std::uint8_t v) { put(v); }
  void u16(std::uint16_t v) {
    put(static_cast<std::uint8_t>(v & 0xFFu));
    put(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (unsigned s = 0; s < 32; s += 8) put(static_cast<std::uint8_t>((v >> s) & 0xFFu));
  }
  void u64(std::uint64_t v) {
    u32(static_cast<std::uint32_t>(v));
    u32(static_cast<std::uint32_t>(v >> 32));
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void flag(bool v) { put(v ? std::uint8_t{1} : std::uint8_t{0}); }

 private:
  void put(std::uint8_t b) {
    if (cap_ == 0) {
      if (ok_) ok_ = sink_.write(&b, 1);
      return;
    }
    if (len_ == cap_) flush();
    buf_[len_++] = b;
  }

  ByteSink& sink_;
  std::uint8_t* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool ok_ = true;
};

}  // namespace swarm::pil
