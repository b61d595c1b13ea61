// _strata.rti_read, rti_write, rti_relight, rti_bake: RTI files, relighting and baking.
//
// An RTI travels between Python and C++ as a dict of plain values and buffers (the keys of
// rti_read's result), so the add-on keeps it without a native object and the core sees it checked.
#include <cmath>
#include <cstring>

#include "binding.hpp"
#include "strata/rti.hpp"

namespace strata::py {
namespace {

const char* basis_name(RtiBasis b) { return b == RtiBasis::ptm ? "PTM" : "HSH"; }
const char* color_name(RtiColor c) { return c == RtiColor::rgb ? "RGB" : (c == RtiColor::lrgb ? "LRGB" : "LUM"); }

PyObject* rti_dict(const Rti& rti) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* rgb = nullptr;
  if (rti.color == RtiColor::lrgb) {
    rgb = vector_array(rti.rgb, "f");
  } else {
    Py_INCREF(Py_None);
    rgb = Py_None;
  }
  const bool ok = set_item(d, "width", PyLong_FromLong(rti.width)) && set_item(d, "height", PyLong_FromLong(rti.height)) &&
                  set_item(d, "basis", PyUnicode_FromString(basis_name(rti.basis))) &&
                  set_item(d, "color", PyUnicode_FromString(color_name(rti.color))) &&
                  set_item(d, "terms", PyLong_FromLong(rti.terms)) &&
                  set_item(d, "format", PyUnicode_FromString(rti.format.c_str())) &&
                  set_item(d, "coefficients", vector_array(rti.coefficients, "f")) && set_item(d, "rgb", rgb);
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

// borrowed item or null with strata.Error naming the key
PyObject* required(PyObject* module, PyObject* dict, const char* key) {
  PyObject* item = PyMapping_GetItemString(dict, key);
  if (!item) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "rti is missing '%s'", key);
    return nullptr;
  }
  Py_DECREF(item);  // the dict still holds it
  return item;
}

bool string_item(PyObject* module, PyObject* dict, const char* key, std::string& out) {
  PyObject* item = required(module, dict, key);
  if (!item) return false;
  const char* s = PyUnicode_Check(item) ? PyUnicode_AsUTF8AndSize(item, nullptr) : nullptr;
  if (!s) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "rti['%s'] must be a string", key);
    return false;
  }
  out = s;
  return true;
}

bool int_item(PyObject* module, PyObject* dict, const char* key, int& out) {
  PyObject* item = required(module, dict, key);
  if (!item) return false;
  const long v = PyLong_Check(item) ? PyLong_AsLong(item) : -1;
  if (!PyLong_Check(item) || (v == -1 && PyErr_Occurred()) || v < 0 || v > 1 << 30) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "rti['%s'] must be a non-negative integer", key);
    return false;
  }
  out = static_cast<int>(v);
  return true;
}

// the dict of rti_read -> a checked strata::Rti (coefficients copied)
bool parse_rti(PyObject* module, PyObject* dict, Rti& out) {
  if (!PyDict_Check(dict)) {
    PyErr_SetString(state(module)->error, "rti must be the dict rti_read returns");
    return false;
  }
  std::string basis, color;
  if (!int_item(module, dict, "width", out.width) || !int_item(module, dict, "height", out.height) ||
      !int_item(module, dict, "terms", out.terms) || !string_item(module, dict, "basis", basis) ||
      !string_item(module, dict, "color", color))
    return false;
  if (basis == "PTM")
    out.basis = RtiBasis::ptm;
  else if (basis == "HSH")
    out.basis = RtiBasis::hsh;
  else
    return raise_error(module, "rti['basis'] must be 'PTM' or 'HSH'"), false;
  if (color == "RGB")
    out.color = RtiColor::rgb;
  else if (color == "LRGB")
    out.color = RtiColor::lrgb;
  else if (color == "LUM")
    out.color = RtiColor::lum;
  else
    return raise_error(module, "rti['color'] must be 'RGB', 'LRGB' or 'LUM'"), false;
  if (out.width <= 0 || out.height <= 0 || out.pixel_count() > max_rti_pixels)
    return raise_error(module, "rti: width and height must be positive and within the RTI size limit"), false;
  PyObject* coefficients = required(module, dict, "coefficients");
  if (!coefficients) return false;
  Buffer c;
  if (!c.acquire(module, coefficients, "rti['coefficients']", Element::float32, 1)) return false;
  const std::size_t expected = out.pixel_count() * static_cast<std::size_t>(out.functions() * out.terms);
  if (c.count() != expected) {
    PyErr_Format(state(module)->error, "rti['coefficients'] has %zu values; %d x %d pixels of %s %s need %zu", c.count(),
                 out.width, out.height, basis.c_str(), color.c_str(), expected);
    return false;
  }
  out.coefficients.assign(c.floats(), c.floats() + c.count());
  if (out.color == RtiColor::lrgb) {
    PyObject* rgb = required(module, dict, "rgb");
    if (!rgb) return false;
    Buffer r;
    if (!r.acquire(module, rgb, "rti['rgb']", Element::float32, 3)) return false;
    if (r.count() != out.pixel_count()) {
      PyErr_Format(state(module)->error, "rti['rgb'] has %zu colours for %zu pixels", r.count(), out.pixel_count());
      return false;
    }
    out.rgb.assign(r.floats(), r.floats() + r.items());
  }
  const Status valid = out.validate();
  if (!valid.ok()) return raise_status(module, valid), false;
  return true;
}

