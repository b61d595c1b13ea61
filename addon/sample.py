# SPDX-License-Identifier: GPL-3.0-or-later
"""The generated sample artifacts, built as real Blender objects.

"Painted vessel": a black-figure style vessel with three nested layers: the painted surface
(generated base-colour and normal map images, UV-mapped), a coating under it and the clay
core. "Three plates": the paper's benchmark artifact, three nested rounded slabs at three
levels of detail (46,530 / 186,120 / 744,480 triangles for the three together).
The geometry and textures come from the native core; this module only hands them to Blender.
"""

from itertools import accumulate

import bpy
from bpy.props import EnumProperty, IntProperty
from mathutils import Vector

from . import _strata
from .pure import layers
from .registration import class_registration

VESSEL_LAYERS = (
    # name, material name, base colour (linear), roughness
    ("Painted Surface", "Painted Surface", None, 0.55),
    ("Coating", "Coating", (0.80, 0.74, 0.60, 1.0), 0.35),
    ("Clay Core", "Clay Core", (0.45, 0.22, 0.12, 1.0), 0.9),
)
PLATE_LAYERS = (
    ("Plate Cladding", (0.62, 0.62, 0.66, 1.0), 0.4, 0.8),
    ("Plate Coating", (0.75, 0.55, 0.20, 1.0), 0.5, 0.0),
    ("Plate Core", (0.30, 0.18, 0.10, 1.0), 0.85, 0.0),
)
PLATE_TRIANGLES = (46530, 186120, 744480)


