// Program version, shown by `ledvae --version` and recorded in every model.json.
#pragma once

namespace ledvae {
constexpr const char* kLedvaeVersion = "0.1.0";
}
