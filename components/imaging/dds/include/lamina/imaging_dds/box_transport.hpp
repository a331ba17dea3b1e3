// The surgeon's bounding box between its IDL form (lamina::BoundingBox, T_image_box row-major)
// and imaging::BoundingBox. Glue shared by every component that reads or writes boxes.
#pragma once

#include <cstdint>
#include <string>

#include "imaging.h"
#include "lamina/imaging/bounding_box.hpp"

namespace lamina::imaging {

BoundingBox box_from_idl(const lamina::BoundingBox& sample);
lamina::BoundingBox box_to_idl(const BoundingBox& box, std::uint32_t revision,
                               const std::string& volume_id = "");

// The id a component gives a volume derived from a box (the filtered ROI): "<box_id>@<revision>",
// so consumers can tell which box edit a volume belongs to. The box id is cut to fit the IDL's
// 64 characters; the revision never is.
std::string derived_volume_id(const std::string& box_id, std::uint32_t revision);
// The box revision a derived volume id names, or -1 when the id is not of that form.
long long revision_of_derived_volume(const std::string& volume_id);

}  // namespace lamina::imaging
