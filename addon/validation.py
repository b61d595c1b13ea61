# SPDX-License-Identifier: GPL-3.0-or-later
"""Validate Layers: does the layer set meet the conditions under which the layer view is
artifact-free? (closed, manifold, outward, not self-intersecting; consecutive layers nested and
not intersecting). The work is native (CGAL, native/src/validate/validate.cpp) on a worker thread; the
result is stored on the scene so the panel shows it and the print export puts it in report.json.

Validation never blocks anything: the renderer tolerates holes by its selection rule, and the
user decides what to fix.

For the print export: ``last_report(scene)`` is the stored report (a dict, or None when the
layers were never validated), ``validate_scene(scene, depsgraph)`` validates now, stores and
returns it. The report is plain JSON data: {"layers": [{"name", "objects", ...counts}],
"pairs": [{"outer", "inner", "outer_name", "inner_name", ...}], "ok", "epoch", "seconds"}.
"""

import json
import time
from array import array

import bpy
from bpy.props import IntProperty

from . import _strata, bridge, jobs
from .pure import layers
from .registration import NO_LAYERS, StrataSubPanel, class_registration, poll_failed

SCENE_KEY = "strata_validation"


def layer_groups(scene):
    """[(layer index, [objects])] of the scene's layers, outermost first."""
    groups = {}
    for obj in bridge.layer_objects(scene):
        groups.setdefault(obj.strata.layer_index, []).append(obj)
    return sorted(groups.items())


def _geometry(objects, depsgraph):
    """One mesh dict (positions + tri_vertices, world space) for the objects of one layer."""
    parts = [bridge.mesh_arrays(o, depsgraph, uvs=False, normals=False) for o in objects]
    if len(parts) == 1:
        return {"positions": parts[0]["positions"], "tri_vertices": parts[0]["tri_vertices"]}
    positions, tris, offset = array("f"), array("i"), 0
    for part in parts:
        positions.extend(part["positions"])
        tris.extend(v + offset for v in part["tri_vertices"])
        offset += len(part["positions"]) // 3
    return {"positions": positions, "tri_vertices": tris}


def gather(scene, depsgraph):
    """(names, objects per layer, mesh dicts) of the scene's layers, outermost first."""
    groups = layer_groups(scene)
    names = [objects[0].name if len(objects) == 1 else f"layer {index}" for index, objects in groups]
    return names, [objects for _, objects in groups], [_geometry(objects, depsgraph) for _, objects in groups]


def _report(names, object_groups, native, scene, seconds):
    report = {"layers": [], "pairs": [], "ok": bool(native["ok"]), "epoch": float(scene.strata.epoch),
              "seconds": round(seconds, 3)}
    for name, objects, layer in zip(names, object_groups, native["layers"]):
        report["layers"].append({"name": name, "objects": [o.name for o in objects], **layer})
    for pair in native["pairs"]:
        report["pairs"].append({**pair, "outer_name": names[pair["outer"]], "inner_name": names[pair["inner"]]})
    return report


def store(scene, report):
    scene[SCENE_KEY] = json.dumps(report)


def last_report(scene):
    """The stored validation report of ``scene`` (see module docstring), or None."""
    text = scene.get(SCENE_KEY)
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError:
        return None


def validate_scene(scene, depsgraph, progress=None, threads=0):
    """Validate the scene's layers now (on the calling thread; the GIL is released while the
    native code runs), store the report on the scene and return it. ``threads`` 0: Blender's
    count, ``scene.render.threads`` (the command line's ``-t`` when given)."""
    started = time.perf_counter()
    names, object_groups, meshes = gather(scene, depsgraph)
    native = _strata.validate_layers(meshes, progress=progress, threads=int(threads or scene.render.threads))
    report = _report(names, object_groups, native, scene, time.perf_counter() - started)
    store(scene, report)
    return report


def nesting_order(context, objects):
    """(order, warning) for Make Layers: indices of ``objects`` outermost first by CGAL nesting
    tests; where a mesh is open the order falls back to bounding volume and ``warning`` says so.
    On this thread; Make Layers from the UI runs the same two halves around a worker."""
    return order_of(objects, _strata.nesting_order(nesting_meshes(context, objects)))


def nesting_meshes(context, objects):
    """The meshes of ``objects`` as _strata.nesting_order reads them (world space, evaluated)."""
    depsgraph = context.evaluated_depsgraph_get()
    return [_geometry([o], depsgraph) for o in objects]


def order_of(objects, result):
    """(order, warning) from _strata.nesting_order's ``result`` for ``objects`` (nesting_order)."""
    if not result["open"]:
        return result["order"], None
    open_names = ", ".join(f"'{objects[i].name}'" for i in result["open"])
    order = layers.order_outermost_first([bridge.oriented_volume(o) for o in objects])
    return order, (f"{open_names} not closed: layers ordered by bounding volume instead of nesting "
                   "(check the order, or close the meshes)")


def summary(layer):
    """Short text and icon for one layer's results."""
    problems = []
    if layer["border_edges"]:
        problems.append(f"{layer['border_edges']} open edges")
    if layer["non_manifold_edges"] or layer["non_manifold_vertices"]:
        problems.append(f"{layer['non_manifold_edges'] + layer['non_manifold_vertices']} non-manifold")
    if layer["orientation"] == "INWARD":
        problems.append("inside out")
    elif layer["orientation"] == "UNKNOWN" and layer["closed"] and layer["manifold"]:
        problems.append(f"{layer['inconsistent_edges']} flipped edges")
    if layer["self_intersections"]:
        more = "+" if not layer["self_intersections_complete"] else ""
        problems.append(f"{layer['self_intersections']}{more} self-intersections")
    elif not layer["self_intersections_complete"]:
        problems.append("self-intersection test stopped early")
    if not problems:
        return "closed, manifold, outward", "CHECKMARK"
    return ", ".join(problems), "ERROR"


