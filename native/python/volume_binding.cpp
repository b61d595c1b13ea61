// _strata.volume_layers: a CT volume file -> one closed layer mesh per density threshold;
// volume_refine_mesh: the same smoothing and decimation for a layer mesh made by Blender (.vdb).
#include <cmath>
#include <cstdio>
#include <limits>

#include "binding.hpp"
#include "strata/volume.hpp"

namespace strata::py {
namespace {

bool parse_voxel_type(PyObject* module, PyObject* value, const char* name, VoxelType& out) {
  static const VoxelType types[] = {VoxelType::u8,  VoxelType::i8,  VoxelType::u16, VoxelType::i16,
                                    VoxelType::u32, VoxelType::i32, VoxelType::f32, VoxelType::f64};
  int index = 0;
  if (!read_choice(module, value, name, {"UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "FLOAT32", "FLOAT64"},
                   index))
    return false;
  out = types[index];
  return true;
}

// three finite numbers (positive ones when `positive`)
bool parse_triple(PyObject* module, PyObject* value, const char* name, double out[3], bool positive) {
  float values[3];
  if (!read_numbers(module, value, name, values, 3, 3)) return false;
  for (int i = 0; i < 3; ++i) {
    out[i] = values[i];
    if (positive && !(out[i] > 0))
      return fail(module, item_path(name, std::size_t(i)), "must be a positive number, got " + std::to_string(out[i]));
  }
  return true;
}

// raw_dimensions / dimensions: three whole numbers from 1 to the largest side
bool parse_dimensions(PyObject* module, PyObject* value, const char* name, int out[3]) {
  std::size_t count = 0;
  if (!read_list(module, value, name, 3, count, "whole numbers")) return false;
  if (count != 3) return fail(module, name, "must be 3 whole numbers (x, y, z), got " + std::to_string(count));
  for (std::size_t i = 0; i < 3; ++i) {
    PyObject* item = PySequence_GetItem(value, Py_ssize_t(i));
    const bool ok = item && read_int(module, item, item_path(name, i), out[i], 1, max_volume_side);
    Py_XDECREF(item);
    if (!ok) return false;
  }
  return true;
}

// smooth and max_triangles, shared by both mesh-making entry points
bool parse_refinement(PyObject* module, PyObject* smooth, PyObject* max_triangles, LayerOptions& out) {
  return (!smooth || read_int(module, smooth, "smooth", out.smooth_iterations, 0, max_smoothing_iterations)) &&
         (!max_triangles ||
          read_int(module, max_triangles, "max_triangles", out.max_triangles, 0, std::numeric_limits<int32_t>::max()));
}

PyObject* triple(const std::array<double, 3>& v) {
  return Py_BuildValue("(ddd)", v[0], v[1], v[2]);
}

PyDoc_STRVAR(volume_layers_doc,
             "volume_layers(path, thresholds, *, spacing=None, raw_dimensions=None, raw_type='UINT16',\n"
             "              raw_big_endian=False, raw_header=0, smooth=0, max_triangles=0, progress=None)\n"
             "              -> dict\n--\n\n"
             "Read a CT volume (a folder of TIFF slices, a multi-page .tif, MetaImage .mhd/.mha, or a\n"
             "headerless .raw with raw_dimensions=(nx, ny, nz) and raw_type) and extract one closed,\n"
             "outward-oriented layer mesh per density threshold (marching tetrahedra), outermost\n"
             "(lowest threshold) first; optional Taubin smoothing (`smooth` iterations) and decimation\n"
             "to `max_triangles` per layer. `spacing` (x, y, z) overrides the file's voxel size.\n"
             "Returns {'layers': [{'threshold', 'positions' (float32 x 3, in `unit`s), 'triangles'\n"
             "(int32 x 3), 'triangle_count'}], 'dimensions', 'spacing', 'origin', 'unit', 'value_range'}.\n"
             "Releases the GIL; pass a strata.Progress to watch and cancel it.");

PyObject* volume_layers_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"path", "thresholds", "spacing", "raw_dimensions", "raw_type", "raw_big_endian",
                                     "raw_header", "smooth", "max_triangles", "progress", nullptr};
    PyObject *path = nullptr, *thresholds_object = nullptr, *spacing_object = Py_None, *dims_object = Py_None,
             *raw_type = nullptr, *big_endian = nullptr, *raw_header = nullptr, *smooth = nullptr,
             *max_triangles = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOOOOOOO:volume_layers", const_cast<char**>(keywords), &path,
                                     &thresholds_object, &spacing_object, &dims_object, &raw_type, &big_endian,
                                     &raw_header, &smooth, &max_triangles, &progress_object))
      return nullptr;
    std::string file;
    if (!read_path(module, path, "path", file)) return nullptr;
    std::size_t count = 0;
    if (!read_list(module, thresholds_object, "thresholds", max_render_layers, count, "numbers")) return nullptr;
    std::vector<float> thresholds(count);
    if (!read_numbers(module, thresholds_object, "thresholds", thresholds.data(), 0, count)) return nullptr;
    LayerOptions options;
    if (!parse_refinement(module, smooth, max_triangles, options)) return nullptr;
    double spacing[3] = {0, 0, 0};
    const bool has_spacing = spacing_object != Py_None;
    if (has_spacing && !parse_triple(module, spacing_object, "spacing", spacing, true)) return nullptr;
    RawLayout layout;
    const bool raw = dims_object != Py_None;
    if (raw) {
      int dims[3];
      long long header = 0;
      if (!parse_dimensions(module, dims_object, "raw_dimensions", dims) ||
          (raw_type && !parse_voxel_type(module, raw_type, "raw_type", layout.type)) ||
          (big_endian && !read_bool(module, big_endian, "raw_big_endian", layout.big_endian)) ||
          (raw_header && !read_integer(module, raw_header, "raw_header", header, 0, max_raw_header_bytes)))
        return nullptr;
      layout.nx = dims[0];
      layout.ny = dims[1];
      layout.nz = dims[2];
      layout.header_bytes = static_cast<std::size_t>(header);
      if (has_spacing) layout.spacing = {spacing[0], spacing[1], spacing[2]};
    }
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Volume volume;
    std::vector<VolumeLayer> layers;
    float lo = 0, hi = 0;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&]() -> Status {
      if (raw)
        STRATA_TRY(read_raw_volume(file, layout, volume, nullptr));
      else
        STRATA_TRY(read_volume(file, volume, nullptr));
      if (has_spacing) volume.spacing = {spacing[0], spacing[1], spacing[2]};
      const auto range = std::minmax_element(volume.values.begin(), volume.values.end());
      lo = *range.first;
      hi = *range.second;
      return volume_layers(volume, thresholds, options, layers, progress);
    });
    if (!status.ok()) {
      if (status.code() == StatusCode::invalid_input && !volume.values.empty() &&
          status.message().find("no voxel reaches") != std::string::npos) {
        char range[96];
        std::snprintf(range, sizeof range, " (the volume's values run from %g to %g)", double(lo), double(hi));
        return raise_error(module, status.message() + range), nullptr;
      }
      return raise_status(module, status), nullptr;
    }
    PyObject* list = PyList_New(0);
    if (!list) return nullptr;
    for (const VolumeLayer& layer : layers) {
      PyObject* d = PyDict_New();
      const bool ok = d && set_item(d, "threshold", PyFloat_FromDouble(layer.threshold)) &&
                      set_item(d, "positions", vector_array(layer.mesh.positions, "f")) &&
                      set_item(d, "triangles", vector_array(layer.mesh.triangles, "i")) &&
                      set_item(d, "triangle_count", PyLong_FromSize_t(layer.mesh.triangle_count())) &&
                      PyList_Append(list, d) == 0;
      Py_XDECREF(d);
      if (!ok) {
        Py_DECREF(list);
        return nullptr;
      }
    }
    PyObject* result = PyDict_New();
    const bool ok = result && set_item(result, "layers", list) &&
                    set_item(result, "dimensions", Py_BuildValue("(iii)", volume.nx, volume.ny, volume.nz)) &&
                    set_item(result, "spacing", triple(volume.spacing)) && set_item(result, "origin", triple(volume.origin)) &&
                    set_item(result, "unit", PyUnicode_FromString(volume.unit.c_str())) &&
                    set_item(result, "value_range", Py_BuildValue("(dd)", double(lo), double(hi)));
    if (!ok) {
      Py_XDECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyDoc_STRVAR(volume_write_doc,
             "volume_write_metaimage(path, values, dimensions, *, spacing=(1, 1, 1), origin=(0, 0, 0),\n"
             "                       voxel_type='FLOAT32')\n--\n\n"
             "Write a volume (float32 values, x fastest) as MetaImage: `path` (.mhd) + a .raw next to it.");

PyObject* volume_write_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"path", "values", "dimensions", "spacing", "origin", "voxel_type", nullptr};
    PyObject *path = nullptr, *values_object = nullptr, *dims_object = nullptr, *spacing_object = Py_None,
             *origin_object = Py_None, *type_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO|$OOO:volume_write_metaimage", const_cast<char**>(keywords),
                                     &path, &values_object, &dims_object, &spacing_object, &origin_object, &type_object))
      return nullptr;
    std::string file;
    int dims[3];
    double spacing[3] = {1, 1, 1}, origin[3] = {0, 0, 0};
    VoxelType type = VoxelType::f32;
    if (!read_path(module, path, "path", file) || !parse_dimensions(module, dims_object, "dimensions", dims) ||
        (spacing_object != Py_None && !parse_triple(module, spacing_object, "spacing", spacing, true)) ||
        (origin_object != Py_None && !parse_triple(module, origin_object, "origin", origin, false)) ||
        (type_object && !parse_voxel_type(module, type_object, "voxel_type", type)))
      return nullptr;
    if (double(dims[0]) * dims[1] * dims[2] > double(max_volume_voxels))
      return fail(module, "dimensions", "more than the " + std::to_string(max_volume_voxels >> 20) +
                                            " M voxels Strata accepts"), nullptr;
    Volume volume;
    volume.nx = int(dims[0]);
    volume.ny = int(dims[1]);
    volume.nz = int(dims[2]);
    volume.spacing = {spacing[0], spacing[1], spacing[2]};
    volume.origin = {origin[0], origin[1], origin[2]};
    Buffer values;
    if (!values.acquire(module, values_object, "values", Element::float32, 1)) return nullptr;
    if (values.count() != volume.voxel_count())
      return fail(module, "values", "has " + std::to_string(values.count()) + " voxels but dimensions give " +
                                        std::to_string(volume.voxel_count())), nullptr;
    volume.values.assign(values.floats(), values.floats() + values.count());
    const Status status = run_without_gil(nullptr, [&] { return write_metaimage(file, volume, type); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    Py_RETURN_NONE;
  });
}

