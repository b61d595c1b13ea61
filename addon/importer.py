# SPDX-License-Identifier: GPL-3.0-or-later
"""Import Layered Artifact (a manifest, docs/manifest.md) and Height Map to Normal Map.

``manifest.load`` checks the whole manifest and every file's path before anything is created;
``build`` then imports the meshes with Blender's own importers, builds the materials and the
layer settings, and hands the epochs to ``aging``. If anything fails on the way, everything the
import created (objects, meshes, materials, images, node groups, the collection) is removed
again, so the scene is as it was: an import is all or nothing.
"""

import math
import os

import bpy
from bpy.props import BoolProperty, FloatProperty, FloatVectorProperty, StringProperty
from bpy_extras.io_utils import ImportHelper
from mathutils import Matrix

from . import _strata, aging
from .pure import layers, manifest, materials
from .pure.manifest import ManifestError
from .registration import StrataSubPanel, class_registration

# the datablock collections an importer may add to; checked before and after
_DATA = ("objects", "meshes", "materials", "images", "node_groups", "textures", "cameras", "lights", "actions",
         "armatures", "curves", "collections", "worlds")
# removal order: users before what they use
_REMOVE_ORDER = ("objects", "collections", "cameras", "lights", "armatures", "curves", "meshes", "materials",
                 "node_groups", "textures", "images", "actions", "worlds")

MAP_LABEL = "Strata {}"  # label of the Image Texture node of a map: aging and tests find it by this


def _operator(idname):
    """The bpy.ops operator ``idname`` when this Blender has it, else None."""
    module, name = idname.split(".")
    op = getattr(getattr(bpy.ops, module), name)
    try:
        op.get_rna_type()
    except KeyError:
        return None
    return op


# identity axes (files are read as they are; manifest.up_axis is applied by us, the same for every
# format). New C++ importers first; the Python ones of Blender 3.x where those are missing.
_IMPORTERS = {
    "OBJ": (("wm.obj_import", {"forward_axis": "Y", "up_axis": "Z"}),
            ("import_scene.obj", {"axis_forward": "Y", "axis_up": "Z", "use_split_objects": False})),
    "PLY": (("wm.ply_import", {"forward_axis": "Y", "up_axis": "Z"}),
            ("import_mesh.ply", {})),
    "STL": (("wm.stl_import", {"forward_axis": "Y", "up_axis": "Z"}),
            ("import_mesh.stl", {"axis_forward": "Y", "axis_up": "Z"})),
    "GLTF": (("import_scene.gltf", {}),),
}


def importer_for(fmt):
    """(operator, keyword arguments) that reads files of ``fmt`` in this Blender, or None."""
    for idname, kwargs in _IMPORTERS[fmt]:
        op = _operator(idname)
        if op is not None:
            return op, kwargs
    return None


def _relative(plan, path):
    return os.path.relpath(path, plan.folder).replace(os.sep, "/")


class _Snapshot:
    """What existed before the import, so that everything new can be removed."""

    def __init__(self, context):
        self.before = {name: set(getattr(bpy.data, name)) for name in _DATA}
        self.selected = list(context.selected_objects)
        self.active = context.view_layer.objects.active
        self.active_collection = context.view_layer.active_layer_collection

    def new(self, name):
        return [item for item in getattr(bpy.data, name) if item not in self.before[name]]

    def rollback(self, context):
        for name in _REMOVE_ORDER:
            collection = getattr(bpy.data, name)
            for item in self.new(name):
                try:
                    collection.remove(item)
                except (ReferenceError, RuntimeError):
                    pass  # already gone with its owner
        self.restore_selection(context)

    def restore_selection(self, context):
        try:
            context.view_layer.active_layer_collection = self.active_collection
        except (ReferenceError, TypeError, RuntimeError):
            pass
        for obj in context.view_layer.objects:
            obj.select_set(obj in self.selected)
        context.view_layer.objects.active = self.active


def _find_layer_collection(root, collection):
    if root.collection == collection:
        return root
    for child in root.children:
        found = _find_layer_collection(child, collection)
        if found is not None:
            return found
    return None


