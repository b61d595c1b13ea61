# SPDX-License-Identifier: GPL-3.0-or-later
"""The aging browser: one scene slider, ``scene.strata.epoch``, moves every layer through time.

A layer's epochs are states at given times (manifest ``epochs``). For the geometry:
- an epoch mesh with the layer's topology becomes a shape key whose value is *driven* by the
  epoch (piecewise-linear "hat" weights over the epochs, as a Blender simple expression, so no
  Python is needed to evaluate it and renders of a keyframed epoch animate);
- an epoch mesh with another topology is a *variant*: a separate mesh that the object shows
  while that epoch is the nearest one (no interpolation between different topologies).
For textures: each aged map gets a blend image that the material uses; its pixels are the
linear cross-fade of the two neighbouring states, rewritten when the epoch changes. Because
the material really samples that image, the viewport, Cycles/EEVEE, Strata's native renderer
and the print export all see the epoch currently shown.

State lives in the blend file: on the object ``strata_epochs`` (times and kinds, JSON) plus
``strata_epoch_mesh_<k>`` pointers to variant meshes and ``strata_epoch_base`` to the layer's own
mesh; on the material ``strata_crossfade`` (JSON) with the state images kept in unconnected
Image Texture nodes labelled ``Strata <map> @ <time>``.
"""

import json

import bpy
from bpy.app.handlers import persistent

from .pure import manifest
from .registration import StrataSubPanel, class_registration

OBJECT_KEY = "strata_epochs"
MATERIAL_KEY = "strata_crossfade"
_MAP_LABEL = "Strata {}"

try:  # Blender bundles numpy; the cross-fade falls back to plain Python without it
    import numpy as _np
except ImportError:  # pragma: no cover
    _np = None

_applied = {}  # (scene name) -> last epoch applied, to skip work when nothing changed
_blend_cache = {}  # (material name, map) -> (epoch, weights) of the pixels written last


def same_topology(a, b):
    """True when meshes ``a`` and ``b`` have the same vertices and faces (vertex order included)."""
    if len(a.vertices) != len(b.vertices) or len(a.polygons) != len(b.polygons) or len(a.loops) != len(b.loops):
        return False
    la, lb = [0] * len(a.loops), [0] * len(b.loops)
    a.loops.foreach_get("vertex_index", la)
    b.loops.foreach_get("vertex_index", lb)
    return la == lb


def _driver_on(owner, path, scene, expression):
    owner.driver_remove(path)
    fcurve = owner.driver_add(path)
    driver = fcurve.driver
    driver.type = "SCRIPTED"
    while driver.variables:
        driver.variables.remove(driver.variables[0])
    var = driver.variables.new()
    var.name = "e"
    var.type = "SINGLE_PROP"
    var.targets[0].id_type = "SCENE"
    var.targets[0].id = scene
    var.targets[0].data_path = "strata.epoch"
    driver.expression = expression
    for modifier in list(fcurve.modifiers):  # driver_add adds a Generator in some versions
        fcurve.modifiers.remove(modifier)
    return fcurve


def attach(obj, times, meshes, images, material, scene=None):
    """Give ``obj`` its epochs: ``times`` increasing; ``meshes[k]`` the mesh of epoch k or None (the
    layer's own mesh); ``images[map][k]`` the image of that map at epoch k or None (the layer's
    own image, the one ``material``'s ``Strata <map>`` node shows)."""
    scene = scene or bpy.context.scene
    base = obj.data
    kinds = []
    for mesh in meshes:
        if mesh is None:
            kinds.append("BASE")
        elif same_topology(base, mesh):
            kinds.append("KEY")
        else:
            kinds.append("VARIANT")
    knots = [t for t, kind in zip(times, kinds) if kind != "VARIANT"]
    if "KEY" in kinds:
        if base.shape_keys is None:
            obj.shape_key_add(name="Basis", from_mix=False)
        positions = None
        for k, (time, mesh, kind) in enumerate(zip(times, meshes, kinds)):
            if kind != "KEY":
                continue
            key = obj.shape_key_add(name=f"Epoch {time:g}", from_mix=False)
            positions = [0.0] * (len(mesh.vertices) * 3)
            mesh.vertices.foreach_get("co", positions)
            key.data.foreach_set("co", positions)
            key.slider_min, key.slider_max = 0.0, 1.0
            _driver_on(key, "value", scene, manifest.hat_expression(knots, knots.index(time)))
        for mesh, kind in zip(meshes, kinds):
            if kind == "KEY":
                bpy.data.meshes.remove(mesh)  # its positions live on in the shape key
    obj[OBJECT_KEY] = json.dumps({"times": list(times), "kinds": kinds})
    obj["strata_epoch_base"] = base
    for k, (mesh, kind) in enumerate(zip(meshes, kinds)):
        if kind == "VARIANT":
            for slot_material in base.materials:
                mesh.materials.append(slot_material)
            obj[f"strata_epoch_mesh_{k}"] = mesh
    if material is not None and images:
        _attach_crossfade(material, times, images)


