#include "viz/display.h"

#include <X11/Xlib.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "analysis/core/errors.h"

namespace ledvae {

bool display_available() {
  static bool seen = false;  // a display that answered once is taken as there for the process
  if (seen) return true;
  const char* name = std::getenv("DISPLAY");
  if (!name || !*name) return false;
  for (int attempt = 0; attempt < 10; ++attempt) {  // Xvfb can refuse a connection transiently
    if (Display* display = XOpenDisplay(name)) {
      XCloseDisplay(display);
      seen = true;
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

void require_display() {
  if (!display_available())
    throw UsageError("cannot open an X display for rendering (DISPLAY is unset or unreachable); run under "
                     "`xvfb-run -a ledvae ...` or start Xvfb and set DISPLAY");
}

DisplayConnection::DisplayConnection() {
  const char* name = std::getenv("DISPLAY");
  for (int attempt = 0; attempt < 20 && name && *name && !display_; ++attempt) {
    display_ = XOpenDisplay(name);
    if (!display_) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!display_) require_display();  // throws the one-line message
  if (!display_) throw UsageError("cannot open the X display " + std::string(name ? name : ""));
}

DisplayConnection::~DisplayConnection() {
  if (display_) XCloseDisplay(static_cast<Display*>(display_));
}

}  // namespace ledvae
