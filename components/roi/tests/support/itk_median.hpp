// itk::MedianImageFilter (radius 1) as the reference the hand-written median must equal, for
// the tests and the benchmark. ITK stays in itk_median.cpp, the only ITK translation unit of
// the roi component.
#pragma once

#include <cstdint>

#include "lamina/imaging/volume.hpp"

namespace lamina::roi::reference {

// work_units 0 = ITK's default (the global thread pool, 2 threads on this machine).
void itk_median3x3x3(const std::int16_t* in, const imaging::Dims& dims, std::int16_t* out,
                     unsigned work_units = 0);
imaging::Volume itk_median3x3x3(const imaging::Volume& in, unsigned work_units = 0);

}  // namespace lamina::roi::reference
