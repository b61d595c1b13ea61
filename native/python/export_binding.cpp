// _strata.export_print and its lower-level pieces (clip_mesh, rewrite_texture).
#include <cctype>
#include <cmath>
#include <memory>

#include "binding.hpp"
#include "strata/clip.hpp"
#include "strata/edge_check.hpp"
#include "strata/image_io.hpp"
#include "strata/print_export.hpp"
#include "strata/texture_rewrite.hpp"

namespace strata::py {
namespace {

// --- argument helpers (each returns false with strata.Error set, naming the argument)

bool as_double(PyObject* module, PyObject* o, const std::string& name, double& out) {
  out = PyFloat_AsDouble(o);
  if (out == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    raise_error(module, name + " must be a number");
    return false;
  }
  if (!std::isfinite(out)) {
    raise_error(module, name + " must be a finite number");
    return false;
  }
  return true;
}

bool as_string(PyObject* module, PyObject* o, const std::string& name, std::string& out) {
  if (!PyUnicode_Check(o)) {
    raise_error(module, name + " must be a str");
    return false;
  }
  Py_ssize_t size = 0;
  const char* text = PyUnicode_AsUTF8AndSize(o, &size);
  if (!text) return false;
  out.assign(text, std::size_t(size));
  return true;
}

// a path: str, bytes or os.PathLike
bool as_path(PyObject* module, PyObject* o, const std::string& name, std::string& out) {
  PyObject* fs = nullptr;
  if (!PyUnicode_FSConverter(o, &fs)) {
    PyErr_Clear();
    raise_error(module, name + " must be a path (str, bytes or os.PathLike)");
    return false;
  }
  char* bytes = nullptr;
  Py_ssize_t size = 0;
  const bool ok = PyBytes_AsStringAndSize(fs, &bytes, &size) == 0;
  if (ok) out.assign(bytes, std::size_t(size));
  Py_DECREF(fs);
  if (!ok) raise_error(module, name + " must be a path");
  return ok;
}

// `count` numbers from a sequence; a 4x4 nested sequence (mathutils.Matrix) flattens to 16
bool numbers(PyObject* module, PyObject* o, const std::string& name, std::size_t count, float* out) {
  if (!PySequence_Check(o) || PyUnicode_Check(o)) {
    raise_error(module, name + " must be a sequence of " + std::to_string(count) + " numbers");
    return false;
  }
  const Py_ssize_t n = PySequence_Size(o);
  if (n < 0) return false;
  if (count == 16 && n == 4) {  // rows
    for (Py_ssize_t r = 0; r < 4; ++r) {
      PyObject* row = PySequence_GetItem(o, r);
      if (!row) return false;
      const bool ok = numbers(module, row, name + " row " + std::to_string(r), 4, out + r * 4);
      Py_DECREF(row);
      if (!ok) return false;
    }
    return true;
  }
  if (std::size_t(n) != count) {
    raise_error(module, name + " must have " + std::to_string(count) + " numbers, got " + std::to_string(n));
    return false;
  }
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* item = PySequence_GetItem(o, i);
    if (!item) return false;
    const double v = PyFloat_AsDouble(item);
    Py_DECREF(item);
    if (v == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      raise_error(module, name + " item " + std::to_string(i) + " must be a number");
      return false;
    }
    out[i] = float(v);
  }
  return true;
}

// windows: a sequence of 16-number matrices (flat or 4 rows) or dicts {"name", "matrix"}
bool parse_windows(PyObject* module, PyObject* o, std::vector<float>& matrices, std::vector<std::string>& names) {
  if (o == Py_None) return true;
  if (!PySequence_Check(o) || PyUnicode_Check(o)) {
    raise_error(module, "windows must be a sequence of matrices or {'name', 'matrix'} dicts");
    return false;
  }
  const Py_ssize_t n = PySequence_Size(o);
  if (n < 0) return false;
  if (std::size_t(n) > strata::max_windows) {
    raise_error(module, "windows: at most " + std::to_string(strata::max_windows) + " windows are supported");
    return false;
  }
  matrices.resize(std::size_t(n) * 16);
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* item = PySequence_GetItem(o, i);
    if (!item) return false;
    const std::string what = "windows[" + std::to_string(i) + "]";
    std::string name = "window " + std::to_string(i);
    PyObject* matrix = item;
    bool ok = true;
    if (PyDict_Check(item)) {
      PyObject* n_obj = PyDict_GetItemString(item, "name");
      matrix = PyDict_GetItemString(item, "matrix");
      if (n_obj) ok = as_string(module, n_obj, what + " name", name);
      if (ok && !matrix) {
        raise_error(module, what + " has no 'matrix'");
        ok = false;
      }
    }
    ok = ok && numbers(module, matrix, what + " matrix", 16, matrices.data() + i * 16);
    Py_DECREF(item);
    if (!ok) return false;
    names.push_back(name);
  }
  return true;
}

