// Precompiled header of led_encoder: LibTorch is by far the slowest part of the build.
#pragma once
#include <torch/torch.h>