def build_mesh(name, data):
    """A Blender mesh from the native PolyMesh dict (positions, loop_vertices, face_sizes,
    loop_uvs), set with foreach_set."""
    mesh = bpy.data.meshes.new(name)
    face_sizes = data["face_sizes"]
    mesh.vertices.add(len(data["positions"]) // 3)
    mesh.vertices.foreach_set("co", data["positions"])
    mesh.loops.add(len(data["loop_vertices"]))
    mesh.loops.foreach_set("vertex_index", data["loop_vertices"])
    mesh.polygons.add(len(face_sizes))
    mesh.polygons.foreach_set("loop_start", [0, *accumulate(face_sizes)][:-1])
    if not bpy.types.MeshPolygon.bl_rna.properties["loop_total"].is_readonly:
        mesh.polygons.foreach_set("loop_total", face_sizes)  # Blender < 4.0 needs it set
    mesh.polygons.foreach_set("use_smooth", [True] * len(face_sizes))
    uv = mesh.uv_layers.new(name="UVMap")
    uv.data.foreach_set("uv", data["loop_uvs"])
    mesh.update(calc_edges=True)
    return mesh


def generated_image(name, kind, size, colorspace):
    """A packed Blender image filled with a native sample texture."""
    image = bpy.data.images.new(name, width=size, height=size, alpha=True)
    image.colorspace_settings.name = colorspace
    image.pixels.foreach_set(_strata.sample_texture(kind, size, size))
    image.pack()  # kept inside the .blend file
    return image


def principled_material(name, base_color=(0.8, 0.8, 0.8, 1.0), roughness=0.5, metallic=0.0, base_image=None,
                        normal_image=None):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    tree = material.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = base_color
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Metallic"].default_value = metallic
    material.diffuse_color = base_color  # Blender's solid view shows this colour
    if base_image is not None:
        node = tree.nodes.new("ShaderNodeTexImage")
        node.image = base_image
        node.location = (-500, 300)
        tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    if normal_image is not None:
        node = tree.nodes.new("ShaderNodeTexImage")
        node.image = normal_image
        node.location = (-700, -200)
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        normal_map.location = (-300, -200)
        tree.links.new(node.outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs["Normal"], bsdf.inputs["Normal"])
    return material


def _add_layer_object(context, collection, name, mesh, material, index):
    obj = bpy.data.objects.new(name, mesh)
    mesh.materials.append(material)
    collection.objects.link(obj)
    obj.strata.is_layer = True
    obj.strata.layer_index = index
    obj.strata.tint = layers.default_tint(index)
    return obj


def build_vessel(context, *, segments=128, rings=96, texture_size=1024):
    """The painted vessel's three layers in a new collection; returns the objects, outermost first."""
    collection = bpy.data.collections.new("Sample Vessel")
    context.scene.collection.children.link(collection)
    base = generated_image("Vessel Paint", "BASE_COLOR", texture_size, "sRGB")
    normal = generated_image("Vessel Relief", "NORMAL", texture_size, "Non-Color")
    objects = []
    for index, (name, material_name, color, roughness) in enumerate(VESSEL_LAYERS):
        mesh = build_mesh(name, _strata.sample_vessel(index, segments=segments, rings=rings))
        if index == 0:
            material = principled_material(material_name, roughness=roughness, base_image=base, normal_image=normal)
        else:
            material = principled_material(material_name, base_color=color, roughness=roughness)
        objects.append(_add_layer_object(context, collection, name, mesh, material, index))
    return objects


def build_plates(context, *, detail=0):
    """The paper's three material plates at level of detail 0/1/2, in a new collection."""
    collection = bpy.data.collections.new(f"Sample Plates ({PLATE_TRIANGLES[detail]:,} triangles)")
    context.scene.collection.children.link(collection)
    objects = []
    for index, (name, color, roughness, metallic) in enumerate(PLATE_LAYERS):
        mesh = build_mesh(name, _strata.sample_plate(index, detail=detail))
        material = principled_material(name, base_color=color, roughness=roughness, metallic=metallic)
        objects.append(_add_layer_object(context, collection, name, mesh, material, index))
    return objects


class STRATA_OT_add_sample_artifact(bpy.types.Operator):
    """Add a generated layered artifact to try Strata without scan data"""

    bl_idname = "strata.add_sample_artifact"
    bl_label = "Add Sample Artifact"
    bl_options = {"REGISTER", "UNDO"}

    kind: EnumProperty(
        name="Artifact",
        description="Which sample to build",
        items=(
            ("VESSEL", "Painted Vessel", "A painted vessel: textured surface, coating and clay core"),
            ("PLATES", "Three Plates", "The paper's benchmark artifact: three nested material plates"),
        ),
        default="VESSEL",
    )
    detail: IntProperty(
        name="Level of Detail",
        description="Three plates only: 0, 1 or 2 for 46,530 / 186,120 / 744,480 triangles",
        default=0,
        min=0,
        max=2,
    )

    def execute(self, context):
        replaced = remove_untouched_default_cube(context.scene)
        try:
            objects = build_vessel(context) if self.kind == "VESSEL" else build_plates(context, detail=self.detail)
        except (_strata.Error, ValueError, RuntimeError) as error:
            self.report({"ERROR"}, f"Could not build the sample artifact: {error}")
            return {"CANCELLED"}
        select_only(context, objects)
        frame_objects(context, objects)
        triangles = sum(len(o.data.polygons) for o in objects)
        note = " in place of the default Cube" if replaced else ""
        self.report({"INFO"}, f"Added {len(objects)} layers ({triangles:,} faces){note}")
        return {"FINISHED"}


def is_untouched_default_cube(obj):
    """The startup file's Cube as Blender makes it: the 2 m cube at the origin, never edited. The
    0.7 m sample would disappear inside it, so Add Sample Artifact takes its place."""
    if obj.name != "Cube" or obj.type != "MESH" or obj.strata.is_layer or obj.modifiers or obj.parent:
        return False
    mesh = obj.data
    if len(mesh.vertices) != 8 or len(mesh.polygons) != 6 or mesh.users != 1:
        return False
    untouched = (tuple(obj.location) == (0.0, 0.0, 0.0) and tuple(obj.rotation_euler) == (0.0, 0.0, 0.0)
                 and tuple(obj.scale) == (1.0, 1.0, 1.0))
    return untouched and all(max(abs(c) for c in v.co) == 1.0 and min(abs(c) for c in v.co) == 1.0
                             for v in mesh.vertices)


def remove_untouched_default_cube(scene):
    """Removes the untouched default Cube from ``scene`` (undo brings it back); True if it did."""
    cube = scene.objects.get("Cube")
    if cube is None or not is_untouched_default_cube(cube):
        return False
    mesh = cube.data
    bpy.data.objects.remove(cube)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    return True


def select_only(context, objects):
    """``objects`` become the selection, the first one active: Make Layers takes exactly them."""
    # Blender 5.0 keeps the view layer's object list as it was (the removed default Cube as None,
    # the new objects missing) until it is updated
    context.view_layer.update()
    for obj in context.view_layer.objects.selected:
        obj.select_set(False)
    for obj in objects:
        obj.select_set(True)
    context.view_layer.objects.active = objects[0]


def frame_objects(context, objects):
    """Centres the 3D View the operator runs from (none from a script) on ``objects``, at a
    distance where they fill most of it, keeping the view's direction."""
    area = context.area
    if bpy.app.background or area is None or area.type != "VIEW_3D":
        return
    corners = [o.matrix_world @ Vector(c) for o in objects for c in o.bound_box]
    lo = Vector(min(c[i] for c in corners) for i in range(3))
    hi = Vector(max(c[i] for c in corners) for i in range(3))
    r3d = area.spaces.active.region_3d
    r3d.view_location = (lo + hi) / 2
    r3d.view_distance = max((hi - lo).length, 1e-3) * 1.6


classes = (STRATA_OT_add_sample_artifact,)


register, unregister = class_registration(classes)
