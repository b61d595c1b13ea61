// _strata.rti_read, rti_write, rti_relight, rti_bake: RTI files, relighting and baking.
//
// An RTI travels between Python and C++ as a dict of plain values and buffers (the keys of
// rti_read's result), so the add-on keeps it without a native object and the core sees it checked.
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

// the dict of rti_read -> a checked strata::Rti (coefficients copied)
bool parse_rti(PyObject* module, PyObject* value, Rti& out) {
  DictArgument dict;
  if (!dict.open(module, value, "rti", {"width", "height", "basis", "color", "terms", "format", "coefficients", "rgb"}))
    return false;
  PyObject* width = dict.require("width");
  PyObject* height = width ? dict.require("height") : nullptr;
  PyObject* terms = height ? dict.require("terms") : nullptr;
  PyObject* basis = terms ? dict.require("basis") : nullptr;
  PyObject* color = basis ? dict.require("color") : nullptr;
  PyObject* coefficients = color ? dict.require("coefficients") : nullptr;
  int basis_index = 0, color_index = 0;
  if (!coefficients || !read_int(module, width, dict.path("width"), out.width, 1, max_image_side) ||
      !read_int(module, height, dict.path("height"), out.height, 1, max_image_side) ||
      !read_int(module, terms, dict.path("terms"), out.terms, 1, max_rti_planes * 3) ||
      !read_choice(module, basis, dict.path("basis"), {"PTM", "HSH"}, basis_index) ||
      !read_choice(module, color, dict.path("color"), {"RGB", "LRGB", "LUM"}, color_index))
    return false;
  out.basis = basis_index == 0 ? RtiBasis::ptm : RtiBasis::hsh;
  out.color = color_index == 0 ? RtiColor::rgb : (color_index == 1 ? RtiColor::lrgb : RtiColor::lum);
  if (out.pixel_count() > max_rti_pixels)
    return fail(module, "rti", std::to_string(out.width) + " x " + std::to_string(out.height) +
                                   " pixels is more than the " + std::to_string(max_rti_pixels >> 20) +
                                   " Mpixels Strata accepts for an RTI");
  Buffer c;
  if (!c.acquire(module, coefficients, dict.path("coefficients").c_str(), Element::float32, 1)) return false;
  const std::size_t expected = out.pixel_count() * static_cast<std::size_t>(out.functions() * out.terms);
  if (c.count() != expected)
    return fail(module, dict.path("coefficients"),
                "has " + std::to_string(c.count()) + " values; " + std::to_string(out.width) + " x " +
                    std::to_string(out.height) + " pixels of " + basis_name(out.basis) + " " + color_name(out.color) +
                    " need " + std::to_string(expected));
  out.coefficients.assign(c.floats(), c.floats() + c.count());
  if (out.color == RtiColor::lrgb) {
    PyObject* rgb = dict.require("rgb");
    if (!rgb) return false;
    Buffer r;
    if (!r.acquire(module, rgb, dict.path("rgb").c_str(), Element::float32, 3)) return false;
    if (r.count() != out.pixel_count())
      return fail(module, dict.path("rgb"), "has " + std::to_string(r.count()) + " colours for " +
                                                std::to_string(out.pixel_count()) + " pixels");
    out.rgb.assign(r.floats(), r.floats() + r.items());
  }
  const Status valid = out.validate();
  if (!valid.ok()) return raise_status(module, valid), false;
  return true;
}

bool parse_light(PyObject* module, PyObject* value, std::array<float, 3>& out) {
  return read_numbers(module, value, "light", out.data(), 3, 3);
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
    PyObject *path = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$O:rti_read", const_cast<char**>(keywords), &path, &progress_object))
      return nullptr;
    std::string file;
    if (!read_path(module, path, "path", file)) return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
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
    PyObject *path = nullptr, *dict = nullptr, *kind_object = nullptr, *format_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OO:rti_write", const_cast<char**>(keywords), &path, &dict,
                                     &kind_object, &format_object))
      return nullptr;
    std::string file;
    int kind = 0, format = 0;
    if (!read_path(module, path, "path", file) ||
        (kind_object && !read_choice(module, kind_object, "kind", {"PTM", "HSH", "RELIGHT"}, kind)) ||
        (format_object && !read_choice(module, format_object, "image_format", {"jpg", "png"}, format)))
      return nullptr;
    Rti rti;
    if (!parse_rti(module, dict, rti)) return nullptr;
    const std::string k = kind == 0 ? "PTM" : kind == 1 ? "HSH" : "RELIGHT", ext = format == 0 ? "jpg" : "png";
    const Status status = run_without_gil(nullptr, [&] {
      if (k == "PTM") return write_ptm(file, rti);
      if (k == "HSH") return write_hsh(file, rti);
      return write_relight(file, rti, ext);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    Py_RETURN_NONE;
  });
}

