// Everything that touches VTK: flying edges on a borrowed buffer, and the mesh writers and
// readers. One translation unit, so that VTK's headers are compiled once and stay out of
// every public header.
#include <vtkCellArray.h>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkShortArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <Eigen/Core>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"
#include "lamina/roi/isosurface.hpp"
#include "lamina/roi/mesh.hpp"

namespace lamina::roi {
namespace {

static_assert(sizeof(short) == sizeof(std::int16_t),
              "vtkShortArray must be able to borrow int16 voxels");

// Collects VTK's error messages instead of letting vtkOutputWindow print them, so that a
// failure becomes one exception with the reason in it.
class VtkErrors {
 public:
  explicit VtkErrors(vtkObject* watched) {
    callback_->SetClientData(this);
    callback_->SetCallback([](vtkObject*, unsigned long, void* client, void* call_data) {
      auto* self = static_cast<VtkErrors*>(client);
      if (call_data) self->message_ = static_cast<const char*>(call_data);
      self->failed_ = true;
    });
    watched->AddObserver(vtkCommand::ErrorEvent, callback_);
    watched->AddObserver(vtkCommand::WarningEvent, callback_);
  }
  bool failed() const { return failed_; }
  std::string message() const {
    std::string m = message_;
    while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
    std::replace(m.begin(), m.end(), '\n', ' ');
    return m.empty() ? "no reason given" : m;
  }

 private:
  vtkNew<vtkCallbackCommand> callback_;
  std::string message_;
  bool failed_ = false;
};

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

[[noreturn]] void unknown_extension(const std::string& path) {
  throw core::InvalidArgument("mesh file '" + path + "': unknown extension '" + extension_of(path) +
                              "' (use .stl, .ply or .vtp)");
}

// Copies the triangles of `polys` (every cell must be a triangle).
void copy_triangles(vtkCellArray* polys, std::vector<std::uint32_t>& out, const std::string& what) {
  const vtkIdType cells = polys->GetNumberOfCells();
  out.resize(static_cast<std::size_t>(cells) * 3);
  if (polys->GetNumberOfConnectivityIds() != cells * 3) {
    throw std::runtime_error(what + ": the surface contains cells that are not triangles");
  }
  if (polys->IsStorage64Bit()) {
    const auto* ids = polys->GetConnectivityArray64()->GetPointer(0);
    std::transform(ids, ids + cells * 3, out.begin(),
                   [](vtkTypeInt64 id) { return static_cast<std::uint32_t>(id); });
  } else {
    const auto* ids = polys->GetConnectivityArray32()->GetPointer(0);
    std::transform(ids, ids + cells * 3, out.begin(),
                   [](vtkTypeInt32 id) { return static_cast<std::uint32_t>(id); });
  }
}

vtkSmartPointer<vtkPolyData> to_polydata(const Mesh& mesh) {
  vtkNew<vtkFloatArray> coords;
  coords->SetNumberOfComponents(3);
  coords->SetNumberOfTuples(static_cast<vtkIdType>(mesh.vertex_count()));
  std::copy(mesh.vertices_mm.begin(), mesh.vertices_mm.end(), coords->GetPointer(0));
  vtkNew<vtkPoints> points;
  points->SetData(coords);
  vtkNew<vtkTypeInt64Array> offsets, connectivity;
  offsets->SetNumberOfValues(static_cast<vtkIdType>(mesh.triangle_count() + 1));
  for (std::size_t t = 0; t <= mesh.triangle_count(); ++t)
    offsets->SetValue(static_cast<vtkIdType>(t), 3 * t);
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(mesh.triangles.size()));
  std::copy(mesh.triangles.begin(), mesh.triangles.end(), connectivity->GetPointer(0));
  vtkNew<vtkCellArray> polys;
  polys->SetData(offsets, connectivity);
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

}  // namespace

Mesh isosurface(const imaging::Volume& volume, double isovalue) {
  if (!std::isfinite(isovalue)) throw core::InvalidArgument("isosurface: isovalue is not finite");
  const auto& d = volume.dims();
  // Borrow the voxels (save = 1: VTK never frees them); the filter only reads its input.
  vtkNew<vtkShortArray> scalars;
  scalars->SetNumberOfComponents(1);
  scalars->SetArray(const_cast<short*>(reinterpret_cast<const short*>(volume.data())),
                    static_cast<vtkIdType>(volume.voxel_count()), 1);
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(d[0]), static_cast<int>(d[1]), static_cast<int>(d[2]));
  image->SetOrigin(0.0, 0.0, 0.0);  // index space; physical mapping below
  image->SetSpacing(1.0, 1.0, 1.0);
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> flying_edges;
  VtkErrors errors(flying_edges);
  flying_edges->SetInputData(image);
  flying_edges->SetValue(0, isovalue);
  // Only positions and triangles travel on; normals and scalars would cost time for nothing.
  flying_edges->ComputeNormalsOff();
  flying_edges->ComputeGradientsOff();
  flying_edges->ComputeScalarsOff();
  flying_edges->Update();
  if (errors.failed())
    throw std::runtime_error("isosurface: vtkFlyingEdges3D failed: " + errors.message());