PyDoc_STRVAR(volume_refine_doc,
             "volume_refine_mesh(mesh, *, smooth=0, max_triangles=0, progress=None) -> dict\n\n"
             "A layer mesh made elsewhere (Blender's Volume to Mesh, for .vdb files) refined as volume_layers\n"
             "refines its own: `smooth` Taubin iterations, then edge-collapse decimation to at most\n"
             "`max_triangles` (0: keep every triangle). `mesh`: a dict of flat buffers with 'positions'\n"
             "(float32 xyz) and 'tri_vertices' (int32, 3 per triangle). Returns {'positions': array('f'),\n"
             "'triangles': array('i')}.");

PyObject* volume_refine_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "smooth", "max_triangles", "progress", nullptr};
    PyObject *mesh_object = nullptr, *smooth_object = nullptr, *max_object = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$OOO:volume_refine_mesh", const_cast<char**>(keywords),
                                     &mesh_object, &smooth_object, &max_object, &progress_object))
      return nullptr;
    LayerOptions options;
    if (!parse_refinement(module, smooth_object, max_object, options)) return nullptr;
    const int smooth = options.smooth_iterations;
    const std::size_t max_triangles = options.max_triangles;
    MeshBuffers buffers;
    if (!parse_mesh(module, mesh_object, "mesh", buffers)) return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    TriMesh mesh;
    const MeshView& view = buffers.view;
    mesh.positions.assign(view.positions, view.positions + view.vertex_count * 3);
    mesh.triangles.assign(view.tri_vertices, view.tri_vertices + view.triangle_count * 3);
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&]() -> Status {
      if (smooth > 0) STRATA_TRY(smooth_taubin(mesh, smooth));
      if (max_triangles > 0 && mesh.triangle_count() > max_triangles)
        STRATA_TRY(decimate(mesh, max_triangles, progress));
      return {};
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* result = PyDict_New();
    if (!result || !set_item(result, "positions", vector_array(mesh.positions, "f")) ||
        !set_item(result, "triangles", vector_array(mesh.triangles, "i"))) {
      Py_XDECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyMethodDef volume_methods[] = {
    {"volume_layers", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(volume_layers_entry)),
     METH_VARARGS | METH_KEYWORDS, volume_layers_doc},
    {"volume_write_metaimage", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(volume_write_entry)),
     METH_VARARGS | METH_KEYWORDS, volume_write_doc},
    {"volume_refine_mesh", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(volume_refine_entry)),
     METH_VARARGS | METH_KEYWORDS, volume_refine_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_volume_functions(PyObject* module) { return PyModule_AddFunctions(module, volume_methods); }

}  // namespace strata::py