bool parse_encoding(PyObject* module, const std::string& space, const std::string& what, strata::SourceEncoding& out) {
  if (space.empty() || space == "sRGB") {
    out = strata::SourceEncoding::srgb;
    return true;
  }
  if (space == "Linear" || space == "Linear Rec.709" || space == "Non-Color" || space == "Raw") {
    out = strata::SourceEncoding::linear;
    return true;
  }
  raise_error(module, what + ": unsupported colour space '" + space +
                          "' for a base colour (use sRGB, Linear Rec.709 or Non-Color)");
  return false;
}

const char* const layer_keys[] = {"name", "layer_index", "mesh",           "base_color",        "color_space",
                                  "source_bits", "source_description", "base_color_factor", "material_colors",
                                  "material_names"};

// everything one layer owns while the export runs
struct LayerArgs {
  MeshBuffers mesh;
  Buffer pixels;
  strata::ImageFile file;  // when base_color is a path
  strata::PrintLayerInput input;
};

bool parse_layer(PyObject* module, PyObject* dict, std::size_t index, LayerArgs& out) {
  const std::string where = "layers[" + std::to_string(index) + "]";
  if (!PyDict_Check(dict)) {
    raise_error(module, where + " must be a dict");
    return false;
  }
  PyObject *key = nullptr, *value = nullptr;
  Py_ssize_t pos = 0;
  while (PyDict_Next(dict, &pos, &key, &value)) {
    bool known = false;
    for (const char* k : layer_keys) known |= PyUnicode_Check(key) && PyUnicode_CompareWithASCIIString(key, k) == 0;
    if (!known) {
      PyObject* text = PyObject_Str(key);
      const char* k = text ? PyUnicode_AsUTF8AndSize(text, nullptr) : "?";
      raise_error(module, where + ": unknown key '" + std::string(k ? k : "?") +
                              "' (expected name, layer_index, mesh, base_color, color_space, source_bits, source_description, "
                              "base_color_factor, material_colors, material_names)");
      Py_XDECREF(text);
      return false;
    }
  }
  strata::PrintLayerInput& in = out.input;
  PyObject* name = PyDict_GetItemString(dict, "name");
  in.name = "layer " + std::to_string(index);
  if (name && !as_string(module, name, where + " name", in.name)) return false;
  const std::string what = "layer '" + in.name + "'";
  PyObject* mesh = PyDict_GetItemString(dict, "mesh");
  if (!mesh) {
    raise_error(module, what + " has no 'mesh'");
    return false;
  }
  if (!parse_mesh(module, mesh, what + " mesh", out.mesh)) return false;
  in.mesh = out.mesh.view;

  std::string space;
  if (PyObject* cs = PyDict_GetItemString(dict, "color_space"); cs && cs != Py_None)
    if (!as_string(module, cs, what + " color_space", space)) return false;
  if (PyObject* bits = PyDict_GetItemString(dict, "source_bits"); bits && bits != Py_None) {
    const long b = PyLong_AsLong(bits);
    if (b == -1 && PyErr_Occurred()) {
      PyErr_Clear();
      raise_error(module, what + " source_bits must be an integer");
      return false;
    }
    in.source_bits = int(b);
  }
  if (PyObject* li = PyDict_GetItemString(dict, "layer_index"); li && li != Py_None) {
    const long v = PyLong_AsLong(li);
    if ((v == -1 && PyErr_Occurred()) || v < 0 || v > 100000) {
      PyErr_Clear();
      raise_error(module, what + " layer_index must be an integer >= 0");
      return false;
    }
    in.layer_index = int(v);
  }
  if (PyObject* d = PyDict_GetItemString(dict, "source_description"); d && d != Py_None)
    if (!as_string(module, d, what + " source_description", in.source_description)) return false;
  if (PyObject* f = PyDict_GetItemString(dict, "base_color_factor"); f && f != Py_None)
    if (!numbers(module, f, what + " base_color_factor", 4, in.base_color_factor.data())) return false;
  if (PyObject* colours = PyDict_GetItemString(dict, "material_colors"); colours && colours != Py_None) {
    const Py_ssize_t n = PySequence_Check(colours) ? PySequence_Size(colours) : -1;
    if (n < 0) {
      PyErr_Clear();
      raise_error(module, what + " material_colors must be a sequence of RGBA colours");
      return false;
    }
    for (Py_ssize_t i = 0; i < n; ++i) {
      PyObject* c = PySequence_GetItem(colours, i);
      if (!c) return false;
      std::array<float, 4> rgba{};
      const bool ok = numbers(module, c, what + " material_colors[" + std::to_string(i) + "]", 4, rgba.data());
      Py_DECREF(c);
      if (!ok) return false;
      in.material_colors.push_back(rgba);
    }
  }
  if (PyObject* names = PyDict_GetItemString(dict, "material_names"); names && names != Py_None) {
    const Py_ssize_t n = PySequence_Check(names) ? PySequence_Size(names) : -1;
    if (n < 0) {
      PyErr_Clear();
      raise_error(module, what + " material_names must be a sequence of str");
      return false;
    }
    for (Py_ssize_t i = 0; i < n; ++i) {
      PyObject* s = PySequence_GetItem(names, i);
      if (!s) return false;
      std::string text;
      const bool ok = as_string(module, s, what + " material_names[" + std::to_string(i) + "]", text);
      Py_DECREF(s);
      if (!ok) return false;
      in.material_names.push_back(text);
    }
  }

  PyObject* base = PyDict_GetItemString(dict, "base_color");
  if (!base || base == Py_None) return true;
  if (PyUnicode_Check(base) || PyBytes_Check(base) || PyObject_HasAttrString(base, "__fspath__")) {
    // an image file: read (and checked) through OpenImageIO
    std::string path;
    if (!as_path(module, base, what + " base_color", path)) return false;
    const strata::Status read = strata::read_image(path, out.file);
    if (!read.ok()) {
      raise_error(module, what + " base colour: " + read.message());
      return false;
    }
    in.base_color.rgba = out.file.rgba.data();
    in.base_color.width = out.file.width;
    in.base_color.height = out.file.height;
    in.source_bits = out.file.bits_per_channel;
    if (in.source_description.empty()) in.source_description = out.file.format_name;
    if (space.empty()) space = out.file.is_float || out.file.color_space == "Linear" ? "Linear" : "sRGB";
    return parse_encoding(module, space, what + " base colour", in.encoding);
  }
  // (pixels, width, height)
  if (!PyTuple_Check(base) || PyTuple_Size(base) != 3) {
    raise_error(module, what + " base_color must be None, an image path or (pixels, width, height)");
    return false;
  }
  long width = PyLong_AsLong(PyTuple_GetItem(base, 1)), height = PyLong_AsLong(PyTuple_GetItem(base, 2));
  if ((width == -1 || height == -1) && PyErr_Occurred()) {
    PyErr_Clear();
    raise_error(module, what + " base_color width and height must be integers");
    return false;
  }
  if (width <= 0 || height <= 0 || width > strata::max_image_side || height > strata::max_image_side) {
    raise_error(module, what + " base_color size " + std::to_string(width) + " x " + std::to_string(height) +
                            " is empty or too large (file missing or unreadable?)");
    return false;
  }
  if (!out.pixels.acquire(module, PyTuple_GetItem(base, 0), (what + " base_color pixels").c_str(),
                          Element::float32, 4))
    return false;
  if (out.pixels.count() != std::size_t(width) * std::size_t(height)) {
    raise_error(module, what + " base_color has " + std::to_string(out.pixels.count()) + " RGBA pixels but " +
                            std::to_string(width) + " x " + std::to_string(height) + " needs " +
                            std::to_string(std::size_t(width) * std::size_t(height)));
    return false;
  }
  in.base_color.rgba = out.pixels.floats();
  in.base_color.width = int(width);
  in.base_color.height = int(height);
  return parse_encoding(module, space, what + " base colour", in.encoding);
}