def pair_summary(pair):
    if pair["nesting"] == "INSIDE":
        return f"'{pair['inner_name']}' inside '{pair['outer_name']}'", "CHECKMARK"
    if pair["intersections"]:
        more = "+" if not pair["intersections_complete"] else ""
        return f"'{pair['inner_name']}' crosses '{pair['outer_name']}' ({pair['intersections']}{more} pairs)", "ERROR"
    if pair["nesting"] == "UNKNOWN":
        return f"'{pair['outer_name']}' is open: nesting of '{pair['inner_name']}' unknown", "QUESTION"
    return f"'{pair['inner_name']}' not inside '{pair['outer_name']}'", "ERROR"


def cli_validate(argv):
    """``[report.json]``: validates the open file's scene, prints one line per layer and pair, and
    writes the report as JSON where a path is given. Returns 0 when every layer is valid and
    nested, 2 when there are findings, 1 when validation could not run."""
    scene = bpy.context.scene
    try:
        report = validate_scene(scene, bpy.context.evaluated_depsgraph_get())
    except (_strata.Error, ValueError) as error:
        print(f"strata validate: failed: {error}")
        return 1
    for layer in report["layers"]:
        print(f"strata validate: layer '{layer['name']}': {summary(layer)[0]}")
    for pair in report["pairs"]:
        print(f"strata validate: {pair_summary(pair)[0]}")
    if argv:
        with open(argv[0], "w", encoding="utf-8") as handle:
            json.dump(report, handle, indent=2)
    print(f"strata validate: {'valid' if report['ok'] else 'findings'} ({report['seconds']:.1f} s)")
    return 0 if report["ok"] else 2


class STRATA_OT_validate_layers(jobs.NativeJobOperator, bpy.types.Operator):
    """Check every layer (closed, manifold, outward, self-intersections) and every pair of
    neighbouring layers (intersecting, nested) with CGAL; never changes the layers"""

    bl_idname = "strata.validate_layers"
    bl_label = "Validate Layers"
    bl_options = {"REGISTER", "UNDO"}  # stores its report on the scene

    threads: IntProperty(
        name="Threads",
        description="CPU threads of the validation (0: Blender's count, from -t or the scene's render settings)",
        default=0,
        min=0,
        max=1024,
        options={"SKIP_SAVE"},
    )

    job_title = "Validation"
    job_cancelled_message = "Validation cancelled"
    job_errors = (_strata.Error,)
    job_thread_name = "strata-validate"

    @classmethod
    def poll(cls, context):
        return bool(bridge.layer_objects(context.scene)) or poll_failed(cls, NO_LAYERS)

    def run_now(self, context):
        # scripts and --background: synchronous (the native part still releases the GIL)
        self._report_result(validate_scene(context.scene, context.evaluated_depsgraph_get(), threads=self.threads))
        return {"FINISHED"}

    def job_call(self, context):
        self._names, self._groups, meshes = gather(context.scene, context.evaluated_depsgraph_get())
        self._started = time.perf_counter()
        return _strata.validate_layers, {"layers": meshes, "threads": int(self.threads or context.scene.render.threads)}

    def job_done(self, context, result):
        report = _report(self._names, self._groups, result, context.scene, time.perf_counter() - self._started)
        store(context.scene, report)
        self._report_result(report)
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()
        return {"FINISHED"}

    def _report_result(self, report):
        bad = sum(1 for layer in report["layers"] if not layer["ok"])
        bad_pairs = sum(1 for pair in report["pairs"] if pair["nesting"] != "INSIDE")
        if report["ok"]:
            self.report({"INFO"}, f"{len(report['layers'])} layers valid and nested ({report['seconds']:.1f} s)")
        else:
            self.report({"WARNING"}, f"{bad} layer(s) and {bad_pairs} pair(s) with findings; see the Validation panel")


class STRATA_PT_validation(StrataSubPanel, bpy.types.Panel):
    bl_label = "Validation"

    def draw(self, context):
        layout = self.layout
        layout.operator(STRATA_OT_validate_layers.bl_idname, icon="CHECKMARK")
        report = last_report(context.scene)
        if report is None:
            layout.label(text="Not validated yet", icon="INFO")
            return
        column = layout.column(align=True)
        for layer in report["layers"]:
            text, icon = summary(layer)
            column.label(text=layer["name"], icon=icon)
            details = column.column(align=True)
            details.enabled = False  # secondary: greyed, one short line each to read at the sidebar's width
            details.label(text=f"    {text}")
            details.label(text=f"    {layer['triangle_count']:,} tris, {layer['border_edges']} open edges")
            details.label(text=f"    {layer['self_intersections']} self-intersections")
        for pair in report["pairs"]:
            text, icon = pair_summary(pair)
            column.label(text=text, icon=icon)
        layout.label(text=f"Epoch {report['epoch']:g}, {report['seconds']:.1f} s",
                     icon="CHECKMARK" if report["ok"] else "INFO")


classes = (STRATA_OT_validate_layers, STRATA_PT_validation)


register, unregister = class_registration(classes)
