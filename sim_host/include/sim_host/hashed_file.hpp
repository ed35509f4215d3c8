#pragma once
// An output file that digests what it writes: a stream buffer over the file (64 KiB, handed to
// the file in whole blocks) keeping the SHA-256 and the byte count of everything written, so
// that the run's manifest (sim_host/run_outputs.hpp) need not read a large output back, and
// the hashing happens where the writing does (the recorder writes from its parallel loop).
#include <cstdint>
#include <cstdio>
#include <streambuf>
#include <string>
#include <vector>

#include "sim_host/run_outputs.hpp"
#include "sim_host/sha256.hpp"

namespace swarm::sim {

class HashedFileBuf final : public std::streambuf {
 public:
  explicit HashedFileBuf(std::size_t buffer_bytes = std::size_t{1} << 16);
  ~HashedFileBuf() override;
  HashedFileBuf(const HashedFileBuf&) = delete;
  HashedFileBuf& operator=(const HashedFileBuf&) = delete;

  // Creates (truncates) the file; false when it cannot.
  bool open(const std::string& path);
  bool is_open() const { return file_ != nullptr; }
  // Writes what is buffered and closes the file; false when a write or the close failed.
  bool close();
  // After a successful close(): the size and SHA-256 of every byte written. Once only.
  FileDigest digest();

 protected:
  int_type overflow(int_type c) override;
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int sync() override;

 private:
  bool put(const char* data, std::size_t n);  // hashes and writes n bytes to the file
  bool drain();                               // put() of the buffer, which is then empty

  std::FILE* file_ = nullptr;
  bool failed_ = false;
  std::uint64_t bytes_ = 0;
  Sha256 sha_;
  std::vector<char> buffer_;
};

}  // namespace swarm::sim
