// 3MF with textures through lib3mf 1.8 (its C interface): one mesh object per layer, its PNG
// embedded as a texture2d resource and per-triangle texture coordinates. 3MF texture space has
// v = 0 at the bottom of the image, as Blender's UVs do, so UVs are written unchanged.
#include <Model/COM/NMR_DLLInterfaces.h>
#include <Model/Classes/NMR_ModelConstants.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <vector>

#include "print_files.hpp"
#include "strata/print_export.hpp"

namespace strata {
namespace {

// owns one lib3mf instance; releases it on every path
struct Lib3mfRef {
  NMR::PLib3MFBase* p = nullptr;
  Lib3mfRef() = default;
  Lib3mfRef(const Lib3mfRef&) = delete;
  Lib3mfRef& operator=(const Lib3mfRef&) = delete;
  ~Lib3mfRef() {
    if (p) NMR::lib3mf_release(p);
  }
};

Status lib3mf_error(NMR::PLib3MFBase* instance, const std::string& what, const std::string& path) {
  std::string why;
  if (instance) {
    DWORD code = 0;
    LPCSTR message = nullptr;
    if (NMR::lib3mf_getlasterror(instance, &code, &message) == LIB3MF_OK && message) why = message;
  }
  if (why.empty()) why = "lib3mf failed";
  return Status::io("cannot write 3MF '" + path + "': " + what + ": " + why);
}

// the package is built in memory and written by us: lib3mf 1.8 lets a failed file write
// (a full disk) escape as an exception from a destructor, which would end Blender
struct MemoryStream {
  std::vector<unsigned char> data;
  std::size_t position = 0;
};

uint32_t write_callback(unsigned char* bytes, uint32_t count, void* user) {
  auto* s = static_cast<MemoryStream*>(user);
  try {
    if (s->data.size() < s->position + count) s->data.resize(s->position + count);
  } catch (...) {
    return 1;
  }
  std::copy(bytes, bytes + count, s->data.begin() + long(s->position));
  s->position += count;
  return 0;
}

uint32_t seek_callback(uint64_t position, void* user) {
  auto* s = static_cast<MemoryStream*>(user);
  s->position = std::size_t(position);
  return 0;
}

#define STRATA_3MF(call, instance, what) \
  do {                                   \
    if ((call) != LIB3MF_OK) return lib3mf_error((instance), (what), path); \
  } while (0)

}  // namespace

Status write_3mf(const std::string& path, const std::vector<const PrintMesh*>& meshes,
                 const std::vector<std::string>& png_paths, const std::vector<std::string>& png_names,
                 const std::function<Status()>& wait_for_pngs) {
  Lib3mfRef model;
  if (NMR::lib3mf_createmodel(&model.p) != LIB3MF_OK || !model.p)
    return Status::io("cannot write 3MF '" + path + "': lib3mf could not create a model");
  STRATA_3MF(NMR::lib3mf_model_setunit(model.p, NMR::MODELUNIT_MILLIMETER), model.p, "setting the unit");
  // the attachments are filled at the end: the geometry is built while the PNGs are encoded
  std::vector<std::unique_ptr<Lib3mfRef>> attachments(meshes.size());
  for (std::size_t li = 0; li < meshes.size(); ++li) {
    const PrintMesh& m = *meshes[li];
    DWORD texture_id = 0;
    const bool textured = li < png_paths.size() && !png_paths[li].empty();
    attachments[li] = std::make_unique<Lib3mfRef>();
    Lib3mfRef& attachment = *attachments[li];
    Lib3mfRef texture, mesh, handler, item;
    if (textured) {
      std::string uri = "/3D/Textures/" + png_names[li];
      STRATA_3MF(NMR::lib3mf_model_addattachmentutf8(model.p, uri.data(),
                                                    const_cast<char*>(PACKAGE_TEXTURE_RELATIONSHIP_TYPE),
                                                    &attachment.p),
                 model.p, "adding texture " + png_names[li]);
      STRATA_3MF(NMR::lib3mf_model_addtexture2dfromattachment(model.p, attachment.p, &texture.p), model.p,
                 "adding texture resource");
      STRATA_3MF(NMR::lib3mf_texture2d_setcontenttype(texture.p, NMR::MODELTEXTURETYPE_PNG), texture.p,
                 "setting the texture type");
      STRATA_3MF(NMR::lib3mf_texture2d_settilestyleuv(texture.p, NMR::MODELTEXTURETILESTYLE_WRAP,
                                                      NMR::MODELTEXTURETILESTYLE_WRAP),
                 texture.p, "setting the texture tiling");
      STRATA_3MF(NMR::lib3mf_resource_getresourceid(texture.p, &texture_id), texture.p, "texture id");
    }
    STRATA_3MF(NMR::lib3mf_model_addmeshobject(model.p, &mesh.p), model.p, "adding layer '" + m.name + "'");
    STRATA_3MF(NMR::lib3mf_object_setnameutf8(mesh.p, m.name.c_str()), mesh.p, "naming layer");
    std::vector<NMR::MODELMESHVERTEX> vertices(m.vertex_count());
    for (std::size_t v = 0; v < vertices.size(); ++v)
      for (int i = 0; i < 3; ++i) vertices[v].m_fPosition[i] = m.positions_mm[v * 3 + i];
    std::vector<NMR::MODELMESHTRIANGLE> triangles(m.triangle_count());
    for (std::size_t t = 0; t < triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) triangles[t].m_nIndices[k] = DWORD(m.tri_vertices[t * 3 + k]);
    STRATA_3MF(NMR::lib3mf_meshobject_setgeometry(mesh.p, vertices.data(), DWORD(vertices.size()),
                                                  triangles.data(), DWORD(triangles.size())),
               mesh.p, "setting the geometry of layer '" + m.name + "'");
    if (textured) {
      std::vector<NMR::MODELMESHTEXTURE2D> tex(triangles.size());
      for (std::size_t t = 0; t < tex.size(); ++t) {
        tex[t].m_nTextureID = texture_id;
        for (int k = 0; k < 3; ++k) {
          tex[t].m_fU[k] = m.corner_uvs[t * 6 + k * 2];
          tex[t].m_fV[k] = m.corner_uvs[t * 6 + k * 2 + 1];
        }
      }
      STRATA_3MF(NMR::lib3mf_meshobject_createpropertyhandler(mesh.p, &handler.p), mesh.p, "property handler");
      STRATA_3MF(NMR::lib3mf_propertyhandler_settexturearray(handler.p, tex.data()), handler.p,
                 "texture coordinates of layer '" + m.name + "'");
      // 3MF wants an object-level default property next to per-triangle ones
      Lib3mfRef default_handler;
      STRATA_3MF(NMR::lib3mf_object_createdefaultpropertyhandler(mesh.p, &default_handler.p), mesh.p,
                 "default property handler");
      const float u0 = tex.empty() ? 0.5f : tex[0].m_fU[0], v0 = tex.empty() ? 0.5f : tex[0].m_fV[0];
      STRATA_3MF(NMR::lib3mf_defaultpropertyhandler_settexture(default_handler.p, texture_id, u0, v0),
                 default_handler.p, "default texture of layer '" + m.name + "'");
    }
    STRATA_3MF(NMR::lib3mf_model_addbuilditem(model.p, mesh.p, nullptr, &item.p), model.p, "adding the build item");
  }
  if (wait_for_pngs) STRATA_TRY(wait_for_pngs());
  for (std::size_t li = 0; li < meshes.size(); ++li)
    if (attachments[li]->p)
      STRATA_3MF(NMR::lib3mf_attachment_readfromfileutf8(attachments[li]->p, png_paths[li].c_str()),
                 attachments[li]->p, "reading texture " + png_names[li]);
  Lib3mfRef writer;
  STRATA_3MF(NMR::lib3mf_model_querywriter(model.p, "3mf", &writer.p), model.p, "creating the writer");
  MemoryStream stream;
  stream.data.reserve(1 << 20);
  STRATA_3MF(NMR::lib3mf_writer_writetocallback(writer.p, reinterpret_cast<void*>(&write_callback),
                                                reinterpret_cast<void*>(&seek_callback), &stream),
             writer.p, "building the package");
  return detail::write_whole_file(path, stream.data.data(), stream.data.size());
}

}  // namespace strata
