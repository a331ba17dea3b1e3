// A deterministic, analytic CT-like phantom of a lumbar vertebra segment with a registration
// block, plus its ground truth, so that every imaging and registration algorithm can be tested
// against known answers (STYLE.md: "the phantom's analytic geometry").
//
// Frames (METHOD.md conventions, T_AB maps B coordinates into A):
//   I  physical image frame (LPS, mm): +x patient left, +y posterior, +z superior.
//   A  the phantom's anatomical frame (mm): +x_A = patient left, +y_A = inferior (caudal),
//      +z_A = posterior, i.e. the lamina's outward normal. The lamina is a height field over
//      (x_A, y_A): upper (posterior) surface z_A = upper_surface_z(x, y), lower (anterior,
//      canal side) surface z_A = lower_surface_z(x, y).
//   M_R the registration block's marker frame (ball coordinates are given in it).
// The model is defined analytically in physical space; voxels are obtained by evaluating it at
// the voxel centres' physical positions (supersampled at tissue boundaries for partial volume),
// so any spacing (anisotropic) and any direction (oblique) give the same anatomy in frame I.
// It lives on the ground floor (imaging) so that every component's tests can use it; writing
// it to files (ITK) is the volume component's job (lamina/volume/phantom_files.hpp).
#pragma once

#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/volume.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

namespace lamina::imaging {

struct PhantomOptions {
  Eigen::Vector3d spacing_mm = Eigen::Vector3d::Constant(0.3);
  // Voxel axes in frame I (orthonormal columns); not identity gives an oblique volume.
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  // Field of view along the three voxel axes, centred on the anatomy.
  Eigen::Vector3d fov_mm = Eigen::Vector3d(60.0, 60.0, 50.0);
  double noise_sigma_hu = 20.0;  // Gaussian, per voxel
  std::uint64_t seed = 1;
  double blur_sigma_mm = 0.2;  // isotropic Gaussian (scanner PSF); 0 = none
  bool metal_streaks = false;  // radial streak artefacts around the steel balls
  int supersampling = 2;       // subsamples per axis at tissue boundaries (1 = none)

  // Throws core::InvalidArgument naming the bad field.
  void validate() const;
};

// Helpers for command lines: "0.3" or "0.3,0.3,0.5" (mm); a rotation about an axis.
Eigen::Vector3d parse_spacing_mm(const std::string& text);
Eigen::Matrix3d rotation_about_axis(const Eigen::Vector3d& axis, double angle_deg);

enum class Region : std::uint8_t {
  kAir = 0,
  kSoft,        // soft tissue, muscle, disc, epidural fat
  kFlavum,      // ligamentum flavum
  kCanal,       // spinal canal (CSF)
  kCancellous,  // trabecular bone core
  kCortical,    // 1 mm cortical shell
  kBlock,       // radiolucent plastic of the registration block
  kBall,        // steel ball
};
const char* to_string(Region region);

// Nominal (noise-free, unblurred) intensities, HU.
struct PhantomIntensities {
  static constexpr double kAir = -1000.0;
  static constexpr double kSoft = 40.0;
  static constexpr double kFlavum = 65.0;
  static constexpr double kCanal = 10.0;
  static constexpr double kCancellousMin = 160.0;  // pores
  static constexpr double kCancellousMax = 440.0;  // trabeculae
  static constexpr double kCortical = 1400.0;
  static constexpr double kBlock = -80.0;
  static constexpr double kBall = 3000.0;
};

class PhantomModel {
 public:
  explicit PhantomModel(const PhantomOptions& options = {});

  const PhantomOptions& options() const { return options_; }

  // --- Lamina surfaces, frame A (mm). Valid wherever lamina_exists_at(x, y).
  double upper_surface_z(double x_anat_mm, double y_anat_mm) const;
  double lower_surface_z(double x_anat_mm, double y_anat_mm) const;
  double lamina_thickness_mm(double x_anat_mm, double y_anat_mm) const;  // 2..6 mm
  // The lamina occupies |x_A| <= lamina_half_width_mm(), |y_A| <= lamina_half_length_mm();
  // rays outside that footprint must miss it.
  bool lamina_exists_at(double x_anat_mm, double y_anat_mm) const;
  static constexpr double lamina_half_width_mm() { return 16.0; }
  static constexpr double lamina_half_length_mm() { return 9.0; }
  static constexpr double cortical_thickness_mm() { return 1.0; }
  static constexpr double ball_diameter_mm() { return 1.0; }

  // --- Frames.
  const Eigen::Matrix4d& T_image_anat() const { return T_image_anat_; }
  const Eigen::Matrix4d& T_image_markerR() const { return T_image_markerR_; }
  Eigen::Vector3d anat_to_image(const Eigen::Vector3d& p_anat_mm) const;
  Eigen::Vector3d image_to_anat(const Eigen::Vector3d& p_image_mm) const;
  // The lamina's outward (posterior) normal +z_A, in frame I.
  Eigen::Vector3d up_direction_image() const;

  // --- Regions and intensities (noise-free, sharp).
  Region region_at_anat(const Eigen::Vector3d& p_anat_mm) const;
  Region region_at_image(const Eigen::Vector3d& p_image_mm) const;
  double hu_at_anat(const Eigen::Vector3d& p_anat_mm) const;

  // --- Registration block.
  const std::array<Eigen::Vector3d, 6>& ball_centres_marker_mm() const { return balls_marker_; }
  std::array<Eigen::Vector3d, 6> ball_centres_image_mm() const;
  // Block extent in frame M_R: [0, x] x [0, y] x [0, z].
  static Eigen::Vector3d block_size_mm() { return Eigen::Vector3d(13.0, 20.0, 11.0); }

  // --- Voxel grid.
  const Dims& dims() const { return dims_; }
  const Eigen::Vector3d& origin_mm() const { return origin_mm_; }
  Eigen::Matrix4d T_image_voxel() const;

  // Box over the central part of the left hemilamina (clear of the spinous process and the
  // pedicles, so every light inside its footprint hits the lamina and nothing else), +z_box =
  // +z_A, with 3 mm margin above the highest upper and below the lowest lower surface point.
  BoundingBox default_box() const;

  // Everything needed to re-evaluate the ground truth (see README, "ground_truth.json").
  std::string ground_truth_json() const;

 private:
  double cancellous_hu(const Eigen::Vector3d& p_anat_mm) const;
  Region classify(const Eigen::Vector3d& p_anat_mm) const;

  PhantomOptions options_;
  Eigen::Matrix4d T_image_anat_;
  Eigen::Matrix4d T_anat_image_;
  Eigen::Matrix4d T_anat_markerR_;
  Eigen::Matrix4d T_markerR_anat_;
  Eigen::Matrix4d T_image_markerR_;
  std::array<Eigen::Vector3d, 6> balls_marker_;
  std::array<Eigen::Vector3d, 6> balls_anat_;
  Dims dims_{};
  Eigen::Vector3d origin_mm_;
};

// Voxelises the model (deterministic for a given options.seed, whatever the thread count).
Volume generate_phantom(const PhantomOptions& options);
Volume generate_phantom(const PhantomModel& model);

}  // namespace lamina::imaging
