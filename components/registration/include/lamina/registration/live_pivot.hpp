// Pivot calibration from a live pose stream (issue 22, step 1): while the surgeon pivots a tool
// in a divot the tracker reports 20-60 poses a second, most of them nearly identical to their
// neighbours. LivePivot keeps them all, chooses the most diverse subset (greedy farthest point
// on the orientation: each pose added is the one furthest, in geodesic angle, from every pose
// already chosen, while that distance is at least min_pair_angle_deg; then, while the most
// alike pair by Eq. 3 is above max_jaccard, the later-chosen pose of that pair leaves, down to
// min_poses), calibrates that subset
// with calibrate_pivot (least squares, Eq. 3 diversity, condition number) and refuses a result
// whose residual says the tip did not stay on one point.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "lamina/registration/pivot.hpp"

namespace lamina::registration {

struct LivePivotOptions {
  std::size_t min_poses = 6;         // the paper's six, after the diversity selection
  std::size_t max_poses = 24;        // the subset solved
  double max_residual_rms_mm = 0.5;  // twice a Vicra's 0.25 mm RMS: more is a sliding tip
  // The tip's predicted uncertainty (1 sd along its worst direction, predicted_tip_sd_mm) at
  // most this: a sweep that leans too little leaves the tip unknown along the tool's axis even
  // when its poses pass the diversity checks (twist about the axis counts there too).
  double max_tip_sd_mm = 0.25;
  PivotOptions pivot;  // diversity limits (min_pair_angle_deg also spaces the subset)
};

struct LivePivotResult {
  bool accepted = false;
  std::string refusal;  // why not, when not accepted (what a surgeon can act on)
  PivotCalibration calibration;
  std::size_t poses_seen = 0;  // every pose added
  std::size_t poses_used = 0;  // the diverse subset calibrated
  double tip_sd_mm = 0;        // predicted_tip_sd_mm of the subset (0 when not computed)
};

// The least-squares pivot's predicted 1-sd uncertainty of the tip t (mm, along its worst
// direction) from the poses' geometry and the fit's 3-D residual RMS; infinity when the poses
// cannot determine t.
double predicted_tip_sd_mm(const std::vector<ToolPoseSample>& poses, double residual_rms_mm);

class LivePivot {
 public:
  explicit LivePivot(LivePivotOptions options = {});
  void add(const ToolPoseSample& pose);
  std::size_t size() const { return poses_.size(); }
  const std::vector<ToolPoseSample>& poses() const { return poses_; }
  void clear() { poses_.clear(); }
  // Never throws for bad data: a refusal says what was wrong.
  LivePivotResult finish() const;

  // The subset finish() calibrates (indices into the added poses, in the order chosen).
  std::vector<std::size_t> diverse_subset() const;

 private:
  LivePivotOptions options_;
  std::vector<ToolPoseSample> poses_;
};

}  // namespace lamina::registration
