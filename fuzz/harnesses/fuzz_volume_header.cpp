// The volume readers (`lamina info`, the volume component) on arbitrary files. Built twice:
// fuzz_volume_header (the first byte chooses NRRD, NIfTI, NIfTI behind gzip, MetaImage; for
// .nii.gz the rest is gzip-compressed here, so the NIfTI header behind the gzip layer is what
// mutates) and fuzz_volume_dicom (LAMINA_FUZZ_DICOM: the input split into one to three slice
// files of one folder, read with GDCM in this process: LoadOptions::dicom_parse_in_child off, so
// that an abort inside GDCM is a finding and GDCM's coverage guides the fuzzer; in the shipped
// reader the child process would turn that abort into an error). Documented outcome: VolumeError
// naming the path, and never more memory than the header's voxels within LoadOptions::max_voxels
// (lowered here so that libFuzzer's RSS limit catches any allocation the header alone could
// trigger).
#include <fuzzer/FuzzedDataProvider.h>

#include "lamina/volume/volume_io.hpp"

#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using namespace lamina;

namespace {
const fs::path& work_dir() {
  static const fs::path dir = [] {
    const char* shm = "/dev/shm";
    fs::path d = fs::path(fs::exists(shm) ? shm : "/tmp") /
                 ("lamina-fuzz-volume-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

void write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void write_gz(const fs::path& p, const std::string& bytes) {
  gzFile gz = gzopen(p.c_str(), "wb1");
  if (gz == nullptr) {
    std::perror(p.c_str());
    std::abort();  // the harness's own folder is gone: not a finding
  }
  if (!bytes.empty()) gzwrite(gz, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(gz);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const fs::path& dir = work_dir();
  fs::create_directories(dir);  // again each time: a clean-up of /dev/shm must not break the run
  std::string path;
#ifdef LAMINA_FUZZ_DICOM
  FuzzedDataProvider in(data, size);
  const int selector = 4;
#else
  FuzzedDataProvider in(data + 1, size - 1);
  const int selector = data[0] % 4;
#endif
  switch (selector) {
    case 0:
      path = (dir / "v.nrrd").string();
      write(path, in.ConsumeRemainingBytesAsString());
      break;
    case 1:
      path = (dir / "v.nii").string();
      write(path, in.ConsumeRemainingBytesAsString());
      break;
    case 2:
      path = (dir / "v.nii.gz").string();
      write_gz(path, in.ConsumeRemainingBytesAsString());
      break;
    case 3:
      path = (dir / "v.mha").string();
      write(path, in.ConsumeRemainingBytesAsString());
      break;
    default: {
      const fs::path series = dir / "dicom";
      fs::remove_all(series);
      fs::create_directories(series);
      const int files = in.ConsumeIntegralInRange<int>(1, 3);
      for (int i = 0; i < files; ++i) {
        const std::string bytes = i + 1 < files ? in.ConsumeRandomLengthString(1 << 16)
                                                : in.ConsumeRemainingBytesAsString();
        write(series / ("slice" + std::to_string(i) + ".dcm"), bytes);
      }
      path = series.string();
      break;
    }
  }
  volume::LoadOptions options;
  options.max_voxels = std::uint64_t{1} << 22;  // 8 MiB of int16
#ifdef LAMINA_FUZZ_DICOM
  options.dicom_parse_in_child = false;
#endif
  try {
    const imaging::Volume v = volume::load_volume(path, options);
    (void)v;
  } catch (const volume::VolumeError&) {}
  return 0;
}