bool parse_mode(PyObject* module, PyObject* value, RelightMode& out) {
  static const RelightMode modes[] = {RelightMode::standard, RelightMode::specular_enhancement,
                                      RelightMode::diffuse_gain, RelightMode::normals};
  int index = 0;
  if (!read_choice(module, value, "mode", {"STANDARD", "SPECULAR", "DIFFUSE_GAIN", "NORMALS"}, index)) return false;
  out = modes[index];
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
    PyObject *dict = nullptr, *light = nullptr, *mode = nullptr, *kd = nullptr, *ks = nullptr, *exponent = nullptr,
             *gain = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$OOOOOOO:rti_relight", const_cast<char**>(keywords), &dict,
                                     &light, &mode, &kd, &ks, &exponent, &gain, &progress_object))
      return nullptr;
    RelightParams params;
    if ((light && !parse_light(module, light, params.light)) || (mode && !parse_mode(module, mode, params.mode)) ||
        (kd && !read_float(module, kd, "kd", params.kd)) || (ks && !read_float(module, ks, "ks", params.ks)) ||
        (exponent && !read_float(module, exponent, "exponent", params.exponent)) ||
        (gain && !read_float(module, gain, "gain", params.gain)))
      return nullptr;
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
    PyObject *basis_object = nullptr, *terms_object = nullptr, *light = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO:rti_weights", const_cast<char**>(keywords), &basis_object,
                                     &terms_object, &light))
      return nullptr;
    int basis = 0, terms = 0;
    RelightParams params;
    if (!read_choice(module, basis_object, "basis", {"PTM", "HSH"}, basis) ||
        !read_int(module, terms_object, "terms", terms, 1, max_rti_planes * 3) || !parse_light(module, light, params.light))
      return nullptr;
    if (basis == 0 ? terms != 6 : (terms != 4 && terms != 9))
      return fail(module, "terms", std::to_string(terms) + " does not fit the basis (PTM: 6, HSH: 4 or 9)"), nullptr;
    const std::string b = basis == 0 ? "PTM" : "HSH";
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
    PyObject *dict = nullptr, *mesh_object = nullptr, *width = nullptr, *height = nullptr, *mapping = nullptr,
             *view = Py_None, *projection = Py_None, *dilate = nullptr, *coefficients = nullptr,
             *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOOOOOOO:rti_bake", const_cast<char**>(keywords), &dict,
                                     &mesh_object, &width, &height, &mapping, &view, &projection, &dilate,
                                     &coefficients, &progress_object))
      return nullptr;
    RtiBakeOptions options;
    int mapping_index = 0;
    if ((width && !read_int(module, width, "width", options.width, 0, INT32_MAX)) ||
        (height && !read_int(module, height, "height", options.height, 0, INT32_MAX)) ||
        (dilate && !read_int(module, dilate, "dilate", options.dilate, 0, max_image_side)) ||
        (coefficients && !read_bool(module, coefficients, "coefficients", options.coefficients)) ||
        (mapping && !read_choice(module, mapping, "mapping", {"UV", "PROJECTION"}, mapping_index)))
      return nullptr;
    options.mapping = mapping_index == 0 ? RtiMapping::uv : RtiMapping::projection;
    if (options.mapping == RtiMapping::projection) {
      if (view == Py_None || projection == Py_None)
        return fail(module, "mapping", "'PROJECTION' needs the camera's view and projection matrices"), nullptr;
      if (!read_matrix(module, view, "view", options.view.data()) ||
          !read_matrix(module, projection, "projection", options.projection.data()))
        return nullptr;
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
