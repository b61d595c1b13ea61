"""Shared fixtures for the Blender-side tests."""

import os
import tempfile

import bpy


def reset_scene():
    """An empty scene with no objects, meshes, materials, images or keyframes left from earlier tests."""
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.images,
                       bpy.data.cameras, bpy.data.lights):
        for item in list(collection):
            collection.remove(item)
    scene = bpy.context.scene
    for child in list(scene.collection.children):
        bpy.data.collections.remove(child)
    scene.animation_data_clear()  # e.g. an epoch keyframed by an earlier test
    return scene


def add_cube(name, size=2.0, location=(0.0, 0.0, 0.0), layer_index=None):
    """A cube mesh object (Blender's own primitive) linked to the scene, optionally a layer."""
    bpy.ops.mesh.primitive_cube_add(size=size, location=location)
    obj = bpy.context.active_object
    obj.name = name
    obj.data.name = name
    if layer_index is not None:
        obj.strata.is_layer = True
        obj.strata.layer_index = layer_index
    return obj


def select_only(objects):
    for obj in bpy.context.view_layer.objects:
        obj.select_set(False)
    for obj in objects:
        obj.select_set(True)
    if objects:
        bpy.context.view_layer.objects.active = objects[0]


def temp_dir(prefix):
    return tempfile.mkdtemp(prefix=f"strata_{prefix}_")


def build_dir():
    return os.environ.get("STRATA_BUILD_DIR", "build")


def addon_module():
    """The add-on's module name for addon_utils: the extension's when the runner installed the zip
    (Blender 4.2+), the legacy add-on's otherwise. Tests import it as ``strata`` either way."""
    return os.environ.get("STRATA_ADDON_MODULE", "strata")


def image_material(name, image):
    """A material whose Principled BSDF takes its base colour from ``image``."""
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    tree = material.node_tree
    node = tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    return material


def top_camera(scene, scale):
    """The scene's camera: orthographic, ``scale`` wide, 10 above the origin looking down -Z."""
    data = bpy.data.cameras.new("Top")
    data.type, data.ortho_scale = "ORTHO", scale
    camera = bpy.data.objects.new("Top", data)
    camera.location = (0.0, 0.0, 10.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return camera


def missing_image_on(obj):
    """Links an image whose file is gone (saved, loaded, deleted, reloaded) as ``obj``'s base
    colour; returns the image."""
    folder = temp_dir("missing_image")
    path = os.path.join(folder, "gone.png")
    source = bpy.data.images.new("Source", 4, 4)
    source.filepath_raw = path
    source.file_format = "PNG"
    source.save()
    image = bpy.data.images.load(path, check_existing=False)
    obj.data.materials.clear()
    obj.data.materials.append(image_material("Painted", image))
    os.remove(path)
    os.rmdir(folder)
    image.reload()
    return image