PyObject* string_list(const std::vector<std::string>& items) {
  PyObject* list = PyList_New(0);
  if (!list) return nullptr;
  for (const auto& s : items) {
    PyObject* text = PyUnicode_DecodeUTF8(s.data(), Py_ssize_t(s.size()), "replace");
    if (!text || PyList_Append(list, text) < 0) {
      Py_XDECREF(text);
      Py_DECREF(list);
      return nullptr;
    }
    Py_DECREF(text);
  }
  return list;
}

PyObject* edges_dict(const strata::EdgeCheck& e) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok = set_item(d, "edges", PyLong_FromSize_t(e.edges)) &&
                  set_item(d, "open_edges", PyLong_FromSize_t(e.open_edges)) &&
                  set_item(d, "non_manifold_edges", PyLong_FromSize_t(e.non_manifold_edges)) &&
                  set_item(d, "misoriented_edges", PyLong_FromSize_t(e.misoriented_edges)) &&
                  set_item(d, "watertight", PyBool_FromLong(e.watertight()));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* report_dict(const strata::PrintReport& r) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* layers = PyList_New(0);
  bool ok = layers != nullptr;
  for (std::size_t i = 0; ok && i < r.layers.size(); ++i) {
    const strata::LayerReport& l = r.layers[i];
    PyObject* ld = PyDict_New();
    const double bmin[3] = {l.bbox_min_mm[0], l.bbox_min_mm[1], l.bbox_min_mm[2]};
    const double bmax[3] = {l.bbox_max_mm[0], l.bbox_max_mm[1], l.bbox_max_mm[2]};
    ok = ld && set_item(ld, "name", PyUnicode_FromString(l.name.c_str())) &&
         set_item(ld, "triangles_in", PyLong_FromSize_t(l.triangles_in)) &&
         set_item(ld, "triangles_out", PyLong_FromSize_t(l.triangles_out)) &&
         set_item(ld, "inside_triangles", PyLong_FromSize_t(l.inside_triangles)) &&
         set_item(ld, "split_triangles", PyLong_FromSize_t(l.split_triangles)) &&
         set_item(ld, "texels_rewritten", PyLong_FromSize_t(l.texture.texels_rewritten)) &&
         set_item(ld, "conflict_texels", PyLong_FromSize_t(l.texture.conflict_texels)) &&
         set_item(ld, "tile_fallback", PyBool_FromLong(l.texture.tile_fallback)) &&
         set_item(ld, "generated_texture", PyBool_FromLong(l.texture.generated)) &&
         set_item(ld, "texture_size", Py_BuildValue("(ii)", l.texture_width, l.texture_height)) &&
         set_item(ld, "watertight_before", edges_dict(l.before)) &&
         set_item(ld, "watertight_after", edges_dict(l.after)) &&
         set_item(ld, "bbox_min_mm", Py_BuildValue("(ddd)", bmin[0], bmin[1], bmin[2])) &&
         set_item(ld, "bbox_max_mm", Py_BuildValue("(ddd)", bmax[0], bmax[1], bmax[2])) &&
         set_item(ld, "skipped_windows", string_list(l.skipped_windows)) &&
         set_item(ld, "notes", string_list(l.notes)) &&
         set_item(ld, "stl", l.stl_file.empty() ? Py_NewRef(Py_None) : PyUnicode_FromString(l.stl_file.c_str())) &&
         set_item(ld, "png", l.png_file.empty() ? Py_NewRef(Py_None) : PyUnicode_FromString(l.png_file.c_str()));
    if (ok) ok = PyList_Append(layers, ld) == 0;
    Py_XDECREF(ld);
  }
  PyObject* timings = ok ? PyDict_New() : nullptr;
  for (std::size_t i = 0; timings && ok && i < r.timings.size(); ++i) {
    PyObject* v = PyFloat_FromDouble(r.timings[i].second);
    ok = v && PyDict_SetItemString(timings, r.timings[i].first.c_str(), v) == 0;
    Py_XDECREF(v);
  }
  ok = ok && timings && set_item(d, "layers", layers) && set_item(d, "timings", timings);
  if (!ok) {
    Py_XDECREF(layers);
    Py_XDECREF(timings);
    Py_DECREF(d);
    return nullptr;
  }
  ok = set_item(d, "directory", PyUnicode_DecodeFSDefault(r.directory.c_str())) &&
       set_item(d, "files", string_list(r.files)) && set_item(d, "windows", string_list(r.windows)) &&
       set_item(d, "notes", string_list(r.notes)) && set_item(d, "watertight", PyBool_FromLong(r.watertight())) &&
       set_item(d, "seconds", PyFloat_FromDouble(r.seconds)) &&
       set_item(d, "unit_scale_mm", PyFloat_FromDouble(r.unit_scale_mm)) &&
       set_item(d, "inset", PyFloat_FromDouble(r.inset));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