bool parse_vec3(PyObject* module, PyObject* object, const char* name, std::array<float, 3>& out) {
  if (!PySequence_Check(object) || PySequence_Size(object) != 3) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "%s must be a sequence of 3 numbers", name);
    return false;
  }
  for (Py_ssize_t i = 0; i < 3; ++i) {
    PyObject* item = PySequence_GetItem(object, i);
    const double v = item ? PyFloat_AsDouble(item) : -1.0;
    Py_XDECREF(item);
    if (PyErr_Occurred() || !std::isfinite(v)) {
      PyErr_Clear();
      PyErr_Format(state(module)->error, "%s must hold 3 finite numbers", name);
      return false;
    }
    out[i] = static_cast<float>(v);
  }
  return true;
}

bool parse_matrix(PyObject* module, PyObject* object, const char* name, std::array<float, 16>& out) {
  Buffer b;
  if (b.acquire(module, object, name, Element::float32, 1) && b.count() == 16) {
    std::memcpy(out.data(), b.floats(), 16 * sizeof(float));
    return true;
  }
  PyErr_Clear();
  // a sequence of 16 numbers (or of 4 rows of 4, as mathutils.Matrix)
  PyObject* flat = PySequence_Check(object) ? PySequence_List(object) : nullptr;
  bool ok = flat != nullptr;
  std::vector<double> values;
  for (Py_ssize_t i = 0; ok && i < PyList_Size(flat); ++i) {
    PyObject* item = PyList_GetItem(flat, i);
    if (PySequence_Check(item) && !PyUnicode_Check(item)) {
      for (Py_ssize_t j = 0; ok && j < PySequence_Size(item); ++j) {
        PyObject* x = PySequence_GetItem(item, j);
        values.push_back(x ? PyFloat_AsDouble(x) : 0.0);
        Py_XDECREF(x);
        ok = !PyErr_Occurred();
      }
    } else {
      values.push_back(PyFloat_AsDouble(item));
      ok = !PyErr_Occurred();
    }
  }
  Py_XDECREF(flat);
  if (!ok || values.size() != 16) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "%s must be a 4x4 matrix (16 numbers, row by row)", name);
    return false;
  }
  for (int i = 0; i < 16; ++i) out[i] = static_cast<float>(values[i]);
  return true;
}

PyObject* pixels_result(const std::vector<float>& rgba, int width, int height) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  if (!set_item(d, "pixels", vector_array(rgba, "f")) || !set_item(d, "width", PyLong_FromLong(width)) ||
      !set_item(d, "height", PyLong_FromLong(height))) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyDoc_STRVAR(rti_read_doc,
             "rti_read(path, *, progress=None) -> dict\n--\n\n"
             "Read an RTI: a PTM 1.2 file (.ptm: RGB, LRGB, LUM), an HSH .rti (2nd/3rd order) or a\n"
             "relight folder (or its info.json). Returns {'width', 'height', 'basis' ('PTM'|'HSH'),\n"
             "'color' ('RGB'|'LRGB'|'LUM'), 'terms', 'format', 'coefficients' (float32, per pixel\n"
             "bottom row first), 'rgb' (float32 x 3 for LRGB, else None)}. Raises strata.Error naming\n"
             "the file and the problem (unsupported variant, truncated payload, absurd size).");

PyObject* rti_read_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"path", "progress", nullptr};
    const char* path = nullptr;
    PyObject* progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "s|$O:rti_read", const_cast<char**>(keywords), &path, &progress_object))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    const std::string file = path;
    Rti rti;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object,
                                          [&] { return read_rti(file, rti); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return rti_dict(rti);
  });
}

PyDoc_STRVAR(rti_write_doc,
             "rti_write(path, rti, *, kind='PTM', image_format='jpg')\n--\n\n"
             "Write an RTI dict: kind 'PTM' (PTM 1.2 RAW), 'HSH' (.rti, RGB HSH only) or 'RELIGHT' (a\n"
             "folder: info.json + plane images, image_format 'jpg' or 'png').");