def _conversion(plan, fmt, scene):
    """Matrix from the file's coordinates to the scene's: the manifest's unit and up axis."""
    scale = plan.unit_scale / (scene.unit_settings.scale_length or 1.0)
    matrix = Matrix.Scale(scale, 4)
    if plan.up_axis == "Y" and fmt != "GLTF":  # glTF is Y-up by definition; its importer converts
        matrix = matrix @ Matrix.Rotation(math.pi / 2, 4, "X")
    return matrix


def import_mesh_objects(plan, path, fmt, where, context, collection):
    """Read one mesh file into mesh objects in ``collection``, transforms applied (the objects sit
    at the origin with identity matrices, vertices in scene units). Raises ManifestError."""
    found = importer_for(fmt)
    relative = _relative(plan, path)
    if found is None:
        raise ManifestError(f"{where}: this Blender ({bpy.app.version_string}) has no {fmt} importer")
    op, kwargs = found
    objects_before = set(bpy.data.objects)
    try:
        result = op(filepath=path, **kwargs)
    except (RuntimeError, ValueError, TypeError, AttributeError, KeyError, IndexError) as error:
        detail = str(error).strip().splitlines()[-1] if str(error).strip() else type(error).__name__
        raise ManifestError(f"{where}: Blender could not read '{relative}' ({detail})") from None
    new = [o for o in bpy.data.objects if o not in objects_before]
    meshes = [o for o in new if o.type == "MESH" and len(o.data.polygons) > 0]
    for obj in new:
        if obj not in meshes:
            bpy.data.objects.remove(obj)
    if "FINISHED" not in result or not meshes:
        raise ManifestError(f"{where}: '{relative}' holds no mesh with faces (the file is empty or corrupt)")
    conversion = _conversion(plan, fmt, context.scene)
    for obj in meshes:
        for owner in list(obj.users_collection):
            owner.objects.unlink(obj)
        collection.objects.link(obj)
        if obj.data.users > 1:
            obj.data = obj.data.copy()
        obj.data.transform(conversion @ obj.matrix_world)
        if (conversion @ obj.matrix_world).determinant() < 0.0:
            obj.data.flip_normals()
        obj.parent = None
        obj.matrix_world = Matrix.Identity(4)
    return meshes


def _load_image(plan, texture, where):
    relative = _relative(plan, texture.path)
    try:
        image = bpy.data.images.load(texture.path, check_existing=False)
    except RuntimeError:
        raise ManifestError(f"{where}: Blender could not read the image '{relative}'") from None
    width, height = image.size
    if width == 0 or height == 0 or not image.has_data:
        bpy.data.images.remove(image)
        raise ManifestError(f"{where}: '{relative}' is not a readable image (corrupt or unsupported)")
    materials.set_color_space(image, texture.color_space)
    return image


def normal_image_from_height(plan, texture, settings, name, where):
    """A packed float image with the tangent-space normal map of a height map file (native, OpenImageIO)."""
    relative = _relative(plan, texture.path)
    try:
        result = _strata.height_file_to_normal(texture.path, size_u=settings.size[0], size_v=settings.size[1],
                                               height_scale=settings.height_scale, strength=settings.strength)
    except _strata.Error as error:
        raise ManifestError(f"{where}: '{relative}' cannot be converted to a normal map ({error})") from None
    return new_normal_image(name, result)


def new_normal_image(name, result):
    """A Blender image (float, Non-Color, packed) from a height_*_to_normal result."""
    image = bpy.data.images.new(name, result["width"], result["height"], alpha=True, float_buffer=True)
    materials.set_color_space(image, "Non-Color")  # first: changing it later resets a generated image's pixels
    image.pixels.foreach_set(result["pixels"])
    image.file_format = "OPEN_EXR"  # packed as a float file, so it is saved with the .blend
    try:
        image.pack()
    except RuntimeError:
        pass  # kept in memory only
    return image


# --- materials


