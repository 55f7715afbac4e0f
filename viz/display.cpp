#include "viz/display.h"

#include <X11/Xlib.h>

#include <cstdlib>

#include "analysis/errors.h"

namespace ledvae {

bool display_available() {
  const char* name = std::getenv("DISPLAY");
  if (!name || !*name) return false;
  Display* display = XOpenDisplay(name);
  if (!display) return false;
  XCloseDisplay(display);
  return true;
}

void require_display() {
  if (!display_available())
    throw UsageError("cannot open an X display for rendering (DISPLAY is unset or unreachable); run under "
                     "`xvfb-run -a ledvae ...` or start Xvfb and set DISPLAY");
}

}  // namespace ledvae
