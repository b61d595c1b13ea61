// _strata.export_section (the section plane's cut of every layer, as SVG + JSON) and
// _strata.export_section_print (each band as a closed solid: STL per band + one 3MF).
#include <cmath>
#include <memory>

#include "binding.hpp"
#include "strata/section.hpp"

namespace strata::py {
namespace {


struct LayerArgs {
  MeshBuffers mesh;
  strata::SectionInput input;
};

bool parse_layer(PyObject* module, PyObject* value, std::size_t index, LayerArgs& out) {
  DictArgument dict;
  if (!dict.open(module, value, named_item_path("layers", index, value),
                 {"name", "layer_index", "mesh", "tint"}))
    return false;
  strata::SectionInput& in = out.input;
  in.name = "layer " + std::to_string(index);
  if (PyObject* name = dict.get("name"))
    if (!read_string(module, name, dict.path("name"), in.name)) return false;
  if (PyObject* layer_index = dict.get("layer_index"))
    if (!read_int(module, layer_index, dict.path("layer_index"), in.layer_index, 0, max_render_layers)) return false;
  if (PyObject* tint = dict.get("tint"))
    if (!read_numbers(module, tint, dict.path("tint"), in.tint.data(), 3, 3)) return false;
  PyObject* mesh = dict.require("mesh");
  if (!mesh || !parse_mesh(module, mesh, dict.path("mesh"), out.mesh)) return false;
  in.mesh = out.mesh.view;
  return true;
}

// what both entry points take besides their output: the layers, the plane, its name, the unit
// scale and the progress. The layer dicts stay referenced while their buffers are borrowed.
struct SectionArguments {
  std::vector<std::unique_ptr<LayerArgs>> parsed;
  std::vector<PyObject*> held;
  std::vector<strata::SectionInput> inputs;
  float plane[16] = {};
  std::string plane_name = "section";
  double unit_scale_mm = 1000.0;
  PyObject* progress_object = nullptr;  // null when None
  strata::Progress* progress = nullptr;
  ~SectionArguments() {
    for (PyObject* o : held) Py_DECREF(o);
  }
};

bool parse_section_arguments(PyObject* module, PyObject* layers, PyObject* plane, PyObject* plane_name,
                             PyObject* unit_scale_mm, PyObject* progress, SectionArguments& out) {
  if ((unit_scale_mm && !read_number(module, unit_scale_mm, "unit_scale_mm", out.unit_scale_mm)) ||
      (plane_name && !read_string(module, plane_name, "plane_name", out.plane_name)) ||
      !read_matrix(module, plane, "plane", out.plane) || !parse_progress(module, progress, &out.progress))
    return false;
  out.progress_object = progress == Py_None ? nullptr : progress;
  std::size_t n = 0;
  if (!read_list(module, layers, "layers", max_render_layers, n, "layer dicts")) return false;
  for (std::size_t i = 0; i < n; ++i) {
    PyObject* item = PySequence_GetItem(layers, Py_ssize_t(i));
    if (!item) return false;
    out.held.push_back(item);
    out.parsed.push_back(std::make_unique<LayerArgs>());
    if (!parse_layer(module, item, i, *out.parsed.back())) return false;
  }
  for (const auto& p : out.parsed) out.inputs.push_back(p->input);
  return true;
}

PyObject* loop_dict(const strata::SectionLoop& loop) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok = set_item(d, "closed", PyBool_FromLong(loop.closed)) &&
                  set_item(d, "length_mm", PyFloat_FromDouble(loop.length_mm)) &&
                  set_item(d, "area_mm2", PyFloat_FromDouble(loop.area_mm2)) &&
                  set_item(d, "point_count", PyLong_FromSize_t(loop.point_count()));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* layer_dict(const strata::SectionLayer& l) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* loops = PyList_New(0);
  bool ok = loops != nullptr;
  for (std::size_t i = 0; ok && i < l.cut.loops.size(); ++i) {
    PyObject* item = loop_dict(l.cut.loops[i]);
    ok = item && PyList_Append(loops, item) == 0;
    Py_XDECREF(item);
  }
  if (!ok) {
    Py_XDECREF(loops);
    Py_DECREF(d);
    return nullptr;
  }
  ok = set_item(d, "loops", loops) && set_item(d, "name", PyUnicode_DecodeUTF8(l.name.data(), Py_ssize_t(l.name.size()), "replace")) &&
       set_item(d, "index", PyLong_FromLong(l.layer_index)) &&
       set_item(d, "loop_count", PyLong_FromSize_t(l.cut.closed_loops())) &&
       set_item(d, "open_polyline_count", PyLong_FromSize_t(l.cut.open_polylines())) &&
       set_item(d, "enclosed_area_mm2", PyFloat_FromDouble(l.enclosed_area_mm2)) &&
       set_item(d, "band_area_mm2", PyFloat_FromDouble(l.band_area_mm2)) &&
       set_item(d, "cut_triangles", PyLong_FromSize_t(l.cut.cut_triangles)) &&
       set_item(d, "in_plane_triangles", PyLong_FromSize_t(l.cut.in_plane_triangles)) &&
       set_item(d, "notes", string_list(l.notes));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* result_dict(const strata::SectionResult& r) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* layers = PyList_New(0);
  bool ok = layers != nullptr;
  for (std::size_t i = 0; ok && i < r.layers.size(); ++i) {
    PyObject* item = layer_dict(r.layers[i]);
    ok = item && PyList_Append(layers, item) == 0;
    Py_XDECREF(item);
  }
  if (!ok) {
    Py_XDECREF(layers);
    Py_DECREF(d);
    return nullptr;
  }
  ok = set_item(d, "layers", layers) && set_item(d, "empty", PyBool_FromLong(r.empty())) && set_item(d, "files", string_list(r.files)) &&
       set_item(d, "notes", string_list(r.notes));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyDoc_STRVAR(export_section_doc,
             "export_section(layers, plane, filepath, *, plane_name='section', unit_scale_mm=1000.0,\n"
             "               progress=None) -> dict\n--\n\n"
             "Cut the layers with the section plane and write the drawing (filepath, .svg) and the\n"
             "numbers (same name, .json), both or neither (docs/section.md).\n\n"
             "layers: outermost first, each a dict with 'name', 'layer_index' (objects with the same\n"
             "index form one layer), 'mesh' (a mesh dict as for mesh_check, world space) and 'tint'\n"
             "(linear RGB). plane: the section empty's world matrix (16 numbers row-major or 4 rows);\n"
             "its local XY plane cuts, the side its +Z axis points to is removed. Returns a dict:\n"
             "'files', 'empty' (the plane misses the artifact: not an error, the files say so),\n"
             "'notes', and per layer 'loops' (closed, length_mm, area_mm2, point_count),\n"
             "'enclosed_area_mm2', 'band_area_mm2', 'open_polyline_count', 'in_plane_triangles',\n"
             "'notes'. Raises strata.Error naming the bad argument or the failing file.");

PyObject* export_section(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers", "plane", "filepath", "plane_name", "unit_scale_mm", "progress",
                                     nullptr};
    PyObject *layers_obj = nullptr, *plane_obj = nullptr, *path_obj = nullptr, *name_obj = nullptr,
             *scale_obj = nullptr, *progress_obj = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO|$OOO:export_section", const_cast<char**>(keywords),
                                     &layers_obj, &plane_obj, &path_obj, &name_obj, &scale_obj, &progress_obj))
      return nullptr;
    strata::SectionExportOptions options;
    SectionArguments section;
    if (!read_path(module, path_obj, "filepath", options.svg_path) ||
        !parse_section_arguments(module, layers_obj, plane_obj, name_obj, scale_obj, progress_obj, section))
      return nullptr;
    options.unit_scale_mm = section.unit_scale_mm;
    strata::SectionResult result;
    const strata::Status status = run_without_gil(section.progress_object, [&] {
      return strata::export_section(section.inputs, section.plane, section.plane_name, options, result,
                                    section.progress);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    return result_dict(result);
  });
}

