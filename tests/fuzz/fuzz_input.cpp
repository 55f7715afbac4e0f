#include "fuzz_input.h"

#include <cstdlib>
#include <fstream>
#include <unistd.h>

namespace ledvae::fuzz {

namespace fs = std::filesystem;

namespace {
const fs::path& process_folder() {
  static const fs::path folder = [] {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path f = base / ("ledvae-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(f);
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(process_folder(), ignored);
    });
    return f;
  }();
  return folder;
}
}  // namespace

InputFile::InputFile(const std::uint8_t* data, std::size_t size, const std::string& name) : path_(process_folder() / name) {
  std::ofstream out(path_, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

InputFile::~InputFile() {
  std::error_code ignored;
  fs::remove(path_, ignored);
}

}  // namespace ledvae::fuzz
