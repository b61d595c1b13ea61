# SPDX-License-Identifier: GPL-3.0-or-later
"""When Strata's compiled core (_strata.abi3.so) cannot load in this Blender: why, and a panel
in the Strata tab that says so and what to do, instead of a traceback and no add-on at all.

It imports nothing of the add-on but registration.py, and uses no syntax newer than Python 3.7,
so it works in every Blender that reaches it (the official 3.4-4.0 builds run Python 3.10).
"""

import os
import platform
import sys

import bpy

from .registration import StrataPanel, class_registration

SUPPORTED_PLATFORM = ("linux", "x86_64")
MINIMUM_PYTHON = (3, 11)
_PROBLEM = ["", ""]  # (what is wrong, what to do) of the last failed load, shown by the panel


def diagnose(error, system=None, machine=None, python=None):
    """(what is wrong, what to do) for the core's ImportError or OSError ``error``, from this
    machine's platform and Python (overridable, for the tests). Plain sentences for the panel."""
    system = sys.platform if system is None else system
    machine = (platform.machine() if machine is None else machine).lower()
    python = tuple(sys.version_info[:2]) if python is None else tuple(python)
    if not system.startswith(SUPPORTED_PLATFORM[0]) or machine not in ("x86_64", "amd64"):
        return (f"Strata's compiled core is built for x86-64 Linux only; this Blender runs on {system} {machine}.",
                "Use Strata in Blender 4.2 or newer on an x86-64 Linux machine.")
    if python < MINIMUM_PYTHON:
        return (f"This Blender runs Python {python[0]}.{python[1]}; Strata's core needs Python 3.11 or newer.",
                "Use Blender 4.2 or newer (the official 3.4 to 4.0 builds ship Python 3.10).")
    message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    if not os.path.exists(core_path()):
        return ("Strata's compiled core (_strata.abi3.so) is missing from the add-on's folder.",
                "Install Strata from its release zip, not from the source tree.")
    if "cannot open shared object file" in message:
        library = message.split(":")[0].strip()
        return (f"A library that Strata's core needs is missing: {library}.",
                "Reinstall Strata from its release zip (Preferences > Get Extensions > Install from Disk); "
                "the zip carries every library the core needs.")
    if "GLIBC_" in message or "GLIBCXX_" in message or "CXXABI_" in message:
        return (f"This system's C or C++ runtime is too old for Strata's core ({message}).",
                "Use a Linux with glibc 2.28 or newer, the floor Blender itself has.")
    return (f"Strata's compiled core could not load: {message}",
            "Reinstall Strata from its release zip; if this stays, report the message above.")


def core_path():
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "_strata.abi3.so")


def note_failure(error):
    """Records why the core did not load and says it once on the console, in one line."""
    _PROBLEM[:] = diagnose(error)
    print(f"Strata: {_PROBLEM[0]} {_PROBLEM[1]}", file=sys.stderr)


def problem():
    return tuple(_PROBLEM)


def _wrapped(text, width=48):
    line = ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            yield line
            line = word
        else:
            line = f"{line} {word}" if line else word
    if line:
        yield line


class STRATA_PT_unavailable(StrataPanel, bpy.types.Panel):
    bl_label = "Strata"

    def draw(self, _context):
        what, todo = _PROBLEM
        column = self.layout.column(align=True)
        for index, line in enumerate(_wrapped(what)):
            column.label(text=line, icon="ERROR" if index == 0 else "BLANK1")
        column.separator()
        for index, line in enumerate(_wrapped(todo)):
            column.label(text=line, icon="INFO" if index == 0 else "BLANK1")


classes = (STRATA_PT_unavailable,)
register, unregister = class_registration(classes)
