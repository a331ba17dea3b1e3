// Window level/width: the map from CT intensity to a 0..1 gray value used for the isosurface
// (reconstruction) and for the virtual force (velocity), exactly as METHOD.md §1:
//   g = clamp((x - (L - W/2)) / W, 0, 1).
#pragma once

namespace lamina::imaging {

struct Window {
  double level = 0.0;
  double width = 1.0;

  // Throws core::InvalidArgument unless width > 0 and both numbers are finite.
  void validate() const;
  // Gray value in [0, 1]. Validates first: a zero or negative width has no meaning and would
  // silently turn every voxel black or white.
  double gray(double x) const;
  // The intensity whose gray value is g (inverse of gray on the open window), e.g. the HU
  // isovalue for an isoline given on the 0..1 gray scale.
  double intensity_at_gray(double g) const;
};

// The paper's settings (Table 1 and Fig. 9).
namespace window_presets {
inline constexpr Window kReconstruction{690.0, 900.0};
// Isoline 170 on a 0..255 scale.
inline constexpr double kReconstructionIsolineGray = 170.0 / 255.0;
inline constexpr Window kVelocity{1150.0, 190.0};
}  // namespace window_presets

}  // namespace lamina::imaging