def _attach_crossfade(material, times, images):
    tree = material.node_tree
    info = json.loads(material.get(MATERIAL_KEY, "{}"))
    for key, states in images.items():
        if key in info or all(image is None for image in states):  # a material shared by several objects
            continue
        node = tree.nodes.get(_MAP_LABEL.format(key))
        if node is None or node.image is None:
            continue
        own = node.image
        state_nodes = []
        for k, (time, image) in enumerate(zip(times, states)):
            state = tree.nodes.new("ShaderNodeTexImage")
            state.image = image if image is not None else own
            state.name = state.label = f"{_MAP_LABEL.format(key)} @ {time:g}"
            state.location = (node.location.x - 300, node.location.y - 60 * k)
            state.hide = True
            state_nodes.append(state.name)
        blend = bpy.data.images.new(f"{material.name} {key} (epoch)", own.size[0], own.size[1], alpha=True,
                                    float_buffer=own.is_float)
        blend.colorspace_settings.name = own.colorspace_settings.name  # before any pixels are written
        node.image = blend
        info[key] = {"times": list(times), "states": state_nodes, "node": node.name}
    material[MATERIAL_KEY] = json.dumps(info)


def epochs_of(obj):
    """(times, kinds) of an object's epochs, or None."""
    text = obj.get(OBJECT_KEY)
    if not text:
        return None
    data = json.loads(text)
    return data["times"], data["kinds"]


def shown_mesh(obj, epoch):
    """The mesh ``obj`` shows at ``epoch``: the nearest epoch's variant, else the layer's own."""
    found = epochs_of(obj)
    if found is None:
        return obj.data
    times, kinds = found
    k = manifest.nearest_state(times, epoch)
    if kinds[k] == "VARIANT":
        variant = obj.get(f"strata_epoch_mesh_{k}")
        if variant is not None:
            return variant
    return obj.get("strata_epoch_base") or obj.data


def _pixels(image):
    count = image.size[0] * image.size[1] * 4
    if _np is not None:
        buffer = _np.empty(count, dtype=_np.float32)
        image.pixels.foreach_get(buffer)
        return buffer
    from array import array

    buffer = array("f", [0.0]) * count
    image.pixels.foreach_get(buffer)
    return buffer


def _blend_map(material, key, entry, epoch):
    tree = material.node_tree
    node = tree.nodes.get(entry["node"])
    if node is None or node.image is None:
        return
    weights = manifest.hat_weights(entry["times"], epoch)
    signature = tuple(round(w, 6) for w in weights)
    cache_key = (material.name_full, key)
    if _blend_cache.get(cache_key) == (node.image.name_full, signature):
        return
    used = [(w, tree.nodes.get(name)) for w, name in zip(weights, entry["states"]) if w > 0.0]
    if not used or any(n is None or n.image is None for _, n in used):
        return
    target = node.image
    if any(tuple(n.image.size) != tuple(target.size) for _, n in used):
        return
    result = None
    for w, state in used:
        pixels = _pixels(state.image)
        if _np is not None:
            result = pixels * w if result is None else result + pixels * w
        else:
            result = [p * w for p in pixels] if result is None else [r + p * w for r, p in zip(result, pixels)]
    if _np is None:
        from array import array

        result = array("f", result)
    target.pixels.foreach_set(result)
    target.update()
    target.update_tag()  # a depsgraph update of the image: the layer view re-uploads its texture
    _blend_cache[cache_key] = (target.name_full, signature)


