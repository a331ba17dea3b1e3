// The one error type of the registration library: a caller's input that cannot give a
// trustworthy registration (too few points, NaN, degenerate geometry, too similar poses, an
// ambiguous fiducial match). The message says why; field() names the input that is at fault so
// that the `lamina register` command can print "error: <field>: <why>" and exit 2.
#pragma once

#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::registration {

class RegistrationError : public core::Error {
 public:
  RegistrationError(std::string field, const std::string& why)
      : core::Error(field + ": " + why), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

}  // namespace lamina::registration
