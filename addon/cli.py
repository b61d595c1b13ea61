# SPDX-License-Identifier: GPL-3.0-or-later
"""``blender --command strata ...``: render, export or validate a .blend from the command line,
in the form render farms (Flamenco, Deadline) call it.

Blender 4.2 and later run commands that add-ons register (``bpy.utils.register_cli_command``):

    blender [-t N] --command strata render artifact.blend --output view_####.png [--camera NAME]
    blender [-t N] --command strata export artifact.blend [--directory print_####]
    blender [-t N] --command strata validate artifact.blend [--report validation_####.json]

Options of every action: ``--scene NAME``, ``--frame A[..B]``, ``--epoch E[..F]`` (with
``--epoch-step S``), ``--threads N`` (default: Blender's ``-t``, else the scene's render threads)
and ``--progress json`` (one JSON object per line on stderr). A range makes one output per frame
or epoch; a run of ``#`` in the output name becomes its number, zero-padded to the run's length,
as in Blender's ``-o`` (without ``#``, several outputs get the number appended).

The file is opened once; for every frame/epoch the command sets it and calls the operator a user
would click, so it does exactly what the UI does.
Exit status: 0 done (validate: every layer valid and nested), 1 failed (an operator cancelled,
a file that cannot be read, an epoch outside the artifact's, a folder that cannot be written:
one line says why), 2 validation findings, 64 (``EX_USAGE``) bad arguments. Everything that can
be checked is checked before the first output is written, and every file is written under a
temporary name and renamed, so a failure never leaves a partial file. Older Blenders have no
commands: the README's ``--python-expr`` forms call the same operators.
"""

import argparse
import json
import math
import os
import re
import sys
import tempfile
import time

import bpy

COMMAND = "strata"
EXIT_FAILED = 1
EXIT_FINDINGS = 2
EXIT_USAGE = 64  # sysexits.h's EX_USAGE (Python's os has the name on Unix only)

_handle = None

# what a .blend file starts with: plain, gzip (Blender < 3.0 "compress"), or zstd (3.0+)
_BLEND_MAGICS = (b"BLENDER", b"\x1f\x8b", b"\x28\xb5\x2f\xfd")


class UsageError(Exception):
    """A bad command line: exit status 64."""


class CommandError(Exception):
    """The command cannot do what was asked (a missing file, scene, camera, ...): exit status 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # one line (argparse would print the whole usage block first)
        raise UsageError(message)


def _parser():
    common = _Parser(add_help=False)
    common.add_argument("file", help="the .blend file")
    common.add_argument("--scene", default="", help="the scene to use (default: the file's active scene)")
    common.add_argument("--frame", default="", metavar="A[..B]",
                        help="frame, or range of frames with one output each (default: the file's current frame)")
    common.add_argument("--epoch", default="", metavar="E[..F]",
                        help="epoch (the Aging slider's value), or range of epochs with one output each")
    common.add_argument("--epoch-step", type=float, default=1.0, metavar="S",
                        help="step between the epochs of a range (default 1)")
    common.add_argument("--threads", type=int, default=0, metavar="N",
                        help="CPU threads of the native work (default: Blender's -t, else the scene's render threads)")
    common.add_argument("--progress", choices=("text", "json"), default="text",
                        help="json: one JSON object per line on stderr (start, one per output, end, error)")
    parser = _Parser(prog=f"blender --command {COMMAND}",
                     description="Strata: render, export or validate a .blend file's layers.")
    actions = parser.add_subparsers(dest="action", required=True, metavar="{render,export,validate}")
    render = actions.add_parser("render", parents=[common],
                                help="render the layer view from the scene camera to PNG or EXR files")
    render.add_argument("--output", required=True, help="the image to write (.png or .exr; '#' becomes the number)")
    render.add_argument("--camera", default="", help="camera object to render from (default: the scene camera)")
    render.add_argument("--width", type=int, default=0, help="pixels (default: the scene's resolution)")
    render.add_argument("--height", type=int, default=0, help="pixels (default: the scene's resolution)")
    export = actions.add_parser("export", parents=[common], help="the one-click transparent print export")
    export.add_argument("--directory", default="",
                        help="folder to write into ('#' becomes the number; default: the scene's Export Folder)")
    validate = actions.add_parser("validate", parents=[common],
                                  help="check the layers with CGAL (closed, manifold, nested)")
    validate.add_argument("--report", default="", help="also write the findings to this JSON file ('#': the number)")
    return parser


# --- the pieces of a command line that need no Blender data

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)"


def parse_range(text, option, *, whole, step=1.0):
    """The values of ``A`` or ``A..B`` (inclusive, ``step`` apart), for ``option``'s messages.
    ``whole``: only whole numbers (frames)."""
    match = re.fullmatch(rf"\s*({_NUMBER})\s*(?:\.\.\s*({_NUMBER})\s*)?", text)
    if match is None:
        raise UsageError(f"{option} '{text}': expected a number or a range such as 1..10")
    first, last = (float(match.group(1)), float(match.group(2) if match.group(2) is not None else match.group(1)))
    if whole and not (first.is_integer() and last.is_integer()):
        raise UsageError(f"{option} '{text}': frames are whole numbers")
    if last < first:
        raise UsageError(f"{option} '{text}': the range ends before it starts")
    if not (step > 0.0 and math.isfinite(step)):
        raise UsageError(f"--epoch-step {step:g}: must be a number above 0")
    count = int(math.floor((last - first) / step + 1e-9)) + 1
    if count > 100000:
        raise UsageError(f"{option} '{text}': {count} outputs is too many (at most 100000 in one command)")
    values = [first + i * step for i in range(count)]
    # decimal steps (0.1) should not leave 0.30000000000000004 in file names
    values = [round(v, 9) for v in values]
    return [int(v) for v in values] if whole else values


def number_text(value, width):
    """``value`` zero-padded to ``width`` characters, as Blender pads ``#`` (a fraction is kept)."""
    if float(value).is_integer():
        return f"{int(value):0{width}d}"
    decimals = len(f"{value:.6f}".rstrip("0").split(".")[1])
    return f"{value:0{width + 1 + decimals}.{decimals}f}"