def apply_epoch(scene, force=False, epoch=None):
    """Show ``epoch`` (default ``scene.strata.epoch``) everywhere: swap variant meshes and rewrite
    cross-fade images. (Shape keys follow the epoch by their drivers.) Cheap when nothing changed."""
    if not hasattr(scene, "strata"):
        return
    epoch = float(scene.strata.epoch if epoch is None else epoch)
    if not force and _applied.get(scene.name_full) == epoch:
        return
    _applied[scene.name_full] = epoch
    if force:
        _blend_cache.clear()
    materials = set()
    for obj in scene.objects:
        if obj.type != "MESH" or OBJECT_KEY not in obj:
            continue
        mesh = shown_mesh(obj, epoch)
        if obj.data != mesh:
            obj.data = mesh
        for slot in obj.material_slots:
            if slot.material is not None and MATERIAL_KEY in slot.material:
                materials.add(slot.material)
    for material in materials:
        for key, entry in json.loads(material[MATERIAL_KEY]).items():
            _blend_map(material, key, entry, epoch)


def animated_epoch(scene, frame):
    """The epoch an animation gives at ``frame``, or None when the epoch is not keyframed. Needed
    before the frame is evaluated (frame_change_pre), when the property still has the old value."""
    animation = scene.animation_data
    action = animation.action if animation is not None else None
    if action is None:
        return None
    fcurves = getattr(action, "fcurves", None)  # Blender < 5.0 (and single-slot actions in 4.4+)
    if fcurves is None:
        try:
            from bpy_extras import anim_utils

            bag = anim_utils.action_get_channelbag_for_slot(action, animation.action_slot)
            fcurves = bag.fcurves if bag is not None else ()
        except (ImportError, AttributeError):
            return None
    for fcurve in fcurves:
        if fcurve.data_path == "strata.epoch" and not fcurve.mute:
            return float(fcurve.evaluate(frame))
    return None


@persistent
def _on_frame_change_pre(scene, _depsgraph=None):
    epoch = animated_epoch(scene, scene.frame_current + scene.frame_subframe)
    apply_epoch(scene, epoch=epoch)


@persistent
def _on_frame_change(scene, _depsgraph=None):
    apply_epoch(scene)


@persistent
def _on_depsgraph_update(scene, _depsgraph=None):
    apply_epoch(scene)


@persistent
def _on_load(_dummy=None, _second=None):
    _applied.clear()
    _blend_cache.clear()
    for scene in bpy.data.scenes:
        apply_epoch(scene, force=True)


_HANDLERS = (
    (bpy.app.handlers.frame_change_pre, _on_frame_change_pre),
    (bpy.app.handlers.frame_change_post, _on_frame_change),
    (bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
    (bpy.app.handlers.load_post, _on_load),
)


class STRATA_PT_aging(StrataSubPanel, bpy.types.Panel):
    bl_label = "Aging"

    @classmethod
    def poll(cls, context):
        return any(OBJECT_KEY in o for o in context.scene.objects)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.strata, "epoch")
        labels = sorted({c["strata_epoch_label"] for c in bpy.data.collections if "strata_epoch_label" in c})
        if labels:
            layout.label(text=f"Epochs count in: {', '.join(labels)}", icon="TIME")
        for obj in context.scene.objects:
            found = epochs_of(obj) if OBJECT_KEY in obj else None
            if found is None:
                continue
            times, kinds = found
            nearest = manifest.nearest_state(times, context.scene.strata.epoch)
            row = layout.row()
            row.label(text=obj.name, icon="MESH_DATA")
            row.label(text=", ".join(f"{'[' if k == nearest else ''}{t:g}{']' if k == nearest else ''}"
                                     for k, t in enumerate(times)))


classes = (STRATA_PT_aging,)


_register_classes, _unregister_classes = class_registration(classes)


def register():
    _register_classes()
    for handlers, function in _HANDLERS:
        if function not in handlers:
            handlers.append(function)


def unregister():
    for handlers, function in _HANDLERS:
        if function in handlers:
            handlers.remove(function)
    _unregister_classes()
