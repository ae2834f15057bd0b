// SHA-256 (FIPS 180-4) of files and strings: the content hashes the results ledger keeps for
// demonstrations and priors, so that a regenerated one is checked byte for byte, and the
// checksums of checkpoints (checksums.h). OpenSSL's libcrypto computes it: with the CPU's SHA
// instructions about 1.6 GB/s here, ten times a plain C++ loop, which a 430 MB replay checksummed
// at every checkpoint and resume notices.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

typedef struct evp_md_ctx_st EVP_MD_CTX;

namespace priorlab {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t size);
  void update(const std::string& bytes) { update(bytes.data(), bytes.size()); }
  std::string hex();  // finishes the digest; 64 lowercase hex digits

 private:
  EVP_MD_CTX* ctx_;
};

std::string sha256_hex(const std::string& bytes);
// Throws UserError naming the file when it cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace priorlab
