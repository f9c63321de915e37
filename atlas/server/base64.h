// Base64 (RFC 4648, with padding) for binary payloads inside JSON replies (mask overlays as PNG).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace cryoatlas::server {

std::string base64(const uint8_t* data, size_t size);

}  // namespace cryoatlas::server
