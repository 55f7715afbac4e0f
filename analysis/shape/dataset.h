// Datasets: a folder of meshes (recursive, relative paths sorted as byte strings) or a subjects CSV
// (`subject,file,...`, files relative to the CSV's folder, row order kept); the reference code's
// deterministic split by position i: i mod 100 < test -> test, < test + val -> val, else train.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace ledvae {

struct DatasetEntry {
  std::string subject;             // subject id (CSV) or the path relative to the folder without extension
  std::filesystem::path file;      // absolute or as given
  std::string relative;            // path relative to the dataset root, as listed
};

struct Dataset {
  std::filesystem::path source;    // folder or CSV
  std::vector<DatasetEntry> entries;
};

// InputError for a missing folder or a folder without mesh files (naming the folder).
// raw_scans: also STL files (raw scans for `register`, which need no correspondence).
Dataset list_mesh_folder(const std::filesystem::path& folder, bool raw_scans = false);
// InputError for missing columns, empty ids, duplicate ids, files that do not exist (line named).
Dataset read_subjects_csv(const std::filesystem::path& csv);

enum class SplitPart { Train = 0, Val = 1, Test = 2 };
const char* split_name(SplitPart part);

struct SplitPercentages {
  int train = 89, val = 5, test = 6;
  std::string text() const;
};
// "89/5/6" (train/val/test, summing to 100); UsageError otherwise.
SplitPercentages parse_split(const std::string& text);
std::vector<SplitPart> assign_split(std::size_t count, const SplitPercentages& split);

}  // namespace ledvae
