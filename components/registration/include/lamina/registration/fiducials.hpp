// Automatic localisation of the registration block's steel balls in a CT / C-arm volume and
// their matching to the block model (METHOD §4, paper Fig. 6), with no clicking.
//
// Detection, in the volume's physical frame I (so oblique and anisotropic volumes work):
//  1. Threshold: voxels >= threshold_hu (default 1000 HU). Steel reads ~3000 HU, but a 1 mm
//     ball's brightest voxel falls to ~1400-2500 HU through partial volume and blur once the
//     voxels reach 0.4-0.5 mm (measured on the phantom), i.e. into the range of cortical bone
//     (~1400 HU, up to ~1800 HU in real CT). So intensity alone cannot separate them; 1000 HU
//     is above everything that is not metal or cortical bone (soft tissue, trabecular bone
//     <= ~450 HU, the plastic block), and the shape does the rest: cortical bone above the
//     threshold forms large connected sheets that step 3 rejects, and any small bone speck
//     that passes is an extra candidate that the matcher leaves over.
//  2. Connected components with 26-connectivity (a ball sampled obliquely may touch its
//     neighbours only at corners).
//  3. Size and compactness filter: a ball's above-threshold core is at most a little larger
//     than the ball (blur); components whose physical volume exceeds max_volume_mm3 or whose
//     voxel centres lie further than max_radius_mm from their centroid are metal of another
//     shape (a screw, a streak) or bone, not a ball.
//  4. Sub-voxel centroid: in a sphere of radius window_radius_mm about the component, the
//     background b is the median intensity of the shell just outside the window, and each
//     voxel is weighted by max(0, I - L) with L = b + level_fraction * (peak - b). The level
//     removes noise and neighbouring tissue (soft tissue outside the plastic block would
//     otherwise pull the centroid by ~0.1 mm), and because the blurred ball is symmetric the
//     truncated weights keep its centre. Positions are averaged in physical coordinates
//     (Volume::index_to_physical); the window is re-centred until the centroid moves by less
//     than 1e-4 mm.
// Matching: every assignment of model balls to distinct candidates whose pairwise distances
// agree with the model's within distance_tolerance_mm (a depth-first search with pruning: for
// six balls at most 720 assignments, extra candidates are allowed) is fitted rigidly; the best
// one is accepted if its RMS residual is at most max_fit_rms_mm and no other assignment also
// reaches that bound (otherwise the match is ambiguous and refused).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

#include "lamina/imaging/volume.hpp"
#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

struct FiducialDetectionOptions {
  double threshold_hu = 1000.0;
  double ball_diameter_mm = 1.0;
  double max_volume_mm3 = 2.0;    // ~4x the volume of a 1 mm ball (0.52 mm^3)
  double max_radius_mm = 1.0;     // voxel centres from the component centroid
  double window_radius_mm = 1.5;  // centroid window: ball radius + 1 mm for blur and partial volume
  double level_fraction = 0.2;
  std::size_t max_candidates =
      64;  // more bright compact blobs than this is not a registration block
};

struct FiducialCandidate {
  Eigen::Vector3d position_image_mm = Eigen::Vector3d::Zero();  // sub-voxel centroid, frame I
  std::size_t voxel_count = 0;                                  // above threshold
  double volume_mm3 = 0.0;
  double peak_hu = 0.0;
  double background_hu = 0.0;
};

struct RejectedComponent {
  Eigen::Vector3d centroid_image_mm = Eigen::Vector3d::Zero();
  std::size_t voxel_count = 0;
  std::string reason;
};

struct FiducialDetection {
  std::vector<FiducialCandidate> candidates;
  std::vector<RejectedComponent> rejected;
};

// Throws RegistrationError("options", ...) for non-finite or non-positive options and
// ("volume", ...) when more than max_candidates compact blobs are found.
FiducialDetection detect_fiducials(const imaging::Volume& volume,
                                   const FiducialDetectionOptions& options = {});

struct FiducialMatchOptions {
  double distance_tolerance_mm = 0.5;  // pruning only; the model's distances differ by >= 0.39 mm
  double max_fit_rms_mm = 0.5;         // a correct match of 1 mm balls fits to ~0.1 mm
  PointSetLimits limits;
};

struct FiducialMatch {
  std::vector<std::size_t> candidate_of_model;  // index into the candidates, per model point
  Points image_mm;                              // matched candidates, in model order
  PairedRegistration fit;                       // T_target_source = T_image_model
  double second_best_rms_mm = -1.0;             // -1 when no other assignment was consistent
  std::size_t consistent_assignments = 0;
};

// Throws RegistrationError: "block_model_mm" for a degenerate model, "fiducials" when fewer
// candidates than model points were found, when no assignment is consistent or fits, or when
// the match is ambiguous; the message says which and by how much.
FiducialMatch match_fiducials(const Points& candidates_image_mm, const Points& model_mm,
                              const FiducialMatchOptions& options = {});

struct LocatedFiducials {
  FiducialDetection detection;
  FiducialMatch match;
};

// Detection followed by matching to the block model (ball centres in the marker frame M_R).
LocatedFiducials locate_block_fiducials(const imaging::Volume& volume,
                                        const Points& model_markerR_mm,
                                        const FiducialDetectionOptions& detection = {},
                                        const FiducialMatchOptions& matching = {});

}  // namespace lamina::registration
