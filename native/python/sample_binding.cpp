// _strata.sample_*: the generated sample artifacts and their textures.
#include "binding.hpp"
#include "strata/height_to_normal.hpp"
#include "strata/sample.hpp"

namespace strata::py {
namespace {

PyObject* poly_mesh_dict(const PolyMesh& mesh) {
  PyObject* result = PyDict_New();
  if (!result) return nullptr;
  const bool ok = set_item(result, "positions", vector_array(mesh.positions, "f")) &&
                  set_item(result, "loop_vertices", vector_array(mesh.loop_vertices, "i")) &&
                  set_item(result, "face_sizes", vector_array(mesh.face_sizes, "i")) &&
                  set_item(result, "loop_uvs", vector_array(mesh.loop_uvs, "f")) &&
                  set_item(result, "triangle_count", PyLong_FromSize_t(mesh.triangle_count()));
  if (!ok) {
    Py_DECREF(result);
    return nullptr;
  }
  return result;
}

PyDoc_STRVAR(sample_vessel_doc,
             "sample_vessel(layer, segments=128, rings=96) -> dict\n--\n\n"
             "One layer of the sample vessel (0 painted surface, 1 coating, 2 clay core) as a\n"
             "closed, outward-oriented polygon mesh in metres: positions (float32 x 3),\n"
             "loop_vertices (int32), face_sizes (int32, 3 or 4), loop_uvs (float32 x 2),\n"
             "triangle_count. The three layers are strictly nested.");

PyObject* sample_vessel(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layer", "segments", "rings", nullptr};
    int layer = 0, segments = 128, rings = 96;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "i|ii:sample_vessel", const_cast<char**>(keywords), &layer,
                                     &segments, &rings))
      return nullptr;
    PolyMesh mesh;
    const Status status = run_without_gil(nullptr, [&] { return sample_vessel_layer(layer, segments, rings, mesh); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return poly_mesh_dict(mesh);
  });
}

PyDoc_STRVAR(sample_plate_doc,
             "sample_plate(layer, detail=0) -> dict\n--\n\n"
             "One of the paper's three material plates (layer 0 outermost) at level of detail\n"
             "0, 1 or 2: 15,510 / 62,040 / 248,160 triangles per plate. Same keys as sample_vessel.");

PyObject* sample_plate(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layer", "detail", nullptr};
    int layer = 0, detail = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "i|i:sample_plate", const_cast<char**>(keywords), &layer,
                                     &detail))
      return nullptr;
    PolyMesh mesh;
    const Status status = run_without_gil(nullptr, [&] { return sample_plate_layer(layer, detail, mesh); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return poly_mesh_dict(mesh);
  });
}

PyDoc_STRVAR(sample_texture_doc,
             "sample_texture(kind, width, height) -> memoryview\n--\n\n"
             "The sample vessel's texture: kind 'BASE_COLOR' (sRGB values) or 'NORMAL' (tangent\n"
             "space, linear). float32 RGBA, bottom row first, for Image.pixels.foreach_set.");

PyObject* sample_texture(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"kind", "width", "height", nullptr};
    PyObject* kind = nullptr;
    int width = 0, height = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "Oii:sample_texture", const_cast<char**>(keywords), &kind, &width,
                                     &height))
      return nullptr;
    int index = 0;
    if (!read_choice(module, kind, "kind", {"BASE_COLOR", "NORMAL"}, index)) return nullptr;
    const SampleTexture which = index == 0 ? SampleTexture::base_color : SampleTexture::normal;
    std::vector<float> rgba;
    const Status status = run_without_gil(nullptr, [&] { return sample_vessel_texture(which, width, height, rgba); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return vector_array(rgba, "f");
  });
}

PyMethodDef sample_methods[] = {
    {"sample_vessel", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(sample_vessel)),
     METH_VARARGS | METH_KEYWORDS, sample_vessel_doc},
    {"sample_plate", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(sample_plate)),
     METH_VARARGS | METH_KEYWORDS, sample_plate_doc},
    {"sample_texture", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(sample_texture)),
     METH_VARARGS | METH_KEYWORDS, sample_texture_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_sample_functions(PyObject* module) { return PyModule_AddFunctions(module, sample_methods); }

}  // namespace strata::py
