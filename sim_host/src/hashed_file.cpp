#include "sim_host/hashed_file.hpp"

#include <cstring>

namespace swarm::sim {

HashedFileBuf::HashedFileBuf(std::size_t buffer_bytes)
    : buffer_(buffer_bytes > 0 ? buffer_bytes : 1) {
  setp(buffer_.data(), buffer_.data() + buffer_.size());
}

HashedFileBuf::~HashedFileBuf() {
  if (file_ == nullptr) return;
  // Not closed (an error ended the run): what was written stays in the file, undigested.
  std::fwrite(pbase(), 1, static_cast<std::size_t>(pptr() - pbase()), file_);
  std::fclose(file_);
}

bool HashedFileBuf::open(const std::string& path) {
  if (file_ != nullptr) return false;
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) return false;
  std::setvbuf(file_, nullptr, _IONBF, 0);  // the blocks are this buffer's
  return true;
}

bool HashedFileBuf::put(const char* data, std::size_t n) {
  if (file_ == nullptr || failed_) return false;
  sha_.update(data, n);
  bytes_ += n;
  if (std::fwrite(data, 1, n, file_) != n) failed_ = true;
  return !failed_;
}

bool HashedFileBuf::drain() {
  const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
  setp(buffer_.data(), buffer_.data() + buffer_.size());
  return n == 0 || put(buffer_.data(), n);
}

HashedFileBuf::int_type HashedFileBuf::overflow(int_type c) {
  if (!drain()) return traits_type::eof();
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  *pptr() = traits_type::to_char_type(c);
  pbump(1);
  return c;
}

std::streamsize HashedFileBuf::xsputn(const char* s, std::streamsize n) {
  const auto want = static_cast<std::size_t>(n);
  std::size_t done = 0;
  while (done < want) {
    const auto room = static_cast<std::size_t>(epptr() - pptr());
    if (room == 0) {
      if (!drain()) return static_cast<std::streamsize>(done);
      continue;
    }
    const std::size_t k = std::min(room, want - done);
    std::memcpy(pptr(), s + done, k);
    pbump(static_cast<int>(k));
    done += k;
  }
  return n;
}

int HashedFileBuf::sync() {
  return drain() ? 0 : -1;
}

bool HashedFileBuf::close() {
  if (file_ == nullptr) return false;
  const bool drained = drain();
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  return drained && closed && !failed_;
}

FileDigest HashedFileBuf::digest() {
  return FileDigest{bytes_, sha_.hex()};
}

}  // namespace swarm::sim
