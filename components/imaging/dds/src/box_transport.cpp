#include "lamina/imaging_dds/box_transport.hpp"

#include <cstdlib>

namespace lamina::imaging {

BoundingBox box_from_idl(const lamina::BoundingBox& s) {
  BoundingBox b;
  b.box_id = s.box_id().to_string();
  for (int i = 0; i < 6; ++i) b.bounds_mm[static_cast<size_t>(i)] = s.bounds_mm()[static_cast<size_t>(i)];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) b.T_image_box(r, c) = s.T_image_box().m()[static_cast<size_t>(4 * r + c)];
  }
  return b;
}

lamina::BoundingBox box_to_idl(const BoundingBox& b, std::uint32_t revision, const std::string& volume_id) {
  lamina::BoundingBox s;
  s.box_id(b.box_id);
  s.revision(revision);
  s.volume_id(volume_id);
  for (int i = 0; i < 6; ++i) s.bounds_mm()[static_cast<size_t>(i)] = b.bounds_mm[static_cast<size_t>(i)];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s.T_image_box().m()[static_cast<size_t>(4 * r + c)] = b.T_image_box(r, c);
  }
  s.header().frame_id("I");
  return s;
}

std::string derived_volume_id(const std::string& box_id, std::uint32_t revision) {
  return box_id + "@" + std::to_string(revision);
}

long long revision_of_derived_volume(const std::string& volume_id) {
  const auto at = volume_id.rfind('@');
  if (at == std::string::npos || at + 1 >= volume_id.size()) return -1;
  char* end = nullptr;
  const long long v = std::strtoll(volume_id.c_str() + at + 1, &end, 10);
  return (end && *end == '\0' && v >= 0) ? v : -1;
}

}  // namespace lamina::imaging
