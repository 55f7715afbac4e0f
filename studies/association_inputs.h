// What `study associate` analyses of its inputs: the subjects found in the codes, the genotypes and the
// covariates (joined by IID or FID_IID, counted), and the site filters that need no genotypes.
#pragma once
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "analysis/io/genotype_source.h"
#include "studies/associate_study.h"
#include "studies/study_data.h"

namespace ledvae {

// The analysed subjects: codes row, genotype sample and covariate values of each, in codes order.
struct GeneticSubjects {
  std::vector<size_t> code_rows, sample_rows;
  Eigen::MatrixXd covariates;  // analysed x c, the intercept first
  std::vector<std::string> covariate_names;
  JoinCounts counts;
};

GeneticSubjects join_subjects(const AssociateOptions& options, const NumericTable& codes, const GenotypeSource& genotypes);

// The variant filters that need no genotypes: --chr and --extract.
struct SiteFilter {
  std::set<std::string> chromosomes;
  std::unordered_set<std::string> ids;
  bool by_id = false;
};

SiteFilter site_filter(const AssociateOptions& options);  // InputError when the --extract list cannot be read

}  // namespace ledvae