def _occlusion_group():
    """The node group materials.py reads occlusion from (the glTF add-on's convention)."""
    name = "glTF Material Output"
    group = bpy.data.node_groups.get(name)
    if group is None:
        group = bpy.data.node_groups.new(name, "ShaderNodeTree")
    if hasattr(group, "interface"):  # Blender 4.0+
        if not any(getattr(i, "name", "") == "Occlusion" for i in group.interface.items_tree):
            group.interface.new_socket(name="Occlusion", in_out="INPUT", socket_type="NodeSocketFloat")
    elif "Occlusion" not in group.inputs:
        group.inputs.new("NodeSocketFloat", "Occlusion")
    return group


def _image_node(tree, image, key, x, y):
    node = tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    node.label = MAP_LABEL.format(key)
    node.name = MAP_LABEL.format(key)
    node.location = (x, y)
    return node


def build_material(name, images, normal_strength=1.0, bump_strength=1.0, base_color=None):
    """A Principled BSDF material wired to ``images`` (map key -> Image; 'normal' through a
    Normal Map node, 'height' through a Bump node, 'occlusion' into a glTF Material Output group)."""
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    tree = material.node_tree
    principled = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    if base_color is not None:
        principled.inputs["Base Color"].default_value = (*base_color, 1.0)
    link = tree.links.new
    x = principled.location.x - 600
    y = principled.location.y + 300
    if "base_color" in images:
        node = _image_node(tree, images["base_color"], "base_color", x, y)
        link(node.outputs["Color"], principled.inputs["Base Color"])
    for i, key in enumerate(("roughness", "metallic")):
        if key in images:
            node = _image_node(tree, images[key], key, x, y - 300 * (i + 1))
            link(node.outputs["Color"], principled.inputs[key.capitalize()])
    normal_out = None
    if "normal" in images:
        node = _image_node(tree, images["normal"], "normal", x - 300, y - 900)
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        normal_map.location = (x, y - 900)
        normal_map.inputs["Strength"].default_value = normal_strength
        link(node.outputs["Color"], normal_map.inputs["Color"])
        normal_out = normal_map.outputs["Normal"]
    if "height" in images:
        node = _image_node(tree, images["height"], "height", x - 300, y - 1200)
        bump = tree.nodes.new("ShaderNodeBump")
        bump.location = (x + 200, y - 1100)
        bump.inputs["Strength"].default_value = bump_strength
        link(node.outputs["Color"], bump.inputs["Height"])
        if normal_out is not None:
            link(normal_out, bump.inputs["Normal"])
        normal_out = bump.outputs["Normal"]
    if normal_out is not None:
        link(normal_out, principled.inputs["Normal"])
    if "occlusion" in images:
        node = _image_node(tree, images["occlusion"], "occlusion", x, y - 1500)
        group = tree.nodes.new("ShaderNodeGroup")
        group.node_tree = _occlusion_group()
        group.location = (x + 300, y - 1500)
        link(node.outputs["Color"], group.inputs["Occlusion"])
    return material


# --- the import


def _layer_images(plan, layer, textures, where, normal_name):
    """map key -> Image for one state (the layer's or an epoch's textures)."""
    images = {}
    for key, texture in textures.items():
        if key == "height" and layer.height_to_normal is not None:
            images["normal"] = normal_image_from_height(plan, texture, layer.height_to_normal, normal_name,
                                                        f"{where}.{key}")
        else:
            images[key] = _load_image(plan, texture, f"{where}.{key}")
    return images


def _single_mesh(objects, where, plan, path):
    if len(objects) != 1:
        raise ManifestError(f"{where}: '{_relative(plan, path)}' holds {len(objects)} mesh objects; a layer with "
                            "epochs needs exactly one")
    return objects[0]


def build(context, plan):
    """Create the artifact of ``plan`` in the scene; returns the new collection. All or nothing."""
    snapshot = _Snapshot(context)
    try:
        collection = _build(context, plan)
    except BaseException:
        snapshot.rollback(context)
        raise
    # materials and images a mesh file brought along but the manifest replaced
    for name in ("materials", "images"):
        for item in snapshot.new(name):
            if item.users == 0:
                getattr(bpy.data, name).remove(item)
    for image in snapshot.new("images"):  # "paint.png.001" -> "paint.png" once the file's own copy is gone
        base, dot, number = image.name.rpartition(".")
        if dot and number.isdigit() and len(number) == 3 and base not in bpy.data.images:
            image.name = base
    snapshot.restore_selection(context)
    for obj in collection.objects:
        obj.select_set(True)
    if collection.objects:
        context.view_layer.objects.active = collection.objects[0]
    return collection


