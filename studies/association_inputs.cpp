#include "studies/association_inputs.h"

#include <fstream>
#include <map>
#include <unordered_map>

#include "analysis/core/errors.h"
#include "analysis/io/csv.h"

namespace ledvae {

GeneticSubjects join_subjects(const AssociateOptions& o, const NumericTable& codes, const GenotypeSource& g) {
  GeneticSubjects s;
  JoinCounts& n = s.counts;
  const std::vector<SampleId>& samples = g.samples();
  n.genotype_samples = static_cast<long>(samples.size());
  n.code_subjects = static_cast<long>(codes.ids.size());
  // IID where it is unique among the samples, FID_IID always (where there is an FID).
  std::unordered_map<std::string, size_t> by_iid, by_fid_iid;
  std::unordered_set<std::string> repeated;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!by_iid.emplace(samples[i].iid, i).second) repeated.insert(samples[i].iid);
    if (!samples[i].fid.empty() && !by_fid_iid.emplace(samples[i].fid + "_" + samples[i].iid, i).second)
      throw InputError(g.file() + ": sample " + samples[i].fid + " " + samples[i].iid + " appears twice");
  }
  for (const std::string& r : repeated) by_iid.erase(r);
  if (!repeated.empty() && by_fid_iid.empty())
    throw InputError(g.file() + ": sample '" + *repeated.begin() + "' appears twice");
  bool used_iid = false, used_fid_iid = false;
  std::vector<size_t> rows, sample_of;
  std::vector<char> sample_used(samples.size(), 0);
  for (size_t r = 0; r < codes.ids.size(); ++r) {
    const std::string& id = codes.ids[r];
    auto it = by_iid.find(id);
    if (it != by_iid.end()) {
      used_iid = true;
    } else {
      it = by_fid_iid.find(id);
      if (it == by_fid_iid.end()) {
        ++n.codes_without_genotypes;
        continue;
      }
      used_fid_iid = true;
    }
    if (sample_used[it->second]) throw InputError(codes.file + ": subject '" + id + "' appears twice");
    sample_used[it->second] = 1;
    rows.push_back(r);
    sample_of.push_back(it->second);
  }
  n.genotypes_without_codes = n.genotype_samples - static_cast<long>(rows.size());
  n.matched_on = used_iid && used_fid_iid ? "IID and FID_IID" : used_fid_iid ? "FID_IID" : "IID";
  if (rows.empty())
    throw InputError("no subject of " + codes.file + " is among the " + std::to_string(samples.size()) + " samples of " + g.file() +
                     " (compared with their IID and FID_IID), e.g. '" + codes.ids.front() + "' against '" + samples.front().iid + "'");
  // Covariates: subjects without a row, or with a missing value, are left out (counted).
  std::vector<size_t> kept;
  CsvTable table;
  std::vector<size_t> table_rows;
  if (o.subjects) {
    table = read_csv(*o.subjects);
    const int subject_column = table.column("subject");
    std::unordered_map<std::string, size_t> row_of;
    for (size_t r = 0; r < table.rows.size(); ++r)
      if (!row_of.emplace(table.rows[r][static_cast<size_t>(subject_column)], r).second)
        throw InputError(table.file + ": line " + std::to_string(table.line_numbers[r]) + ": subject '" +
                         table.rows[r][static_cast<size_t>(subject_column)] + "' appears twice");
    std::vector<int> columns;
    for (const std::string& c : o.covariates) columns.push_back(table.column(c));
    for (size_t k = 0; k < rows.size(); ++k) {
      const auto it = row_of.find(codes.ids[rows[k]]);
      bool complete = it != row_of.end();
      for (int c : columns)
        if (complete && is_missing_cell(table.rows[it->second][static_cast<size_t>(c)])) complete = false;
      if (!complete) {
        ++n.without_covariates;
        continue;
      }
      kept.push_back(k);
      table_rows.push_back(it->second);
    }
  } else {
    for (size_t k = 0; k < rows.size(); ++k) kept.push_back(k);
  }
  for (size_t k : kept) {
    s.code_rows.push_back(rows[k]);
    s.sample_rows.push_back(sample_of[k]);
  }
  n.analysed = static_cast<long>(s.code_rows.size());
  const Eigen::Index m = static_cast<Eigen::Index>(s.code_rows.size());
  s.covariates = Eigen::MatrixXd::Ones(m, 1);
  if (o.subjects && !o.covariates.empty() && m > 0) {
    const CovariateDesign d = covariate_design(table, table_rows, o.covariates);
    s.covariates.conservativeResize(m, 1 + d.columns.cols());
    s.covariates.rightCols(d.columns.cols()) = d.columns;
    s.covariate_names = d.names;
  }
  return s;
}

SiteFilter site_filter(const AssociateOptions& o) {
  SiteFilter f;
  f.chromosomes.insert(o.chromosomes.begin(), o.chromosomes.end());
  if (o.extract) {
    std::ifstream in(*o.extract);
    if (!in) throw InputError(o.extract->string() + ": cannot open the --extract list");
    std::string line;
    while (std::getline(in, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
      const size_t start = line.find_first_not_of(" \t");
      if (start != std::string::npos) f.ids.insert(line.substr(start, line.find_first_of(" \t", start) - start));
    }
    f.by_id = true;
  }
  return f;
}

}  // namespace ledvae