PyObject* band_dict(const strata::SectionBand& b) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok =
      set_item(d, "name", PyUnicode_DecodeUTF8(b.name.data(), Py_ssize_t(b.name.size()), "replace")) &&
      set_item(d, "index", PyLong_FromLong(b.layer_index)) && set_item(d, "triangles", PyLong_FromSize_t(b.triangles)) &&
      set_item(d, "cap_triangles", PyLong_FromSize_t(b.cap_triangles)) &&
      set_item(d, "cap_area_mm2", PyFloat_FromDouble(b.cap_area_mm2)) &&
      set_item(d, "open_edges", PyLong_FromSize_t(b.edges.open_edges)) &&
      set_item(d, "non_manifold_edges", PyLong_FromSize_t(b.edges.non_manifold_edges)) &&
      set_item(d, "watertight", PyBool_FromLong(b.edges.watertight())) &&
      set_item(d, "stl", b.stl_file.empty() ? Py_NewRef(Py_None)
                                            : PyUnicode_DecodeUTF8(b.stl_file.data(), Py_ssize_t(b.stl_file.size()),
                                                                   "replace")) &&
      set_item(d, "notes", string_list(b.notes));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* print_report_dict(const strata::SectionPrintReport& r) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* bands = PyList_New(0);
  bool ok = bands != nullptr;
  for (std::size_t i = 0; ok && i < r.bands.size(); ++i) {
    PyObject* item = band_dict(r.bands[i]);
    ok = item && PyList_Append(bands, item) == 0;
    Py_XDECREF(item);
  }
  if (!ok) {
    Py_XDECREF(bands);
    Py_DECREF(d);
    return nullptr;
  }
  ok = set_item(d, "bands", bands) && set_item(d, "files", string_list(r.files)) &&
       set_item(d, "notes", string_list(r.notes)) && set_item(d, "watertight", PyBool_FromLong(r.watertight())) &&
       set_item(d, "seconds", PyFloat_FromDouble(r.seconds));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyDoc_STRVAR(export_section_print_doc,
             "export_section_print(layers, plane, directory, *, plane_name='section', unit_scale_mm=1000.0,\n"
             "                     progress=None) -> dict\n--\n\n"
             "The sectioned print (docs/section.md), all or nothing: each layer's band on the kept side\n"
             "as a closed solid, one STL per band (band<i>_<name>.stl), section.3mf with every band an\n"
             "object of its tint, and section_print.json. layers and plane as for export_section; the\n"
             "layers must be closed. Returns the report: 'bands' (name, index, triangles, cap_triangles,\n"
             "cap_area_mm2, open_edges, non_manifold_edges, watertight, stl, notes), 'files', 'notes',\n"
             "'watertight', 'seconds'. Raises strata.Error naming the bad argument or the failing file.");

