#include "workflows/encode.h"

#include <chrono>
#include <cstdio>

#include "analysis/geometry/alignment.h"
#include "analysis/io/codes.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/core/hash.h"
#include "encoder/trained_model.h"

namespace ledvae {

namespace fs = std::filesystem;

Dataset dataset_from_files(const std::vector<std::string>& files) {
  Dataset d;
  for (const auto& f : files) d.entries.push_back({fs::path(f).stem().string(), f, f});
  return d;
}

AlignedScan read_aligned_scan(const TrainedModel& model, const fs::path& file, AlignMode align) {
  AlignedScan s{read_mesh(file), Alignment()};
  check_mesh_against_template(s.mesh, model.template_mesh().vertex_count(), file.string());
  if (align != AlignMode::None) {
    s.alignment = procrustes(s.mesh.V, model.mean_shape(), align == AlignMode::Similarity);
    s.mesh.V = apply_alignment(s.alignment, s.mesh.V);
  }
  return s;
}

EncodeReport encode_scans(const EncodeOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto model = TrainedModel::load(o.model_dir, o.device, o.threads);
  if (!o.template_file.empty()) {
    const std::string sha = sha256_hex(read_file_bytes(o.template_file));
    if (sha != model->template_sha256())
      throw InputError(o.template_file.string() + ": SHA-256 " + sha + " differs from the model's template (" +
                       model->template_sha256() + "); these scans belong to another template");
  }
  std::vector<Vertices> meshes;
  std::vector<size_t> kept;
  std::vector<std::pair<size_t, std::string>> rejected;
  EncodeReport report;
  for (size_t i = 0; i < o.scans.entries.size(); ++i) {
    const DatasetEntry& e = o.scans.entries[i];
    try {
      AlignedScan scan = read_aligned_scan(*model, e.file, o.align);
      report.mean_residual_before += scan.alignment.rms_before;
      report.mean_residual_after += scan.alignment.rms_after;
      meshes.push_back(std::move(scan.mesh.V));
      kept.push_back(i);
    } catch (const InputError& error) {
      if (!o.skip_bad) throw;
      rejected.emplace_back(i, error.what());
    }
  }
  if (meshes.empty()) throw InputError("no scan could be encoded (" + std::to_string(rejected.size()) + " rejected)");
  Codes codes;
  codes.regions = model->region_names();
  codes.kappa = model->kappa();
  codes.mu = model->encode(meshes, o.with_sigma ? &codes.sigma : nullptr);
  for (size_t i : kept) {
    codes.subjects.push_back(o.scans.entries[i].subject);
    codes.files.push_back(o.scans.entries[i].relative);
  }
  write_codes_csv(o.out, codes);
  if (!rejected.empty())
    write_file_atomically(o.out.parent_path() / "rejected.csv", [&](std::ostream& f) {
      f << "subject,file,reason\n";
      for (const auto& [i, why] : rejected)
        f << csv_escape(o.scans.entries[i].subject) << ',' << csv_escape(o.scans.entries[i].relative) << ','
          << csv_escape(why) << '\n';
    });
  report.encoded = static_cast<int>(meshes.size());
  report.rejected = static_cast<int>(rejected.size());
  if (o.align != AlignMode::None) {
    report.mean_residual_before /= report.encoded;
    report.mean_residual_after /= report.encoded;
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ledvae