bool parse_formats(PyObject* module, PyObject* o, strata::PrintExportOptions& opt) {
  if (!o) return true;
  if (!PySequence_Check(o) || PyUnicode_Check(o)) {
    raise_error(module, "formats must be a sequence of 'STL', 'PNG', 'OBJ', '3MF'");
    return false;
  }
  opt.write_stl = opt.write_png = opt.write_obj = opt.write_3mf = false;
  const Py_ssize_t n = PySequence_Size(o);
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* item = PySequence_GetItem(o, i);
    if (!item) return false;
    std::string f;
    const bool ok = as_string(module, item, "formats[" + std::to_string(i) + "]", f);
    Py_DECREF(item);
    if (!ok) return false;
    for (char& c : f) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (f == "STL") opt.write_stl = true;
    else if (f == "PNG") opt.write_png = true;
    else if (f == "OBJ") opt.write_obj = true;
    else if (f == "3MF") opt.write_3mf = true;
    else {
      raise_error(module, "formats: unknown format '" + f + "' (expected STL, PNG, OBJ, 3MF)");
      return false;
    }
  }
  return true;
}

PyDoc_STRVAR(export_print_doc,
             "export_print(layers, windows, directory, *, inset=0.0, unit_scale_mm=1000.0,\n"
             "             formats=('STL', 'PNG', 'OBJ', '3MF'), require_closed=True,\n"
             "             keep_source_alpha=False, basename='artifact', progress=None) -> dict\n--\n\n"
             "The transparent print export (ARCHITECTURE.md section 5), all or nothing.\n\n"
             "layers: outermost first, each a dict with 'name', 'layer_index' (inset depth; default\n"
             "its position), 'mesh' (a mesh dict as for mesh_check,\n"
             "world space), optional 'base_color' (None, an image file path, or (pixels, width, height)\n"
             "with float32 RGBA bottom row first as Image.pixels), 'color_space' ('sRGB', 'Linear\n"
             "Rec.709', 'Non-Color'), 'source_bits', 'source_description', 'base_color_factor' (linear\n"
             "RGBA, used without texture), 'material_colors', 'material_names'.\n"
             "windows: matrices (16 numbers row-major or 4 rows, cube [-1,1]^3 -> world) or dicts\n"
             "{'name', 'matrix'}. inset in scene units; unit_scale_mm = millimetres per scene unit.\n"
             "Returns the report (also written as report.json). Raises strata.Error naming the bad\n"
             "argument or the failing file, strata.Cancelled on progress.cancel(); nothing is left\n"
             "in the folder then.");

