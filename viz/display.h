// Offscreen rendering needs an X display with Debian's VTK. require_display() throws a one-line
// UsageError that says how to fix it (xvfb-run -a ...) instead of letting VTK crash.
#pragma once

namespace ledvae {

bool display_available();
void require_display();

}  // namespace ledvae