def _build(context, plan):
    scene = context.scene
    collection = bpy.data.collections.new(plan.name)
    scene.collection.children.link(collection)
    layer_collection = _find_layer_collection(context.view_layer.layer_collection, collection)
    if layer_collection is not None:
        context.view_layer.active_layer_collection = layer_collection
    collection["strata_manifest"] = plan.path
    collection["strata_epoch_label"] = plan.epoch_label
    all_times = []
    for index, layer in enumerate(plan.layers):
        where = f"layers[{index}]"
        objects = import_mesh_objects(plan, layer.mesh, layer.mesh_format, f"{where}.mesh", context, collection)
        images = _layer_images(plan, layer, layer.textures, f"{where}.textures", f"{plan.name} {layer.name} Normal")
        imported_materials = any(len(o.material_slots) for o in objects)
        material = None
        if images or not imported_materials or layer.epochs:
            material = build_material(f"{plan.name} {layer.name}", images, layer.normal_strength,
                                      layer.bump_strength, base_color=None)
            for obj in objects:
                obj.data.materials.clear()
                obj.data.materials.append(material)
        for i, obj in enumerate(objects):
            obj.name = layer.name if len(objects) == 1 else f"{layer.name}.{i + 1:03d}"
            obj.data.name = obj.name
            settings = obj.strata
            settings.is_layer = True
            settings.layer_index = index
            settings.tint = layer.tint if layer.tint is not None else layers.default_tint(index)
            settings.tint_strength = layer.tint_strength
            settings.highlight = layer.highlight
        if layer.epochs:
            obj = objects[0] if len(objects) == 1 else None
            epoch_meshes, epoch_images = [], {key: [] for key in images}
            for e, epoch in enumerate(layer.epochs):
                here = f"{where}.epochs[{e}]"
                mesh = None
                if epoch.mesh is not None:
                    obj = _single_mesh(objects, f"{where}.mesh", plan, layer.mesh)
                    loaded = import_mesh_objects(plan, epoch.mesh, epoch.mesh_format, f"{here}.mesh", context,
                                                 collection)
                    holder = _single_mesh(loaded, f"{here}.mesh", plan, epoch.mesh)
                    mesh = holder.data
                    mesh.name = f"{layer.name} @ {epoch.time:g}"
                    bpy.data.objects.remove(holder)
                epoch_meshes.append(mesh)
                state = _layer_images(plan, layer, epoch.textures, f"{here}.textures",
                                      f"{plan.name} {layer.name} Normal @ {epoch.time:g}")
                for key in epoch_images:
                    image = state.get(key)
                    if image is not None and tuple(image.size) != tuple(images[key].size):
                        raise ManifestError(
                            f"{here}.textures.{'height' if key == 'normal' and layer.height_to_normal else key}: "
                            f"{image.size[0]} x {image.size[1]} pixels but the layer's map is "
                            f"{images[key].size[0]} x {images[key].size[1]}; the epochs of a map must have one size")
                    epoch_images[key].append(image)
            times = [epoch.time for epoch in layer.epochs]
            if obj is None and any(m is not None for m in epoch_meshes):
                raise ManifestError(f"{where}.mesh: a layer with epoch meshes must be one mesh object")
            for target in objects:
                aging.attach(target, times, epoch_meshes if target == obj else [None] * len(times), epoch_images,
                             material)
            all_times.extend(times)
    if all_times:
        scene.strata.epoch = min(all_times)
    aging.apply_epoch(scene, force=True)
    return collection


def import_artifact(context, filepath):
    """Check the manifest at ``filepath`` and build it; returns (collection, plan)."""
    plan = manifest.load(bpy.path.abspath(filepath))
    return build(context, plan), plan