PyObject* export_print(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers",         "windows",          "directory",
                                     "inset",          "unit_scale_mm",    "formats",
                                     "require_closed", "keep_source_alpha", "basename",
                                     "progress",       nullptr};
    PyObject *layers_obj = nullptr, *windows_obj = nullptr, *dir_obj = nullptr, *inset_obj = nullptr,
             *scale_obj = nullptr, *formats_obj = nullptr, *progress_obj = Py_None, *basename_obj = nullptr;
    int require_closed = 1, keep_alpha = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO|$OOOppOO:export_print", const_cast<char**>(keywords),
                                     &layers_obj, &windows_obj, &dir_obj, &inset_obj, &scale_obj, &formats_obj,
                                     &require_closed, &keep_alpha, &basename_obj, &progress_obj))
      return nullptr;
    strata::PrintExportOptions options;
    if (!as_path(module, dir_obj, "directory", options.directory)) return nullptr;
    if (inset_obj && !as_double(module, inset_obj, "inset", options.inset)) return nullptr;
    if (scale_obj && !as_double(module, scale_obj, "unit_scale_mm", options.unit_scale_mm)) return nullptr;
    if (basename_obj && !as_string(module, basename_obj, "basename", options.basename)) return nullptr;
    if (!parse_formats(module, formats_obj, options)) return nullptr;
    options.require_closed = require_closed != 0;
    options.keep_source_alpha = keep_alpha != 0;
    strata::Progress* progress = nullptr;
    if (!parse_progress(module, progress_obj, &progress)) return nullptr;

    if (!PySequence_Check(layers_obj) || PyUnicode_Check(layers_obj) || PyDict_Check(layers_obj)) {
      raise_error(module, "layers must be a sequence of layer dicts");
      return nullptr;
    }
    const Py_ssize_t n = PySequence_Size(layers_obj);
    if (n < 0) return nullptr;
    std::vector<std::unique_ptr<LayerArgs>> parsed;
    // the layer objects stay referenced while their buffers are borrowed
    std::vector<PyObject*> held;
    struct Release {
      std::vector<PyObject*>& items;
      ~Release() {
        for (PyObject* o : items) Py_DECREF(o);
      }
    } release{held};
    for (Py_ssize_t i = 0; i < n; ++i) {
      PyObject* item = PySequence_GetItem(layers_obj, i);
      if (!item) return nullptr;
      held.push_back(item);
      parsed.push_back(std::make_unique<LayerArgs>());
      if (!parse_layer(module, item, std::size_t(i), *parsed.back())) return nullptr;
    }
    std::vector<float> matrices;
    std::vector<std::string> names;
    if (!parse_windows(module, windows_obj, matrices, names)) return nullptr;
    std::vector<strata::PrintLayerInput> inputs;
    for (const auto& p : parsed) inputs.push_back(p->input);

    strata::PrintReport report;
    const strata::Status status = run_without_gil(progress_obj == Py_None ? nullptr : progress_obj, [&] {
      return strata::export_print(inputs, matrices.data(), names.size(), names, options, report, progress);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    return report_dict(report);
  });
}