def numbered(path, value, several):
    """``path`` with its last run of ``#`` replaced by ``value`` (zero-padded to the run's length);
    without ``#``, the number (4 digits) is appended before the extension when there are
    ``several`` outputs, as Blender's ``-o`` does for animations."""
    runs = list(re.finditer(r"#+", os.path.basename(path)))
    if runs:
        run = runs[-1]
        start = len(path) - len(os.path.basename(path))
        return path[: start + run.start()] + number_text(value, len(run.group())) + path[start + run.end():]
    if not several:
        return path
    stem, extension = os.path.splitext(path.rstrip("/\\"))
    return stem + number_text(value, 4) + extension


def _absolute(path):
    return os.path.abspath(os.path.expanduser(path)) if path else ""


def check_writable_folder(folder, what):
    """Raise CommandError unless ``folder`` exists as a writable folder or can be made."""
    probe = os.path.abspath(folder)
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        raise CommandError(f"cannot write {what} '{folder}': '{probe}' is a file, not a folder")
    try:  # a real file, not os.access: that says yes to root, and on read-only mounts
        handle, probe_file = tempfile.mkstemp(prefix=".strata-probe-", dir=probe)
    except OSError as error:
        raise CommandError(f"cannot write {what} '{folder}': the folder '{probe}' is not writable "
                           f"({error.strerror})") from None
    os.close(handle)
    os.remove(probe_file)


def check_blend_file(path):
    if not os.path.isfile(path):
        raise CommandError(f"no such .blend file: {path}")
    try:
        with open(path, "rb") as handle:
            head = handle.read(7)
    except OSError as error:
        raise CommandError(f"cannot read '{path}': {error.strerror}") from None
    if not head.startswith(_BLEND_MAGICS):
        raise CommandError(f"'{path}' is not a .blend file (it does not start as one)")


# --- progress

class Reporter:
    """The command's messages: plain lines, or with ``json`` one JSON object per line on stderr."""

    def __init__(self, mode, action):
        self.json = mode == "json"
        self.action = action
        self.started = time.monotonic()

    def event(self, kind, text=None, **fields):
        if self.json:
            record = {"event": kind, "command": self.action, **fields}
            print(json.dumps(record), file=sys.stderr, flush=True)
        elif text:
            print(f"strata {self.action}: {text}", file=sys.stderr if kind == "error" else sys.stdout, flush=True)

    def error(self, message, status):
        self.event("error", message, message=message, status=status)
        return status


# --- the scene (needs the opened file)


