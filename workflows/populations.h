// Workflows that write meshes: the phantom template, a synthetic population with known factors on a
// template, and samples of a PCA shape model. Each writes a complete folder or nothing.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "analysis/synthetic/synthetic_population.h"
#include "analysis/shape/template.h"

namespace ledvae {

// <out>/phantom.ply (coloured binary PLY) and <out>/palette.csv; returns the vertex count.
int write_phantom(const std::filesystem::path& out, int target_vertices, bool force);

// <out>/meshes/<subject>.ply, <out>/factors.csv, <out>/subjects.csv (subject,file,group), <out>/synth.json.
void write_synthetic_population(const Template& t, const SynthOptions& options, const std::filesystem::path& out,
                                bool force, int threads);
// "region:k:delta" with region a name or 0-based index and k 1-based; UsageError otherwise.
FactorShift parse_factor_shift(const std::string& text, const Template& t, int factors_per_region,
                               const std::string& option = "shift");
// "region=factor" with region a name or 0-based index; UsageError otherwise.
RegionAmplitude parse_region_amplitude(const std::string& text, const Template& t);

// <out>/sample_00000.ply ... with the mean's faces.
void write_pca_samples(const std::filesystem::path& pca_model, const std::filesystem::path& out, int subjects,
                       std::uint64_t seed, double std_scale, bool force, int threads);

}  // namespace ledvae
