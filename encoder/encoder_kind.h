// Which network computes a model's mu (network.h). Spiral: the paper's spiral network over the whole
// mesh. Local: one linear map per region from that region's standardised vertices. RegionSpiral: the
// paper's spiral convolutions and pooling on each region's own copy of its vertices (region_spirals.h),
// one code head per region: a region's code depends on its own vertices only, by construction.
#pragma once
#include <string>

namespace ledvae {

enum class EncoderKind { Spiral, Local, RegionSpiral };
// "spiral", "local", "region-spiral"; UsageError naming --encoder otherwise.
EncoderKind parse_encoder_kind(const std::string& name);
const char* encoder_kind_name(EncoderKind kind);

}  // namespace ledvae
