#include "viz/window_png.h"

#include <vtkImageData.h>
#include <vtkPNGWriter.h>
#include <vtkRenderWindow.h>
#include <vtkSmartPointer.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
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

RgbImage grab_window(vtkRenderWindow* window) {
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkImageData* image = grab->GetOutput();
  int dims[3];
  image->GetDimensions(dims);
  RgbImage out;
  out.width = dims[0];
  out.height = dims[1];
  out.rgb.resize(static_cast<size_t>(out.width) * out.height * 3);
  const auto* pixels = static_cast<const unsigned char*>(image->GetScalarPointer());
  const size_t row_bytes = static_cast<size_t>(out.width) * 3;
  for (int y = 0; y < out.height; ++y)  // VTK's first row is the bottom one
    std::copy(pixels + static_cast<size_t>(out.height - 1 - y) * row_bytes, pixels + static_cast<size_t>(out.height - y) * row_bytes,
              out.rgb.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(y) * row_bytes));
  return out;
}

}  // namespace ledvae