PyDoc_STRVAR(clip_mesh_doc,
             "clip_mesh(mesh, windows, *, inset=0.0, layer_index=0) -> dict\n--\n\n"
             "Clip a mesh dict against windows (each shrunk by layer_index * inset). Returns\n"
             "positions (array 'f', 3 per vertex), tri_vertices ('i'), corner_uvs ('f', 6 per\n"
             "triangle, empty without UVs), tri_materials ('i'), tri_inside ('B', 1 = inside a\n"
             "window), triangles_in, triangles_out, inside_triangles, skipped_windows.");

PyObject* clip_mesh_py(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "windows", "inset", "layer_index", nullptr};
    PyObject *mesh_obj = nullptr, *windows_obj = nullptr;
    double inset = 0.0;
    int layer_index = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$di:clip_mesh", const_cast<char**>(keywords), &mesh_obj,
                                     &windows_obj, &inset, &layer_index))
      return nullptr;
    if (!std::isfinite(inset) || inset < 0.0) {
      raise_error(module, "inset must be a number >= 0");
      return nullptr;
    }
    if (layer_index < 0) {
      raise_error(module, "layer_index must be >= 0");
      return nullptr;
    }
    MeshBuffers mesh;
    if (!parse_mesh(module, mesh_obj, "mesh", mesh)) return nullptr;
    std::vector<float> matrices;
    std::vector<std::string> names;
    if (!parse_windows(module, windows_obj, matrices, names)) return nullptr;
    strata::ClippedMesh out;
    strata::ClipStats stats;
    std::vector<std::string> skipped;
    const strata::Status status = run_without_gil(nullptr, [&]() -> strata::Status {
      for (std::size_t i = 0; i < mesh.view.vertex_count * 3; ++i)
        if (!std::isfinite(mesh.view.positions[i]))
          return strata::Status::invalid("mesh: vertex " + std::to_string(i / 3) + " has a non-finite coordinate");
      std::vector<strata::ClipWindow> windows, shrunk;
      STRATA_TRY(strata::make_windows(matrices.data(), names.size(), names, windows));
      for (const auto& w : windows) {
        strata::ClipWindow s;
        if (strata::inset_window(w, layer_index, inset, s)) shrunk.push_back(s);
        else skipped.push_back(w.name);
      }
      return strata::clip_mesh(mesh.view, shrunk, out, stats);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    std::vector<uint8_t> inside(out.triangle_count());
    for (std::size_t t = 0; t < inside.size(); ++t) inside[t] = out.inside(t) ? 1 : 0;
    PyObject* d = PyDict_New();
    if (!d) return nullptr;
    const bool ok = set_item(d, "positions", vector_array(out.positions, "f")) &&
                    set_item(d, "tri_vertices", vector_array(out.tri_vertices, "i")) &&
                    set_item(d, "corner_uvs", vector_array(out.corner_uvs, "f")) &&
                    set_item(d, "tri_materials", vector_array(out.tri_materials, "i")) &&
                    set_item(d, "tri_inside", vector_array(inside, "B")) &&
                    set_item(d, "triangles_in", PyLong_FromSize_t(stats.triangles_in)) &&
                    set_item(d, "triangles_out", PyLong_FromSize_t(stats.triangles_out)) &&
                    set_item(d, "inside_triangles", PyLong_FromSize_t(stats.inside_triangles)) &&
                    set_item(d, "skipped_windows", string_list(skipped));
    if (!ok) {
      Py_DECREF(d);
      return nullptr;
    }
    return d;
  });
}

