#include "lamina/imaging_dds/box_transport.hpp"

#include <cstdlib>

#include "lamina/imaging_dds/geometry.hpp"

namespace lamina::imaging {

BoundingBox box_from_idl(const lamina::BoundingBox& s) {
  BoundingBox b;
  b.box_id = s.box_id().to_string();
  for (int i = 0; i < 6; ++i)
    b.bounds_mm[static_cast<size_t>(i)] = s.bounds_mm()[static_cast<size_t>(i)];
  b.T_image_box = transform_from_idl(s.T_image_box());
  return b;
}

lamina::BoundingBox box_to_idl(const BoundingBox& b, std::uint32_t revision,
                               const std::string& volume_id) {
  lamina::BoundingBox s;
  s.box_id(b.box_id);
  s.revision(revision);
  s.volume_id(volume_id);
  for (int i = 0; i < 6; ++i)
    s.bounds_mm()[static_cast<size_t>(i)] = b.bounds_mm[static_cast<size_t>(i)];
  transform_to_idl(b.T_image_box, s.T_image_box());
  s.header().frame_id("I");
  return s;
}

std::string derived_volume_id(const std::string& box_id, std::uint32_t revision) {
  // VolumeInfo.volume_id is string<64>: the box id is cut, never the revision.
  const std::string at_revision = "@" + std::to_string(revision);
  return box_id.substr(0, 64 - at_revision.size()) + at_revision;
}

long long revision_of_derived_volume(const std::string& volume_id) {
  const auto at = volume_id.rfind('@');
  if (at == std::string::npos || at + 1 >= volume_id.size()) return -1;
  char* end = nullptr;
  const long long v = std::strtoll(volume_id.c_str() + at + 1, &end, 10);
  return (end && *end == '\0' && v >= 0) ? v : -1;
}

}  // namespace lamina::imaging