def _use_scene(name):
    scene = bpy.data.scenes.get(name)
    if scene is None:
        names = ", ".join(f"'{s.name}'" for s in bpy.data.scenes)
        raise CommandError(f"no scene '{name}' in the file (it has {names})")
    window = bpy.context.window or next(iter(bpy.context.window_manager.windows), None)
    if window is None:
        raise CommandError("this Blender has no window to switch scenes in")
    window.scene = scene
    return scene


def _use_camera(scene, name):
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != "CAMERA":
        cameras = ", ".join(f"'{o.name}'" for o in scene.objects if o.type == "CAMERA") or "none"
        raise CommandError(f"no camera object '{name}' (the scene's cameras: {cameras})")
    if scene.objects.get(obj.name) is None:
        raise CommandError(f"the camera '{name}' is not in the scene '{scene.name}'")
    scene.camera = obj


def epoch_range(scene):
    """(first, last) epoch time over the scene's layers, or None when no layer has epochs."""
    from . import aging, bridge

    times = [t for obj in bridge.layer_objects(scene) for t in (aging.epochs_of(obj) or ((), ()))[0]]
    return (min(times), max(times)) if times else None


def _check_epochs(scene, epochs):
    from . import aging

    if not epochs:
        return
    span = epoch_range(scene)
    if span is None:
        raise CommandError("--epoch: the scene's layers have no epochs (aging states)")
    outside = [e for e in epochs if not span[0] - 1e-9 <= e <= span[1] + 1e-9]
    if outside:
        raise CommandError(f"--epoch {outside[0]:g} is outside the artifact's epochs ({span[0]:g} to {span[1]:g})")
    if aging.animated_epoch(scene, scene.frame_current) is not None:
        raise CommandError("--epoch: the scene's epoch is keyframed, so each frame has its own: use --frame")


def _show(scene, frame, epoch):
    from . import aging

    if frame is not None:
        scene.frame_set(frame)
    if epoch is not None:
        scene.strata.epoch = epoch
        aging.apply_epoch(scene)
    bpy.context.view_layer.update()


# --- the actions: (outputs, run one) for a parsed command line


def _outputs(args, items, scene):
    """One output path per item (frame, epoch); '' where the action writes no file."""
    several = len(items) > 1
    if args.action == "render":
        base = _absolute(args.output)
    elif args.action == "export":
        from . import export

        try:
            base = export.export_directory(scene, _absolute(args.directory))
        except export.ExportError as error:
            raise CommandError(str(error)) from None
    else:
        base = _absolute(args.report)
    if not base:
        return [""] * len(items)
    outputs = [numbered(base, epoch if args.epoch else frame if frame is not None else scene.frame_current,
                        several) for frame, epoch in items]
    if len(set(outputs)) < len(outputs):
        raise UsageError("several outputs would have the same name: put '#' in the output name")
    return outputs


def _check_outputs(action, outputs):
    outputs = [path for path in outputs if path]
    if action == "render":
        bad = [p for p in outputs if os.path.splitext(p)[1].lower() not in (".png", ".exr")]
        if bad:
            raise UsageError(f"--output '{bad[0]}': the file name must end in .png or .exr")
    for path in outputs:
        if action != "export" and os.path.isdir(path):
            raise CommandError(f"cannot write '{path}': it is a folder")
    folders = outputs if action == "export" else [os.path.dirname(p) for p in outputs]
    for folder in dict.fromkeys(folders):  # each folder once, in order
        check_writable_folder(folder, "the export folder" if action == "export" else "into the folder")


def _operator_result(result, what):
    if "FINISHED" not in result:
        raise CommandError(f"{what} did not finish ({', '.join(sorted(result)) or 'no result'})")


def _render(args, output, threads, _progress):
    result = bpy.ops.strata.render_layer_view(filepath=output, width=args.width, height=args.height,
                                              use_camera=True, threads=threads)
    _operator_result(result, "Render Layer View")
    return 0


def _export(args, output, threads, _progress):
    result = bpy.ops.strata.export_print(directory=output, quick=True, threads=threads)
    _operator_result(result, "Export Transparent Print")
    return 0


def _validate(args, output, threads, progress):
    from . import validation

    result = bpy.ops.strata.validate_layers(threads=threads)
    _operator_result(result, "Validate Layers")
    report = validation.last_report(bpy.context.scene)
    for layer in report["layers"]:
        progress.event("layer", f"layer '{layer['name']}': {validation.summary(layer)[0]}", name=layer["name"],
                       ok=bool(layer["ok"]))
    for pair in report["pairs"]:
        progress.event("pair", validation.pair_summary(pair)[0], outer=pair["outer_name"], inner=pair["inner_name"],
                       nesting=pair["nesting"])
    if output:
        write_json_whole(output, report)
    return 0 if report["ok"] else EXIT_FINDINGS