class STRATA_OT_import_artifact(bpy.types.Operator, ImportHelper):
    """Import a layered artifact described by a Strata manifest (JSON): one mesh file per layer,
    texture maps, layer settings and epochs"""

    bl_idname = "strata.import_artifact"
    bl_label = "Import Layered Artifact"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    filepath: StringProperty(
        name="Manifest",
        description="The artifact's manifest file (JSON, see docs/manifest.md)",
        default="",
        subtype="FILE_PATH",
    )

    def execute(self, context):
        try:
            collection, plan = import_artifact(context, self.filepath)
        except ManifestError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        epochs = sum(len(layer.epochs) for layer in plan.layers)
        note = f", {epochs} epochs" if epochs else ""
        self.report({"INFO"}, f"Imported '{collection.name}': {len(plan.layers)} layers{note}")
        return {"FINISHED"}


class STRATA_OT_height_to_normal(bpy.types.Operator, ImportHelper):
    """Turn a height map image (e.g. micro-profilometry) into a tangent-space normal map, so fine
    relief shows without dense geometry; wire it into the active layer's material"""

    bl_idname = "strata.height_to_normal"
    bl_label = "Height Map to Normal Map"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.png;*.tif;*.tiff;*.exr;*.jpg;*.jpeg;*.hdr", options={"HIDDEN"})
    filepath: StringProperty(
        name="Height Map",
        description="Image file whose first channel is the surface height",
        default="",
        subtype="FILE_PATH",
    )
    strength: FloatProperty(
        name="Strength",
        description="Multiplies the relief: 1 is the physical slope",
        default=1.0,
        min=0.0,
        soft_max=10.0,
    )
    size: FloatVectorProperty(
        name="Size",
        description="Width and height of the surface the map covers, in scene units",
        size=2,
        default=(1.0, 1.0),
        min=1e-6,
        subtype="XYZ",
    )
    height_scale: FloatProperty(
        name="Height Scale",
        description="Height of a pixel value of 1.0, in scene units",
        default=0.01,
        min=1e-9,
        soft_max=1.0,
    )
    apply_to_active: BoolProperty(
        name="Use on Active Object",
        description="Connect the normal map to the active object's material (through a Normal Map node)",
        default=True,
    )

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        try:
            result = _strata.height_file_to_normal(path, size_u=self.size[0], size_v=self.size[1],
                                                   height_scale=self.height_scale, strength=self.strength)
        except _strata.Error as error:
            self.report({"ERROR"}, f"Height map '{os.path.basename(path)}': {error}")
            return {"CANCELLED"}
        image = new_normal_image(f"{os.path.splitext(os.path.basename(path))[0]} Normal", result)
        obj = context.active_object
        where = ""
        if self.apply_to_active and obj is not None and obj.type == "MESH":
            connect_normal_image(obj, image)
            where = f", used by '{obj.name}'"
        self.report({"INFO"}, f"Normal map '{image.name}' ({image.size[0]} x {image.size[1]}){where}")
        return {"FINISHED"}


def connect_normal_image(obj, image):
    """Wire ``image`` into the Principled BSDF of each of the object's materials (one is made when
    it has none) through a Normal Map node, replacing what fed its Normal input."""
    for tree, principled in materials.editable_principled(obj, lambda: build_material(f"{obj.name} Material", {})):
        node = tree.nodes.get(MAP_LABEL.format("normal")) or _image_node(
            tree, image, "normal", principled.location.x - 900, principled.location.y - 600)
        node.image = image
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        normal_map.location = (principled.location.x - 300, principled.location.y - 600)
        tree.links.new(node.outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs["Normal"], principled.inputs["Normal"])


def _menu_import(self, _context):
    self.layout.operator(STRATA_OT_import_artifact.bl_idname, text="Strata Layered Artifact (.json)")


class STRATA_PT_import(StrataSubPanel, bpy.types.Panel):
    bl_label = "Import"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, _context):
        column = self.layout.column(align=True)
        column.operator(STRATA_OT_import_artifact.bl_idname, icon="IMPORT")
        column.operator(STRATA_OT_height_to_normal.bl_idname, icon="IMAGE_DATA")


classes = (STRATA_OT_import_artifact, STRATA_OT_height_to_normal, STRATA_PT_import)


register, unregister = class_registration(classes, menu_entries=(("TOPBAR_MT_file_import", _menu_import),))