PyObject* rti_write_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"path", "rti", "kind", "image_format", nullptr};
    const char* path = nullptr;
    PyObject* dict = nullptr;
    const char* kind = "PTM";
    const char* image_format = "jpg";
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "sO|$ss:rti_write", const_cast<char**>(keywords), &path, &dict, &kind,
                                     &image_format))
      return nullptr;
    Rti rti;
    if (!parse_rti(module, dict, rti)) return nullptr;
    const std::string k = kind, file = path, ext = image_format;
    if (k != "PTM" && k != "HSH" && k != "RELIGHT") return raise_error(module, "kind must be 'PTM', 'HSH' or 'RELIGHT'"), nullptr;
    const Status status = run_without_gil(nullptr, [&] {
      if (k == "PTM") return write_ptm(file, rti);
      if (k == "HSH") return write_hsh(file, rti);
      return write_relight(file, rti, ext);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    Py_RETURN_NONE;
  });
}

bool parse_mode(PyObject* module, const char* mode, RelightMode& out) {
  const std::string m = mode;
  if (m == "STANDARD") out = RelightMode::standard;
  else if (m == "SPECULAR") out = RelightMode::specular_enhancement;
  else if (m == "DIFFUSE_GAIN") out = RelightMode::diffuse_gain;
  else if (m == "NORMALS") out = RelightMode::normals;
  else return raise_error(module, "mode must be 'STANDARD', 'SPECULAR', 'DIFFUSE_GAIN' or 'NORMALS'"), false;
  return true;
}

PyDoc_STRVAR(rti_relight_doc,
             "rti_relight(rti, *, light=(0, 0, 1), mode='STANDARD', kd=0.6, ks=0.5, exponent=40.0,\n"
             "            gain=4.0, progress=None) -> dict\n--\n\n"
             "Relight an RTI dict for a light direction (image frame: +x right, +y up, +z towards the\n"
             "camera). Modes: 'STANDARD', 'SPECULAR' (kd * colour + ks * (n.h)^exponent), 'DIFFUSE_GAIN'\n"
             "(C(n) + gain * (C(l) - C(n))), 'NORMALS' (false colour). Returns {'pixels' (float32 RGBA,\n"
             "bottom row first, for Image.pixels), 'width', 'height'}.");

PyObject* rti_relight_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"rti", "light", "mode", "kd", "ks", "exponent", "gain", "progress", nullptr};
    PyObject* dict = nullptr;
    PyObject* light = nullptr;
    const char* mode = "STANDARD";
    RelightParams params;
    PyObject* progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$OsffffO:rti_relight", const_cast<char**>(keywords), &dict, &light,
                                     &mode, &params.kd, &params.ks, &params.exponent, &params.gain, &progress_object))
      return nullptr;
    if (light && !parse_vec3(module, light, "light", params.light)) return nullptr;
    if (!parse_mode(module, mode, params.mode)) return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Rti rti;
    if (!parse_rti(module, dict, rti)) return nullptr;
    std::vector<float> rgba;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object,
                                          [&] { return rti_relight(rti, params, rgba, progress); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return pixels_result(rgba, rti.width, rti.height);
  });
}

PyDoc_STRVAR(rti_bake_doc,
             "rti_bake(rti, mesh, *, width=1024, height=1024, mapping='UV', view=None, projection=None,\n"
             "         dilate=2, progress=None) -> dict\n--\n\n"
             "Bake an RTI's normals and albedo into a layer's UV space. `mesh` is a mesh dict (as\n"
             "mesh_check; loop_uvs required, world space). mapping 'UV': the RTI image is the texture\n"
             "space; 'PROJECTION': `view` (the camera's matrix_world inverted) and `projection`\n"
             "(camera.calc_matrix_camera for the RTI's size), 4x4 row by row. Returns {'normal_pixels'\n"
             "(tangent-space normal map, float32 RGBA), 'albedo_pixels' (base colour, alpha = seen),\n"
             "'width', 'height', 'texels_covered', 'texels_in_uv'}; with coefficients=True also\n"
             "'coefficient_planes': a list of float32 RGBA planes holding, three values per texel and plane\n"
             "(alpha 1), the RTI's coefficients, its LRGB colour and its normal (RTI frame; 0 = not seen),\n"
             "for render()'s layer 'rti' and the layer view.");

PyDoc_STRVAR(rti_weights_doc,
             "rti_weights(basis, terms, light) -> (weights, half)\n--\n\n"
             "The basis weights (9 floats, unused terms 0) of a light direction (RTI frame) for basis\n"
             "'PTM' or 'HSH', and the Blinn half vector between the light and the viewer (+z): what\n"
             "the GPU layer view passes its shader, computed by the same code as the CPU renderer.");