def write_json_whole(path, data):
    """Write ``data`` as JSON under a temporary name in the same folder, then rename it into place,
    so a failure never leaves a partial file at ``path``."""
    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    temporary = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.partial")
    try:
        with open(temporary, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=2)
        os.replace(temporary, path)
    except OSError:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise


_ACTIONS = {"render": _render, "export": _export, "validate": _validate}


def run(argv):
    """The command: ``argv`` are the arguments after the command's name. Returns the exit status."""
    # before parsing, so that a bad command line is reported in the form asked for too
    asked = argv[argv.index("--progress") + 1:][:1] if "--progress" in argv else []
    mode = "json" if "--progress=json" in argv or asked == ["json"] else "text"
    progress = Reporter(mode, argv[0] if argv and argv[0] in _ACTIONS else COMMAND)
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # --help has printed the help
        return 0 if stop.code in (0, None) else EXIT_USAGE
    except UsageError as error:
        return progress.error(f"{error} (see: blender --command {COMMAND} --help)", EXIT_USAGE)
    progress = Reporter(args.progress, args.action)
    try:
        return _run(args, progress)
    except UsageError as error:
        return progress.error(str(error), EXIT_USAGE)
    except CommandError as error:
        return progress.error(str(error), EXIT_FAILED)
    except RuntimeError as error:  # an operator's own message, or the file's ("Error: ...")
        message = " ".join(str(error).split())
        return progress.error(message[len("Error: "):] if message.startswith("Error: ") else message, EXIT_FAILED)
    except OSError as error:
        return progress.error(f"{error.filename or ''}: {error.strerror}".strip(": "), EXIT_FAILED)


def _run(args, progress):
    if args.threads < 0:
        raise UsageError(f"--threads {args.threads}: must be 1 or more (0: Blender's own count)")
    frames = parse_range(args.frame, "--frame", whole=True) if args.frame else [None]
    epochs = parse_range(args.epoch, "--epoch", whole=False, step=args.epoch_step) if args.epoch else [None]
    if len(frames) > 1 and len(epochs) > 1:
        raise UsageError("give a range of frames or of epochs, not both")
    items = [(f, e) for f in frames for e in epochs]
    blend = _absolute(args.file)
    check_blend_file(blend)
    bpy.ops.wm.open_mainfile(filepath=blend)
    scene = _use_scene(args.scene) if args.scene else bpy.context.scene
    from . import bridge

    if not bridge.layer_objects(scene):  # else each operator fails (validate: only "poll() failed")
        raise CommandError(f"the scene '{scene.name}' has no layers (make them with Make Layers and save)")
    if getattr(args, "camera", ""):
        _use_camera(scene, args.camera)
    _check_epochs(scene, [e for _, e in items if e is not None])
    outputs = _outputs(args, items, scene)
    _check_outputs(args.action, outputs)
    threads = args.threads or scene.render.threads  # render.threads is -t's number when given
    progress.event("start", f"{len(items)} output(s) from {blend}, {threads} thread(s)", file=blend,
                   scene=scene.name, outputs=len(items), threads=threads)
    status = 0
    for index, ((frame, epoch), output) in enumerate(zip(items, outputs)):
        started = time.monotonic()
        _show(scene, frame, epoch)
        status = max(status, _ACTIONS[args.action](args, output, threads, progress))
        where = []
        if frame is not None:
            where.append(f"frame {frame}")
        if epoch is not None:
            where.append(f"epoch {epoch:g}")
        progress.event("output", f"{' '.join(where) + ': ' if where else ''}{output or 'done'}", index=index,
                       outputs=len(items), frame=scene.frame_current, epoch=float(scene.strata.epoch),
                       path=output, seconds=round(time.monotonic() - started, 3),
                       fraction=round((index + 1) / len(items), 6))
    progress.event("end", "findings (see above)" if status == EXIT_FINDINGS else None, status=status,
                   seconds=round(time.monotonic() - progress.started, 3))
    return status


def register():
    global _handle
    if hasattr(bpy.utils, "register_cli_command"):  # Blender 4.2 and later
        _handle = bpy.utils.register_cli_command(COMMAND, run)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
