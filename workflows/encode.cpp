#include "workflows/encode.h"
#include "analysis/core/interruption.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>

#include <nlohmann/json.hpp>

#include "analysis/geometry/alignment.h"
#include "workflows/loaded_model.h"
#include "workflows/scan_screening.h"
#include "analysis/io/codes.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/core/hash.h"
#include "analysis/core/process_group.h"
#include "analysis/core/progress.h"

namespace ledvae {

namespace fs = std::filesystem;

Dataset dataset_from_files(const std::vector<std::string>& files) {
  Dataset d;
  for (const auto& f : files) d.entries.push_back({fs::path(f).stem().string(), f, f});
  return d;
}

AlignedScan read_aligned_scan(const ShapeCoder& model, const fs::path& file, AlignMode align) {
  return align_scan(model, read_mesh(file), file.string(), align);
}

AlignedScan align_scan(const ShapeCoder& model, Mesh mesh, const std::string& name, AlignMode align) {
  AlignedScan s{std::move(mesh), Alignment(), 0};
  check_mesh_against_template(s.mesh, model.template_mesh().vertex_count(), name);
  s.raw_size = vertex_spread(s.mesh.V);
  if (align != AlignMode::None) {
    s.alignment = procrustes(s.mesh.V, model.mean_shape(), align == AlignMode::Similarity);
    s.mesh.V = apply_alignment(s.alignment, s.mesh.V);
  }
  return s;
}

namespace {

std::string outlier_refusal(const Screening& s, const std::string& name) {
  return name + ": refused as out of distribution: " + s.reason + " (--allow-outliers encodes it anyway)";
}

// What needs no model, refused before one is loaded.
void check_encode_request(const EncodeOptions& o) {
  if (o.with_sigma && o.codes != CodeKind::Mu) throw UsageError("--with-sigma needs --codes mu (eigenprojections have no sigma)");
  if (o.registration && o.align) throw UsageError("--register brings the scans into the model's frame itself; drop --align");
}

void check_encode_options(const EncodeOptions& o, const ShapeCoder& model) {
  if (o.with_sigma && !model.has_sigma()) throw UsageError("--with-sigma: this model's codes have no sigma (led-ae)");
}

}  // namespace

EncodedMeshes encode_meshes(const LoadedModel& loaded, const ScreeningReference& reference, std::vector<Mesh> meshes,
                            const std::vector<std::string>& names, const EncodeOptions& options) {
  check_encode_request(options);
  const ShapeCoder& model = loaded.coder(options.codes);
  EncodeOptions o = options;
  o.align = resolve_alignment(options.align, loaded.manifest());
  check_encode_options(o, model);
  if (names.size() != meshes.size()) throw UsageError("encode_meshes: one name per mesh");
  std::vector<Vertices> aligned;
  std::vector<double> raw_sizes;
  for (size_t i = 0; i < meshes.size(); ++i) {
    AlignedScan scan = align_scan(model, std::move(meshes[i]), names[i], *o.align);
    aligned.push_back(std::move(scan.mesh.V));
    raw_sizes.push_back(scan.raw_size);
  }
  EncodedMeshes result;
  result.codes = model.encode(aligned, o.with_sigma ? &result.sigma : nullptr);
  for (size_t i = 0; i < aligned.size(); ++i) {
    const Screening s = screen_scan(reference, raw_sizes[i], aligned[i], o.align == AlignMode::Similarity,
                                    result.codes.row(static_cast<Eigen::Index>(i)));
    if (s.verdict == ScreeningVerdict::Outlier && !o.allow_outliers) throw InputError(outlier_refusal(s, names[i]));
    result.screening.push_back(screening_note(s, o.allow_outliers));
  }
  return result;
}

namespace {

// Scans are read, encoded and screened this many at a time, so that memory stays flat however many
// there are: holding them all, 10,000 FLAME meshes took 1.4 GB (a biobank's 100,000 would take 12 GB).
constexpr size_t kEncodeChunk = 256;

struct ReadScans {
  std::vector<Vertices> meshes;  // aligned as asked
  std::vector<double> raw_sizes;
  std::vector<size_t> kept;      // dataset entries of meshes
  std::vector<std::pair<size_t, std::string>> rejected;
};

RegisterOptions registration_options(const EncodeOptions& o, const LoadedModel& loaded) {
  RegisterOptions ro = *o.registration;
  ro.model_dir = o.model_dir;
  ro.threads = o.threads;
  ro.device = o.device;
  if (!loaded.trained()) ro.fit.stages = FitStages::NicpOnly;  // a prepared model has no generator: free-form registration
  return ro;
}

// One scan registered into the model's correspondence and frame when a registrar is given (no further
// alignment), else read and aligned as asked; with --skip-bad a bad scan's InputError becomes its rejection.
struct ScanRead {
  Vertices mesh;
  double raw_size = 0, rms_before = 0, rms_after = 0;
  bool poor_fit = false;
  std::string rejection;  // non-empty: rejected
};

ScanRead read_one(const EncodeOptions& o, const ShapeCoder& model, const ScanRegistrar* registrar, size_t i) {
  const DatasetEntry& e = o.scans.entries[i];
  throw_if_interrupted("while " + std::string(registrar ? "registering" : "reading") + " scan " + std::to_string(i + 1) + " of " +
                       std::to_string(o.scans.entries.size()) + "; no codes were written");
  ScanRead r;
  try {
    if (registrar) {
      ScanRegistrar::Result registered = registrar->register_file(e.file);
      check_mesh_against_template(registered.fit.registered, model.template_mesh().vertex_count(), e.file.string());
      r.poor_fit = !registered.warnings.empty();
      r.raw_size = vertex_spread(registered.fit.registered.V);  // units were checked by the registration
      r.mesh = std::move(registered.fit.registered.V);
    } else {
      AlignedScan scan = read_aligned_scan(model, e.file, *o.align);
      r.rms_before = scan.alignment.rms_before;
      r.rms_after = scan.alignment.rms_after;
      r.mesh = std::move(scan.mesh.V);
      r.raw_size = scan.raw_size;
    }
  } catch (const InputError& error) {
    if (!o.skip_bad) throw;
    r.rejection = error.what();
  }
  return r;
}

// Scans as bytes between the ranks of an mpirun job (CBOR; the mesh's doubles as they are in memory).
std::string serialise_reads(const std::vector<ScanRead>& reads) {
  nlohmann::json all = nlohmann::json::array();
  for (const ScanRead& r : reads) {
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(r.mesh.data());
    all.push_back({{"rows", r.mesh.rows()}, {"mesh", nlohmann::json::binary(std::vector<std::uint8_t>(bytes, bytes + r.mesh.size() * sizeof(double)))},
                   {"numbers", {r.raw_size, r.rms_before, r.rms_after}}, {"poor_fit", r.poor_fit}, {"rejection", r.rejection}});
  }
  const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(all);
  return std::string(bytes.begin(), bytes.end());
}

std::vector<ScanRead> deserialise_reads(const std::string& bytes) {
  std::vector<ScanRead> reads;
  for (const nlohmann::json& j : nlohmann::json::from_cbor(bytes)) {
    ScanRead r;
    const std::vector<std::uint8_t>& mesh = j.at("mesh").get_binary();
    const Eigen::Index rows = j.at("rows").get<Eigen::Index>();
    if (rows < 0 || mesh.size() != static_cast<size_t>(rows) * 3 * sizeof(double))
      throw std::runtime_error("encode: a rank sent a scan of " + std::to_string(rows) + " vertices in " + std::to_string(mesh.size()) + " bytes");
    r.mesh.resize(rows, 3);
    if (rows > 0) std::memcpy(r.mesh.data(), mesh.data(), mesh.size());  // a rejected scan has no mesh (and no data pointer)
    r.raw_size = j.at("numbers")[0];
    r.rms_before = j.at("numbers")[1];
    r.rms_after = j.at("numbers")[2];
    r.poor_fit = j.at("poor_fit").get<bool>();
    r.rejection = j.at("rejection").get<std::string>();
    reads.push_back(std::move(r));
  }
  return reads;
}

// Entries [begin, end) of the scans, each read by one process: under mpirun scan i by rank i mod R, which
// sends what it read to rank 0; rank 0 takes them in scan order (what one process reads, in its order), the
// other ranks return nothing.
ReadScans read_scans(const EncodeOptions& o, const ShapeCoder& model, const ScanRegistrar* registrar, size_t begin, size_t end,
                     ProgressBar* progress, EncodeReport& report) {
  const ProcessGroup& group = ProcessGroup::world();
  const size_t ranks = static_cast<size_t>(group.size()), rank = static_cast<size_t>(group.rank());
  std::vector<std::vector<ScanRead>> by_rank(ranks);
  for (size_t i = begin; i < end; ++i)
    if (i % ranks == rank) {
      by_rank[rank].push_back(read_one(o, model, registrar, i));
      if (progress) progress->advance();
    }
  ReadScans r;
  const std::string scans_text = "scans " + std::to_string(begin + 1) + "-" + std::to_string(end);
  if (rank != 0) {
    if (!by_rank[rank].empty()) group.send(0, serialise_reads(by_rank[rank]), ", sending " + scans_text);
    return r;
  }
  for (size_t from = 1; from < ranks; ++from) {
    if (begin + (from + ranks - begin % ranks) % ranks >= end) continue;  // it read no scan of [begin, end)
    by_rank[from] = deserialise_reads(group.receive(static_cast<int>(from), ", waiting for " + scans_text));
    if (progress) progress->advance(static_cast<long long>(by_rank[from].size()));
  }
  std::vector<size_t> taken(ranks, 0);
  for (size_t i = begin; i < end; ++i) {
    ScanRead& s = by_rank[i % ranks][taken[i % ranks]++];
    if (!s.rejection.empty()) {
      r.rejected.emplace_back(i, s.rejection);
      continue;
    }
    report.registration_warnings += s.poor_fit;
    report.mean_residual_before += s.rms_before;
    report.mean_residual_after += s.rms_after;
    r.raw_sizes.push_back(s.raw_size);
    r.meshes.push_back(std::move(s.mesh));
    r.kept.push_back(i);
  }
  return r;
}

// Screens every encoded scan; outliers are refused (InputError), rejected with --skip-bad, or kept
// and marked with --allow-outliers. Returns the rows of `scans.meshes` to keep.
std::vector<Eigen::Index> screen_codes(const EncodeOptions& o, const ScreeningReference& reference, ReadScans& scans, const Eigen::MatrixXd& mu,
                                       Codes& codes, EncodeReport& report) {
  std::vector<Eigen::Index> rows;
  for (size_t k = 0; k < scans.kept.size(); ++k) {
    const Eigen::Index row = static_cast<Eigen::Index>(k);
    const Screening s = screen_scan(reference, scans.raw_sizes[k], scans.meshes[k], o.align == AlignMode::Similarity, mu.row(row));
    const DatasetEntry& e = o.scans.entries[scans.kept[k]];
    if (s.verdict == ScreeningVerdict::Outlier && !o.allow_outliers) {
      const std::string why = outlier_refusal(s, e.file.string());
      if (!o.skip_bad) throw InputError(why);
      scans.rejected.emplace_back(scans.kept[k], why);
      continue;
    }
    report.unusual += s.verdict == ScreeningVerdict::Unusual;
    report.outliers_allowed += s.verdict == ScreeningVerdict::Outlier;
    rows.push_back(row);
    codes.subjects.push_back(e.subject);
    codes.files.push_back(e.relative);
    codes.screening.push_back(screening_note(s, o.allow_outliers));
  }
  return rows;
}

Eigen::MatrixXd stacked_rows(const std::vector<Eigen::MatrixXd>& parts) {
  Eigen::Index rows = 0;
  for (const Eigen::MatrixXd& p : parts) rows += p.rows();
  Eigen::MatrixXd all(rows, parts.empty() ? 0 : parts.front().cols());
  Eigen::Index at = 0;
  for (const Eigen::MatrixXd& p : parts) {
    all.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return all;
}

}  // namespace

EncodeReport encode_scans(const EncodeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  check_encode_request(options);
  const LoadedModel loaded(options.model_dir, options.device, options.threads);
  EncodeOptions o = options;
  o.align = o.registration ? AlignMode::None : resolve_alignment(options.align, loaded.manifest());  // registration puts scans in the model's frame
  const ShapeCoder& model = loaded.coder(o.codes);
  check_encode_options(o, model);
  if (!o.template_file.empty()) {
    const std::string sha = sha256_hex(read_file_bytes(o.template_file));
    if (sha != model.template_sha256())
      throw InputError(o.template_file.string() + ": SHA-256 " + sha + " differs from the model's template (" +
                       model.template_sha256() + "); these scans belong to another template");
  }
  EncodeReport report;
  report.align = *o.align;
  report.fitted_codes = model.fits_codes();
  Codes codes;
  codes.regions = model.region_names();
  codes.kappa = model.kappa();
  codes.kind = o.codes;
  std::optional<ScanRegistrar> registrar;
  if (o.registration) registrar.emplace(registration_options(o, loaded), loaded);
  const ScreeningReference reference = screening_reference(model, o.model_dir);
  std::vector<Eigen::MatrixXd> mu_parts, sigma_parts;
  std::vector<std::pair<size_t, std::string>> rejected;
  size_t read = 0;
  const size_t count = o.scans.entries.size();
  std::optional<ProgressBar> progress;  // rank 0's, counting every rank's scans
  if (ProcessGroup::world().rank() == 0) progress.emplace(o.registration ? "register" : "encode", static_cast<long long>(count));
  for (size_t begin = 0; begin < count; begin += kEncodeChunk) {
    ReadScans scans = read_scans(o, model, registrar ? &*registrar : nullptr, begin, std::min(count, begin + kEncodeChunk),
                                 progress ? &*progress : nullptr, report);
    read += scans.kept.size();
    if (!scans.meshes.empty()) {
      Eigen::MatrixXd sigma;
      const Eigen::MatrixXd mu = model.encode(scans.meshes, o.with_sigma ? &sigma : nullptr);
      const std::vector<Eigen::Index> rows = screen_codes(o, reference, scans, mu, codes, report);
      mu_parts.push_back(mu(rows, Eigen::all));
      if (o.with_sigma) sigma_parts.push_back(sigma(rows, Eigen::all));
    }
    rejected.insert(rejected.end(), scans.rejected.begin(), scans.rejected.end());
  }
  if (ProcessGroup::world().rank() != 0) {  // rank 0 writes the codes
    report.rank = ProcessGroup::world().rank();
    return report;
  }
  progress->finish();
  if (codes.subjects.empty()) throw InputError("no scan could be encoded (" + std::to_string(rejected.size()) + " rejected)");
  codes.mu = stacked_rows(mu_parts);
  if (o.with_sigma) codes.sigma = stacked_rows(sigma_parts);
  write_codes_csv(o.out, codes);
  if (!rejected.empty())
    write_file_atomically(o.out.parent_path() / "rejected.csv", [&](std::ostream& f) {
      f << "subject,file,reason\n";
      for (const auto& [i, why] : rejected)
        f << csv_escape(o.scans.entries[i].subject) << ',' << csv_escape(o.scans.entries[i].relative) << ',' << csv_escape(why) << '\n';
    });
  report.encoded = static_cast<int>(codes.subjects.size());
  report.rejected = static_cast<int>(rejected.size());
  if (o.align != AlignMode::None && read > 0) {
    report.mean_residual_before /= static_cast<double>(read);
    report.mean_residual_after /= static_cast<double>(read);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ledvae
