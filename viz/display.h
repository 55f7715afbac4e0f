// Offscreen rendering needs an X display with Debian's VTK. require_display() throws a one-line
// UsageError that says how to fix it (xvfb-run -a ...) instead of letting VTK crash.
#pragma once

namespace ledvae {

bool display_available();
void require_display();

// An open X display for one render window, handed to VTK so that it does not open (and, on a
// transient failure, abort on) its own connection. Retries briefly; UsageError as require_display().
class DisplayConnection {
 public:
  DisplayConnection();
  ~DisplayConnection();
  DisplayConnection(const DisplayConnection&) = delete;
  DisplayConnection& operator=(const DisplayConnection&) = delete;
  void* handle() const { return display_; }

 private:
  void* display_ = nullptr;
};

}  // namespace ledvae
