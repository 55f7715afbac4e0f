#include "viz/window_png.h"

#include <vtkPNGWriter.h>
#include <vtkRenderWindow.h>
#include <vtkSmartPointer.h>
#include <vtkWindowToImageFilter.h>

#include <string>
#include <system_error>
#include <unistd.h>

#include "analysis/core/errors.h"

namespace ledvae {

void write_window_png(vtkRenderWindow* window, const std::filesystem::path& png) {
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  const std::filesystem::path tmp =
      png.parent_path() / ("." + png.filename().string() + ".tmp-" + std::to_string(::getpid()) + ".png");
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetFileName(tmp.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0 || !std::filesystem::exists(tmp)) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(png.string() + ": could not write the PNG");
  }
  std::filesystem::rename(tmp, png);
}

}  // namespace ledvae
