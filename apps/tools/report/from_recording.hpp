// `lamina report --recording FILE`: the run report rebuilt from a flight recording alone.
// Everything the report needs is taken from the recorded samples: the volume (VolumeInfo +
// chunks), the box, the verified GrindingPath, the Registration, RobotState (force, tool path),
// MotionStatus, SafetyEvents, and the stage timings from arrival times. The bone left after
// grinding is not a DDS topic: without --ground it is rebuilt by sweeping the simulator's
// grinding model along the recorded tool path, placed with the recorded registration (so the
// registration's own error is not in that margin; a post-grinding scan given as --ground is).
#pragma once

#include <ostream>
#include <string>

namespace lamina::tools {

struct RecordingReportOptions {
  std::string recording;
  std::string out;
  std::string
      ground;  // optional: the volume after grinding (scan, or lamina sim ur5 --save-volume)
  bool phantom_truth = false;
  double margin_step_mm = 0.25;
};

// 0 written; 1 the recording lacks what a report needs (named on `err`); a file that is not a
// recording throws RecordingError (exit 2).
int write_report_from_recording(const RecordingReportOptions& options, std::ostream& out,
                                std::ostream& err);

}  // namespace lamina::tools
