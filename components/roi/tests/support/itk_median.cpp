#include "itk_median.hpp"

#include <itkImage.h>
#include <itkImportImageFilter.h>
#include <itkMedianImageFilter.h>

#include <algorithm>

namespace lamina::roi::reference {

void itk_median3x3x3(const std::int16_t* in, const imaging::Dims& dims, std::int16_t* out,
                     unsigned work_units) {
  using Image = itk::Image<std::int16_t, 3>;
  // Wrap the caller's buffer (no copy); geometry is irrelevant to the median.
  auto import = itk::ImportImageFilter<std::int16_t, 3>::New();
  itk::ImportImageFilter<std::int16_t, 3>::SizeType size;
  for (unsigned a = 0; a < 3; ++a) size[a] = dims[a];
  itk::ImportImageFilter<std::int16_t, 3>::RegionType region;
  region.SetSize(size);
  import->SetRegion(region);
  const std::size_t n = std::size_t{dims[0]} * dims[1] * dims[2];
  import->SetImportPointer(const_cast<std::int16_t*>(in), n, false);
  auto median = itk::MedianImageFilter<Image, Image>::New();
  median->SetInput(import->GetOutput());
  Image::SizeType radius;
  radius.Fill(1);
  median->SetRadius(radius);
  if (work_units > 0) median->SetNumberOfWorkUnits(work_units);
  median->Update();
  const std::int16_t* result = median->GetOutput()->GetBufferPointer();
  std::copy(result, result + n, out);
}

imaging::Volume itk_median3x3x3(const imaging::Volume& in, unsigned work_units) {
  imaging::Volume out(in.dims(), in.spacing_mm(), in.origin_mm(), in.direction(), std::int16_t{0});
  itk_median3x3x3(in.data(), in.dims(), out.data(), work_units);
  return out;
}

}  // namespace lamina::roi::reference
