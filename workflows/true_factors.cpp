#include "workflows/true_factors.h"

#include <Eigen/Cholesky>
#include <map>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/io/csv.h"
#include "analysis/core/errors.h"

namespace ledvae {

namespace fs = std::filesystem;

TrueFactors read_true_factors(const fs::path& csv, const std::vector<std::string>& subjects) {
  const CsvTable f = read_csv(csv);
  const int subject_col = f.column("subject");
  std::map<std::string, size_t> row_of;
  for (size_t r = 0; r < f.rows.size(); ++r) row_of[f.rows[r][subject_col]] = r;
  TrueFactors t;
  std::vector<int> columns;
  for (size_t c = 0; c < f.header.size(); ++c)
    if (static_cast<int>(c) != subject_col) {
      t.names.push_back(f.header[c]);
      columns.push_back(static_cast<int>(c));
    }
  if (columns.empty()) throw InputError(csv.string() + ": no factor columns besides 'subject'");
  t.values.resize(static_cast<Eigen::Index>(subjects.size()), static_cast<Eigen::Index>(columns.size()));
  for (size_t s = 0; s < subjects.size(); ++s) {
    const auto it = row_of.find(subjects[s]);
    if (it == row_of.end()) throw InputError(csv.string() + ": no row for subject '" + subjects[s] + "'");
    for (size_t c = 0; c < columns.size(); ++c)
      t.values(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(c)) = f.number(it->second, columns[c]);
  }
  return t;
}

Eigen::MatrixXd factor_displacement_fields(const ModelDirectory& model_dir, const SplitSubjects& split, const TrueFactors& factors) {
  const Eigen::Index n = factors.values.rows(), q = factors.values.cols();
  if (n != static_cast<Eigen::Index>(split.cache_rows.size()))
    throw InputError("factor_displacement_fields: " + std::to_string(n) + " factor rows for " + std::to_string(split.cache_rows.size()) + " subjects");
  if (n <= q + 1)
    throw InputError(model_dir.root().string() + ": " + std::to_string(n) + " subjects cannot fit the displacement fields of " +
                     std::to_string(q) + " factors");
  const Eigen::MatrixXd centred = factors.values.rowwise() - factors.values.colwise().mean();
  const Eigen::MatrixXd gram = centred.transpose() * centred;
  Eigen::LDLT<Eigen::MatrixXd> solver(gram);
  if (solver.info() != Eigen::Success || !(solver.vectorD().minCoeff() > 1e-12 * solver.vectorD().maxCoeff()))
    throw InputError("the known factors are collinear on the model's subjects: their displacement fields cannot be separated");
  const CoordinateCache cache(model_dir.coordinates_file());
  const Eigen::Index length = 3 * static_cast<Eigen::Index>(cache.vertex_count());
  Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(q, length);  // centred(F)^T X, streamed over subjects
  for (Eigen::Index s = 0; s < n; ++s) {
    const float* x = cache.subject_data(split.cache_rows[static_cast<size_t>(s)]);
    const Eigen::RowVectorXd row = Eigen::Map<const Eigen::RowVectorXf>(x, length).cast<double>();
    cross.noalias() += centred.row(s).transpose() * row;
  }
  return solver.solve(cross).transpose();
}

}  // namespace ledvae