  vtkPolyData* surface = flying_edges->GetOutput();
  Mesh mesh;
  const vtkIdType n_points = surface->GetNumberOfPoints();
  if (n_points == 0) return mesh;
  mesh.vertices_mm.resize(static_cast<std::size_t>(n_points) * 3);
  const Eigen::Matrix4d T = volume.T_image_voxel();
  const Eigen::Matrix3d M = T.block<3, 3>(0, 0);
  const Eigen::Vector3d o = T.block<3, 1>(0, 3);
  vtkPoints* points = surface->GetPoints();
  const auto put = [&](vtkIdType p, double i, double j, double k) {
    const Eigen::Vector3d q = M * Eigen::Vector3d(i, j, k) + o;
    for (int a = 0; a < 3; ++a)
      mesh.vertices_mm[3 * static_cast<std::size_t>(p) + a] = static_cast<float>(q[a]);
  };
  // Flying edges writes float points for integer input; read them directly (no virtual call
  // per point), and fall back to the generic accessor for any other precision.
  if (auto* xyz = vtkFloatArray::SafeDownCast(points->GetData())) {
    const float* f = xyz->GetPointer(0);
    for (vtkIdType p = 0; p < n_points; ++p) put(p, f[3 * p], f[3 * p + 1], f[3 * p + 2]);
  } else {
    for (vtkIdType p = 0; p < n_points; ++p) {
      double idx[3];
      points->GetPoint(p, idx);
      put(p, idx[0], idx[1], idx[2]);
    }
  }
  copy_triangles(surface->GetPolys(), mesh.triangles, "isosurface");
  return mesh;
}

void save_mesh(const Mesh& mesh, const std::string& path) {
  const std::string ext = extension_of(path);
  if (ext != ".stl" && ext != ".ply" && ext != ".vtp") unknown_extension(path);
  if (mesh.empty())
    throw core::InvalidArgument("mesh file '" + path + "': the mesh has no triangles");
  const auto poly = to_polydata(mesh);
  const auto write = [&](auto& writer) {
    VtkErrors errors(writer);
    writer->SetFileName(path.c_str());
    writer->SetInputData(poly);
    const int ok = writer->Write();
    if (!ok || errors.failed() || writer->GetErrorCode() != 0) {
      throw std::runtime_error("cannot write mesh file '" + path + "': " + errors.message());
    }
  };
  if (ext == ".stl") {
    vtkNew<vtkSTLWriter> writer;
    writer->SetFileTypeToBinary();
    writer->SetHeader("SPACE=LPS lamina roi mesh, mm");
    write(writer);
  } else if (ext == ".ply") {
    vtkNew<vtkPLYWriter> writer;
    writer->SetFileTypeToBinary();
    writer->AddComment("SPACE=LPS");
    write(writer);
  } else {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetDataModeToAppended();
    writer->SetCompressorTypeToZLib();
    write(writer);
  }
}

Mesh load_mesh(const std::string& path) {
  const std::string ext = extension_of(path);
  if (ext != ".stl" && ext != ".ply" && ext != ".vtp") unknown_extension(path);
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error("cannot read mesh file '" + path + "'");
  vtkSmartPointer<vtkPolyData> poly;
  const auto read = [&](auto& reader) {
    VtkErrors errors(reader);
    reader->SetFileName(path.c_str());
    reader->Update();
    if (errors.failed())
      throw std::runtime_error("cannot read mesh file '" + path + "': " + errors.message());
    poly = reader->GetOutput();
  };
  if (ext == ".stl") {
    vtkNew<vtkSTLReader> reader;
    read(reader);
  } else if (ext == ".ply") {
    vtkNew<vtkPLYReader> reader;
    read(reader);
  } else {
    vtkNew<vtkXMLPolyDataReader> reader;
    read(reader);
  }
  Mesh mesh;
  const vtkIdType n = poly->GetNumberOfPoints();
  mesh.vertices_mm.resize(static_cast<std::size_t>(n) * 3);
  for (vtkIdType p = 0; p < n; ++p) {
    double x[3];
    poly->GetPoint(p, x);
    for (int a = 0; a < 3; ++a)
      mesh.vertices_mm[3 * static_cast<std::size_t>(p) + a] = static_cast<float>(x[a]);
  }
  copy_triangles(poly->GetPolys(), mesh.triangles, "mesh file '" + path + "'");
  return mesh;
}

}  // namespace lamina::roi
