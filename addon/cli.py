# SPDX-License-Identifier: GPL-3.0-or-later
"""``blender --command strata ...``: render, export or validate a .blend from the command line.

Blender 4.2 and later run commands that add-ons register (``bpy.utils.register_cli_command``):

    blender --command strata render artifact.blend --output layer_view.png [--width 1024 --height 768]
    blender --command strata export artifact.blend [--directory print]
    blender --command strata validate artifact.blend [--report validation.json]

Each one opens the file and calls the operator a user would click, so it does exactly what the
UI does. Exit status: 0 done (validate: every layer valid and nested), 1 failed (the message
says why), 2 validation findings, 64 (``os.EX_USAGE``) bad arguments. Older Blenders have no
commands: the README's ``--python-expr`` forms call the same operators.
"""

import argparse
import os
import sys

import bpy

COMMAND = "strata"

_handle = None


def _parser():
    parser = argparse.ArgumentParser(prog=f"blender --command {COMMAND}",
                                     description="Strata: render, export or validate a .blend file's layers.")
    actions = parser.add_subparsers(dest="action", required=True, metavar="{render,export,validate}")
    render = actions.add_parser("render", help="render the layer view from the scene camera to a PNG or EXR")
    render.add_argument("file", help="the .blend file")
    render.add_argument("--output", required=True, help="the image to write (.png or .exr)")
    render.add_argument("--width", type=int, default=0, help="pixels (default: the scene's resolution)")
    render.add_argument("--height", type=int, default=0, help="pixels (default: the scene's resolution)")
    export = actions.add_parser("export", help="the one-click transparent print export")
    export.add_argument("file", help="the .blend file")
    export.add_argument("--directory", default="", help="folder to write into (default: the scene's Export Folder)")
    validate = actions.add_parser("validate", help="check the layers with CGAL (closed, manifold, nested)")
    validate.add_argument("file", help="the .blend file")
    validate.add_argument("--report", default="", help="also write the findings to this JSON file")
    return parser


def _absolute(path):
    return os.path.abspath(os.path.expanduser(path)) if path else ""


def run(argv):
    """The command: ``argv`` are the arguments after the command's name. Returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse has printed the usage (or the help)
        return 0 if stop.code in (0, None) else os.EX_USAGE
    blend = _absolute(args.file)
    if not os.path.isfile(blend):
        print(f"strata {args.action}: no such .blend file: {blend}", file=sys.stderr)
        return 1
    try:
        bpy.ops.wm.open_mainfile(filepath=blend)
        if args.action == "render":
            bpy.ops.strata.render_layer_view(filepath=_absolute(args.output), width=args.width, height=args.height,
                                             use_camera=True)
            print(f"strata render: wrote {_absolute(args.output)}")
        elif args.action == "export":
            bpy.ops.strata.export_print(directory=_absolute(args.directory))
            print("strata export: done")
        else:
            return _validate(args)
    except RuntimeError as error:  # the operator's own message (or the file's)
        print(f"strata {args.action}: {str(error).strip()}", file=sys.stderr)
        return 1
    return 0


def _validate(args):
    from . import validation

    return validation.cli_validate([_absolute(args.report)] if args.report else [])


def register():
    global _handle
    if hasattr(bpy.utils, "register_cli_command"):  # Blender 4.2 and later
        _handle = bpy.utils.register_cli_command(COMMAND, run)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
