// What the console's browser and server say to each other, without DDS (the glue maps these
// to and from the IDL samples).
//
// Browser -> server: one JSON object per WebSocket text message, {"type": ...}:
//   box      {"edit_id": n, "box_id": s, "bounds_mm": [xs,xe,ys,ye,zs,ze],
//             "T_image_box": [16 numbers, row-major]}   an edit of the bounding box
//   slice    {"axis": "axial"|"coronal"|"sagittal", "index": n}
//   stop     {}                                          the big stop button
//   rearm    {}                                          explicit re-arm of the safety monitors
//   execute  {"plan_hash": s}                            run the verified plan shown
// Anything else (not JSON, not an object, unknown type, a missing or wrong field, a box that
// fails imaging::BoundingBox::validate or is larger than kMaxBoxSideMm) is a ParseError with a
// one-line reason; the server answers {"type":"error","message":...} and carries on.
//
// Server -> browser: JSON text messages ({"type": "hello"|"box"|"box_ack"|"volume"|
// "registration"|"robot"|"motion"|"tools"|"safety_status"|"safety_event"|"stop_ack"|...}) and
// binary frames (encode_frame): meshes, sampled points, the path and slices as typed arrays.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"

namespace lamina::console {

// A box side longer than this (mm) is not a box over a lamina; larger than any CT too.
constexpr double kMaxBoxSideMm = 500.0;

enum class SliceAxis { kAxial, kCoronal, kSagittal };
const char* slice_axis_name(SliceAxis axis);

struct BoxEdit {
  std::uint64_t edit_id = 0;
  imaging::BoundingBox box;  // validated
};
struct SliceRequest {
  SliceAxis axis = SliceAxis::kAxial;
  long long index = 0;
};
struct StopRequest {};
struct RearmRequest {};
struct ExecuteRequest {
  std::string plan_hash;
};
// A tool's live pivot calibration (the registration component collects its poses).
struct CalibrateRequest {
  std::string tool_id;     // 1-63 characters
  double duration_s = 15;  // [1, 600]
};

// The tracker-to-robot registration by probe touches: the planner plans the tour, the
// registration component collects for up to duration_s (the surgeon runs the tour with execute).
struct RegisterRobotRequest {
  double duration_s = 120;  // [5, 600]
};

// Offset correction by contact: the planner plans the approach down the current plan's start
// (the surgeon runs it with execute); the registration component answers with the correction.
struct CorrectOffsetRequest {};

// The surgeon's speed override: a fraction of the planned speeds (the ur5_adapter sets the
// controller's speed slider over RTDE).
struct SpeedOverrideRequest {
  double fraction = 1.0;  // [0, 1]
};

using ClientMessage =
    std::variant<BoxEdit, SliceRequest, StopRequest, RearmRequest, ExecuteRequest, CalibrateRequest,
                 SpeedOverrideRequest, RegisterRobotRequest, CorrectOffsetRequest>;

struct ParseError {
  std::string message;
};

// Never throws: every problem is a ParseError.
std::variant<ClientMessage, ParseError> parse_client_message(const std::string& text);

// {"type":"error","message":...} (and the request type when known).
std::string error_message(const std::string& message, const std::string& request_type = "");

// A box as the browser gets it: {"box_id","revision","bounds_mm","T_image_box" (row-major),
// "volume_id","source"}.
nlohmann::json box_json(const imaging::BoundingBox& box, std::uint32_t revision,
                        const std::string& volume_id, const std::string& source);

// Binary frames: little-endian
//   bytes 0-3   "LMN1"
//   bytes 4-7   uint32 header length H
//   bytes 8..   H bytes of JSON header:
//               {"kind": ..., ..., "arrays": [{"name","dtype","count","offset"}]}
//   then each array, starting at its "offset" (from the frame start, a multiple of 8)
// so the browser wraps each array as a typed array over the frame's buffer without a copy.
enum class DType { kFloat32, kUint32, kInt16, kUint8 };
const char* dtype_name(DType t);
std::size_t dtype_size(DType t);

struct ArrayView {
  std::string name;
  DType dtype = DType::kFloat32;
  const void* data = nullptr;
  std::size_t count = 0;  // elements
};

std::string encode_frame(nlohmann::json header, const std::vector<ArrayView>& arrays);

// The inverse, for tests and tools: core::InvalidArgument for a frame that is cut, has a bad
// magic, a bad header or an array outside the frame.
struct DecodedArray {
  std::string name;
  DType dtype = DType::kFloat32;
  std::size_t count = 0;
  std::string bytes;
};
struct DecodedFrame {
  nlohmann::json header;
  std::vector<DecodedArray> arrays;
};
DecodedFrame decode_frame(const std::string& frame);

}  // namespace lamina::console
