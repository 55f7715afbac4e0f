// SHA-256 (FIPS 180-4) of a byte string, as lower-case hex; used for template checksums.
#pragma once
#include <string>

namespace ledvae {

std::string sha256_hex(const std::string& bytes);

}  // namespace ledvae
