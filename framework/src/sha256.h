// SHA-256 (FIPS 180-4) of files and strings: the content hashes the results ledger keeps for
// demonstrations and priors, so that a regenerated one is checked byte for byte.
#pragma once

#include <cstdint>
#include <string>

namespace priorlab {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(const std::string& bytes) { update(bytes.data(), bytes.size()); }
  std::string hex();  // finishes the digest; 64 lowercase hex digits

 private:
  void block(const unsigned char* p);
  std::uint32_t h_[8];
  unsigned char buffer_[64];
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;
};

std::string sha256_hex(const std::string& bytes);
// Throws UserError naming the file when it cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace priorlab
