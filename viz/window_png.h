// Grabs a rendered VTK window (back buffer) into a PNG, written under a temporary name and renamed.
#pragma once
#include <filesystem>

#include "viz/render.h"

class vtkRenderWindow;

namespace ledvae {

void write_window_png(vtkRenderWindow* window, const std::filesystem::path& png);
// The window's back buffer as RGB bytes, top row first.
RgbImage grab_window(vtkRenderWindow* window);

}  // namespace ledvae
