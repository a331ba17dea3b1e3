#include "lamina/imaging/window.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {

void Window::validate() const {
  if (!std::isfinite(level) || !std::isfinite(width) || !(width > 0.0)) {
    throw core::InvalidArgument(
        "Window: level must be finite and width finite and > 0, got level " +
        std::to_string(level) + ", width " + std::to_string(width));
  }
}

double Window::gray(double x) const {
  validate();
  const double g = (x - (level - width / 2.0)) / width;
  return std::clamp(g, 0.0, 1.0);
}

double Window::intensity_at_gray(double g) const {
  validate();
  if (!(g >= 0.0 && g <= 1.0)) {
    throw core::InvalidArgument("Window::intensity_at_gray: g must be in [0, 1], got " +
                                std::to_string(g));
  }
  return level - width / 2.0 + g * width;
}

}  // namespace lamina::imaging
