// Byte-string encodings through Debian's nettle: SHA-256 (FIPS 180-4) as lower-case hex, used for
// template checksums, and base64 (RFC 4648, padded), used to embed PNGs in the report.
#pragma once
#include <string>

namespace ledvae {

std::string sha256_hex(const std::string& bytes);
std::string base64_encode(const std::string& bytes);

}  // namespace ledvae