PyObject* rti_weights_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"basis", "terms", "light", nullptr};
    const char* basis = nullptr;
    int terms = 0;
    PyObject* light = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "siO:rti_weights", const_cast<char**>(keywords), &basis, &terms, &light))
      return nullptr;
    const std::string b = basis;
    if (b != "PTM" && b != "HSH") return raise_error(module, "basis must be 'PTM' or 'HSH'"), nullptr;
    if (b == "PTM" ? terms != 6 : (terms != 4 && terms != 9))
      return raise_error(module, "terms must be 6 for a PTM, 4 or 9 for HSH"), nullptr;
    RelightParams params;
    if (!parse_vec3(module, light, "light", params.light)) return nullptr;
    const RtiRelightSetup setup =
        rti_relight_setup(b == "PTM" ? RtiBasis::ptm : RtiBasis::hsh, RtiColor::rgb, terms, params);
    PyObject* weights = float_tuple(setup.weights, 9);
    PyObject* half = weights ? float_tuple(setup.half, 3) : nullptr;
    if (!half) {
      Py_XDECREF(weights);
      return nullptr;
    }
    return Py_BuildValue("(NN)", weights, half);
  });
}

PyObject* rti_bake_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"rti", "mesh", "width", "height", "mapping", "view", "projection", "dilate",
                                     "coefficients", "progress", nullptr};
    PyObject *dict = nullptr, *mesh_object = nullptr, *view = Py_None, *projection = Py_None, *progress_object = Py_None;
    RtiBakeOptions options;
    const char* mapping = "UV";
    int coefficients = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$iisOOipO:rti_bake", const_cast<char**>(keywords), &dict,
                                     &mesh_object, &options.width, &options.height, &mapping, &view, &projection,
                                     &options.dilate, &coefficients, &progress_object))
      return nullptr;
    options.coefficients = coefficients != 0;
    const std::string m = mapping;
    if (m == "UV") {
      options.mapping = RtiMapping::uv;
    } else if (m == "PROJECTION") {
      options.mapping = RtiMapping::projection;
      if (view == Py_None || projection == Py_None)
        return raise_error(module, "mapping 'PROJECTION' needs the camera's view and projection matrices"), nullptr;
      if (!parse_matrix(module, view, "view", options.view) ||
          !parse_matrix(module, projection, "projection", options.projection))
        return nullptr;
    } else {
      return raise_error(module, "mapping must be 'UV' or 'PROJECTION'"), nullptr;
    }
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Rti rti;
    if (!parse_rti(module, dict, rti)) return nullptr;
    MeshBuffers mesh;
    if (!parse_mesh(module, mesh_object, "mesh", mesh)) return nullptr;
    RtiBakeResult result;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object,
                                          [&] { return rti_bake(rti, mesh.view, options, result, progress); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* d = PyDict_New();
    if (!d) return nullptr;
    if (!set_item(d, "normal_pixels", vector_array(result.normal_rgba, "f")) ||
        !set_item(d, "albedo_pixels", vector_array(result.albedo_rgba, "f")) ||
        !set_item(d, "width", PyLong_FromLong(result.width)) || !set_item(d, "height", PyLong_FromLong(result.height)) ||
        !set_item(d, "texels_covered", PyLong_FromSize_t(result.texels_covered)) ||
        !set_item(d, "texels_in_uv", PyLong_FromSize_t(result.texels_in_uv))) {
      Py_DECREF(d);
      return nullptr;
    }
    if (options.coefficients) {
      PyObject* planes = PyList_New(0);
      if (!planes || !set_item(d, "coefficient_planes", planes)) {
        Py_DECREF(d);
        return nullptr;
      }
      const std::size_t plane_floats = std::size_t(result.width) * std::size_t(result.height) * 4;
      for (int p = 0; p < result.coefficient_planes; ++p) {
        PyObject* plane = typed_array(result.coefficient_rgba.data() + p * plane_floats, plane_floats * sizeof(float), "f");
        const int added = plane ? PyList_Append(planes, plane) : -1;
        Py_XDECREF(plane);
        if (added < 0) {
          Py_DECREF(d);
          return nullptr;
        }
      }
    }
    return d;
  });
}

PyMethodDef rti_methods[] = {
    {"rti_read", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rti_read_entry)), METH_VARARGS | METH_KEYWORDS,
     rti_read_doc},
    {"rti_write", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rti_write_entry)),
     METH_VARARGS | METH_KEYWORDS, rti_write_doc},
    {"rti_relight", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rti_relight_entry)),
     METH_VARARGS | METH_KEYWORDS, rti_relight_doc},
    {"rti_bake", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rti_bake_entry)), METH_VARARGS | METH_KEYWORDS,
     rti_bake_doc},
    {"rti_weights", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(rti_weights_entry)),
     METH_VARARGS | METH_KEYWORDS, rti_weights_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_rti_functions(PyObject* module) { return PyModule_AddFunctions(module, rti_methods); }

}  // namespace strata::py
