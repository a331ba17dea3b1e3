// The planner's JSON inputs: plan.json as `lamina report` reads it (first byte even) and the
// registration JSON of `lamina plan --registration` (odd). Documented outcome:
// lamina::core::InvalidArgument "<source>: <field>: <why>".
#include "lamina/core/errors.hpp"
#include "lamina/planner/plan_files.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

using namespace lamina::planner;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if (data[0] % 2 == 0) {
      const PlanSummary p = plan_summary_from_json(text, "plan.json");
      if (p.cut_tips_image_mm.size() > p.waypoint_count) std::abort();
      for (const auto& t : p.cut_tips_image_mm) {
        if (!t.allFinite()) std::abort();
      }
    } else {
      const RegistrationInput r = registration_from_json(text, "registration.json", 0, "r");
      if (!r.T_robot_image.allFinite()) std::abort();
    }
  } catch (const lamina::core::InvalidArgument&) {}
  return 0;
}
