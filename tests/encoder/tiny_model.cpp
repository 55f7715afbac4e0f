#include "encoder/tiny_model.h"

namespace ledvae::testing {

ScratchDir* TinyModel::dir_ = nullptr;
bool TinyModel::ready_ = false;

}  // namespace ledvae::testing
