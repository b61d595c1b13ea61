// Reading a 3MF with lib3mf 1.8 (a reader no one here wrote) for the writer and export tests.
#pragma once

#include <Model/COM/NMR_DLLInterfaces.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <map>
#include <string>
#include <vector>

namespace export_test {

// what lib3mf 1.8 (a reader no one here wrote) finds in a 3MF
struct Lib3mfMesh {
  std::string name;
  std::vector<float> positions;
  std::vector<int32_t> tris;
  std::vector<float> corner_uvs;  // 6 per triangle
  std::vector<DWORD> texture_ids; // per triangle
  bool manifold = false;
};
struct Lib3mfRead {
  bool ok = false;
  std::vector<Lib3mfMesh> meshes;
  std::map<DWORD, std::string> textures;  // id -> the embedded file's bytes
  int wrapped_textures = 0, png_textures = 0;
};

inline Lib3mfRead read_with_lib3mf(const std::string& path) {
#if defined(__SANITIZE_ADDRESS__)
  // lib3mf 1.8's reader leaves 960 bytes of libzip state behind (its bug, not the writer's)
  __lsan::ScopedDisabler lib3mf_reader_leaks;
#endif
  Lib3mfRead r;
  NMR::PLib3MFModel* model = nullptr;
  if (NMR::lib3mf_createmodel(&model) != LIB3MF_OK) return r;
  NMR::PLib3MFModelReader* reader = nullptr;
  BOOL has_next = false;
  if (NMR::lib3mf_model_queryreader(model, "3mf", &reader) == LIB3MF_OK &&
      NMR::lib3mf_reader_readfromfileutf8(reader, path.c_str()) == LIB3MF_OK) {
    r.ok = true;
    NMR::PLib3MFModelResourceIterator* it = nullptr;
    NMR::lib3mf_model_getmeshobjects(model, &it);
    while (it && NMR::lib3mf_resourceiterator_movenext(it, &has_next) == LIB3MF_OK && has_next) {
      NMR::PLib3MFModelResource* res = nullptr;
      NMR::lib3mf_resourceiterator_getcurrent(it, &res);
      Lib3mfMesh m;
      char name[256] = {};
      ULONG needed = 0;
      NMR::lib3mf_object_getnameutf8(res, name, sizeof name, &needed);
      m.name = name;
      DWORD nv = 0, nt = 0;
      NMR::lib3mf_meshobject_getvertexcount(res, &nv);
      NMR::lib3mf_meshobject_gettrianglecount(res, &nt);
      std::vector<NMR::MODELMESHVERTEX> vs(nv);
      std::vector<NMR::MODELMESHTRIANGLE> ts(nt);
      NMR::lib3mf_meshobject_getvertices(res, vs.data(), nv, nullptr);
      NMR::lib3mf_meshobject_gettriangleindices(res, ts.data(), nt, nullptr);
      for (auto& v : vs) m.positions.insert(m.positions.end(), v.m_fPosition, v.m_fPosition + 3);
      for (auto& t : ts)
        for (int k = 0; k < 3; ++k) m.tris.push_back(int32_t(t.m_nIndices[k]));
      BOOL manifold = false;
      NMR::lib3mf_meshobject_ismanifoldandoriented(res, &manifold);
      m.manifold = manifold;
      NMR::PLib3MFPropertyHandler* handler = nullptr;
      NMR::lib3mf_meshobject_createpropertyhandler(res, &handler);
      for (DWORD t = 0; handler && t < nt; ++t) {
        NMR::MODELMESHTEXTURE2D tex{};
        NMR::lib3mf_propertyhandler_gettexture(handler, t, &tex);
        m.texture_ids.push_back(tex.m_nTextureID);
        for (int k = 0; k < 3; ++k) {
          m.corner_uvs.push_back(tex.m_fU[k]);
          m.corner_uvs.push_back(tex.m_fV[k]);
        }
      }
      if (handler) NMR::lib3mf_release(handler);
      NMR::lib3mf_release(res);
      r.meshes.push_back(std::move(m));
    }
    if (it) NMR::lib3mf_release(it);
    NMR::PLib3MFModelResourceIterator* textures = nullptr;
    NMR::lib3mf_model_get2dtextures(model, &textures);
    while (textures && NMR::lib3mf_resourceiterator_movenext(textures, &has_next) == LIB3MF_OK && has_next) {
      NMR::PLib3MFModelResource* res = nullptr;
      NMR::lib3mf_resourceiterator_getcurrent(textures, &res);
      DWORD id = 0;
      NMR::lib3mf_resource_getresourceid(res, &id);
      NMR::eModelTexture2DType type{};
      NMR::lib3mf_texture2d_getcontenttype(res, &type);
      r.png_textures += type == NMR::MODELTEXTURETYPE_PNG;
      NMR::eModelTextureTileStyle u{}, v{};
      NMR::lib3mf_texture2d_gettilestyleuv(res, &u, &v);
      r.wrapped_textures += u == NMR::MODELTEXTURETILESTYLE_WRAP && v == NMR::MODELTEXTURETILESTYLE_WRAP;
      NMR::PLib3MFModelAttachment* attachment = nullptr;
      if (NMR::lib3mf_texture2d_getattachment(res, &attachment) == LIB3MF_OK && attachment) {
        ULONG64 size = 0;
        NMR::lib3mf_attachment_getstreamsize(attachment, &size);
        std::string bytes(size, '\0');
        NMR::lib3mf_attachment_writetobuffer(attachment, reinterpret_cast<BYTE*>(bytes.data()), size);
        r.textures[id] = bytes;
        NMR::lib3mf_release(attachment);
      }
      NMR::lib3mf_release(res);
    }
    if (textures) NMR::lib3mf_release(textures);
  }
  if (reader) NMR::lib3mf_release(reader);
  NMR::lib3mf_release(model);
  return r;
}

}  // namespace export_test