PyDoc_STRVAR(rewrite_texture_doc,
             "rewrite_texture(pixels, width, height, corner_uvs, tri_inside, *, color_space='sRGB',\n"
             "                keep_source_alpha=False) -> dict\n--\n\n"
             "Rewrite a base-colour image for clipped triangles (the texture Rule of ARCHITECTURE.md\n"
             "section 5). pixels: float32 RGBA, bottom row first; corner_uvs: float32, 6 per triangle;\n"
             "tri_inside: uint8 per triangle. Returns pixels (array 'B', 8-bit RGBA, bottom row first),\n"
             "width, height (taller when the tile fallback was used), uvs (the UVs to use),\n"
             "texels_rewritten, conflict_texels, tile_fallback.");

PyObject* rewrite_texture_py(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"pixels",      "width",           "height", "corner_uvs", "tri_inside",
                                     "color_space", "keep_source_alpha", nullptr};
    PyObject *pixels_obj = nullptr, *uvs_obj = nullptr, *inside_obj = nullptr;
    int width = 0, height = 0, keep_alpha = 0;
    const char* space = "sRGB";
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OiiOO|$sp:rewrite_texture", const_cast<char**>(keywords),
                                     &pixels_obj, &width, &height, &uvs_obj, &inside_obj, &space, &keep_alpha))
      return nullptr;
    const strata::Status size = strata::check_image_size(width, height, "width x height");
    if (!size.ok()) {
      raise_status(module, size);
      return nullptr;
    }
    Buffer pixels, uvs, inside;
    if (!pixels.acquire(module, pixels_obj, "pixels", Element::float32, 4)) return nullptr;
    if (pixels.count() != std::size_t(width) * std::size_t(height)) {
      raise_error(module, "pixels has " + std::to_string(pixels.count()) + " RGBA pixels but width x height is " +
                              std::to_string(std::size_t(width) * std::size_t(height)));
      return nullptr;
    }
    if (!uvs.acquire(module, uvs_obj, "corner_uvs", Element::float32, 6)) return nullptr;
    if (!inside.acquire(module, inside_obj, "tri_inside", Element::uint8, 1)) return nullptr;
    if (inside.count() != uvs.count()) {
      raise_error(module, "tri_inside has " + std::to_string(inside.count()) + " triangles but corner_uvs has " +
                              std::to_string(uvs.count()));
      return nullptr;
    }
    strata::SourceEncoding encoding;
    if (!parse_encoding(module, space, "color_space", encoding)) return nullptr;
    strata::ImageRGBA8 image;
    std::vector<float> out_uvs;
    strata::TextureRewriteStats stats;
    const strata::Status status = run_without_gil(nullptr, [&]() -> strata::Status {
      strata::ImageView view;
      view.rgba = pixels.floats();
      view.width = width;
      view.height = height;
      STRATA_TRY(strata::convert_to_rgba8(view, encoding, keep_alpha == 0, image));
      std::vector<uint64_t> flags(inside.count());
      for (std::size_t t = 0; t < flags.size(); ++t) flags[t] = inside.bytes()[t] ? 1 : 0;
      return strata::rewrite_texture(image, uvs.floats(), flags.data(), flags.size(), out_uvs, stats);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    PyObject* d = PyDict_New();
    if (!d) return nullptr;
    const bool ok = set_item(d, "pixels", vector_array(image.pixels, "B")) &&
                    set_item(d, "width", PyLong_FromLong(image.width)) &&
                    set_item(d, "height", PyLong_FromLong(image.height)) &&
                    set_item(d, "uvs", vector_array(out_uvs, "f")) &&
                    set_item(d, "texels_rewritten", PyLong_FromSize_t(stats.texels_rewritten)) &&
                    set_item(d, "conflict_texels", PyLong_FromSize_t(stats.conflict_texels)) &&
                    set_item(d, "tile_fallback", PyBool_FromLong(stats.tile_fallback));
    if (!ok) {
      Py_DECREF(d);
      return nullptr;
    }
    return d;
  });
}

PyMethodDef export_methods[] = {
    {"export_print", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(export_print)),
     METH_VARARGS | METH_KEYWORDS, export_print_doc},
    {"clip_mesh", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(clip_mesh_py)),
     METH_VARARGS | METH_KEYWORDS, clip_mesh_doc},
    {"rewrite_texture", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rewrite_texture_py)),
     METH_VARARGS | METH_KEYWORDS, rewrite_texture_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_export_functions(PyObject* module) { return PyModule_AddFunctions(module, export_methods); }

}  // namespace strata::py
