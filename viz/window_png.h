// Grabs a rendered VTK window (back buffer) into a PNG, written under a temporary name and renamed.
#pragma once
#include <filesystem>

class vtkRenderWindow;

namespace ledvae {

void write_window_png(vtkRenderWindow* window, const std::filesystem::path& png);

}  // namespace ledvae