PyObject* export_section_print(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers", "plane", "directory", "plane_name", "unit_scale_mm", "progress",
                                     nullptr};
    PyObject *layers_obj = nullptr, *plane_obj = nullptr, *dir_obj = nullptr, *name_obj = nullptr,
             *scale_obj = nullptr, *progress_obj = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO|$OOO:export_section_print", const_cast<char**>(keywords),
                                     &layers_obj, &plane_obj, &dir_obj, &name_obj, &scale_obj, &progress_obj))
      return nullptr;
    strata::SectionPrintOptions options;
    SectionArguments section;
    if (!read_path(module, dir_obj, "directory", options.directory) ||
        !parse_section_arguments(module, layers_obj, plane_obj, name_obj, scale_obj, progress_obj, section))
      return nullptr;
    options.unit_scale_mm = section.unit_scale_mm;
    strata::SectionPrintReport report;
    const strata::Status status = run_without_gil(section.progress_object, [&] {
      return strata::export_section_print(section.inputs, section.plane, section.plane_name, options, report,
                                          section.progress);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    return print_report_dict(report);
  });
}

PyMethodDef section_methods[] = {
    {"export_section", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(export_section)),
     METH_VARARGS | METH_KEYWORDS, export_section_doc},
    {"export_section_print", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(export_section_print)),
     METH_VARARGS | METH_KEYWORDS, export_section_print_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_section_functions(PyObject* module) { return PyModule_AddFunctions(module, section_methods); }

}  // namespace strata::py
