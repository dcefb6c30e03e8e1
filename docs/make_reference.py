"""Write docs/reference.md from tmlib's docstrings: ``python docs/make_reference.py``.

One section per module, in the order of the architecture (the math first, the
hardware, then drawing, views, widgets and the course), each public name with
its signature and the first paragraph of its docstring. tests/test_docs.py
fails when the file is out of date, so the reference cannot drift from the code.
"""

import importlib
import inspect
import re
import sys
from pathlib import Path

MODULES = [
    "tmlib",
    "tmlib.arm",
    "tmlib.joints",
    "tmlib.kinematics",
    "tmlib.dh",
    "tmlib.arm_data",
    "tmlib.dynamics",
    "tmlib.velocity",
    "tmlib.numerical_ik",
    "tmlib.anfis",
    "tmlib.protocol",
    "tmlib.paths",
    "tmlib.client",
    "tmlib.instruments",
    "tmlib.sim",
    "tmlib.sim.instruments",
    "tmlib.sim.firmware",
    "tmlib.sim.world",
    "tmlib.sim.simulator",
    "tmlib.sim.pty",
    "tmlib.speed.audio",
    "tmlib.speed.controllers",
    "tmlib.speed.fuzzy",
    "tmlib.speed.loop",
    "tmlib.speed.plots",
    "tmlib.drawing",
    "tmlib.drawing.job",
    "tmlib.drawing.registry",
    "tmlib.viz",
    "tmlib.viz.describe",
    "tmlib.viz.js",
    "tmlib.widgets",
    "tmlib.widgets.a11y",
    "tmlib.course",
    "tmlib.course.check",
    "tmlib.course.figures",
    "tmlib.course.notebook",
    "tmlib.course.grade",
    "tmlib.course.variants",
    "tmlib.drawing.cli",
    "tmlib.course.cli",
    "tmlib.kiosk",
    "tmlib.kiosk.cli",
    "tmlib.__main__",
    "tmlib.examples.block_stacking",
]

OUT = Path(__file__).with_name("reference.md")


def first_paragraph(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.split("\n\n")[0].replace("\n", " ").strip()


def public_names(module):
    names = getattr(module, "__all__", None)
    if names is None:
        names = [
            n
            for n, v in vars(module).items()
            if not n.startswith("_")
            and (
                (inspect.isfunction(v) or inspect.isclass(v))
                and getattr(v, "__module__", None) == module.__name__
                or n.isupper()
            )
        ]
    return [n for n in names if hasattr(module, n)]


def signature(obj) -> str:
    try:
        text = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return ""
    return re.sub(r"<function (\w+) at 0x[0-9a-f]+>", r"\1", text)  # no addresses


def describe(name, obj):
    if inspect.isclass(obj):
        lines = [f"- **class `{name}{signature(obj)}`**: {first_paragraph(obj)}"]
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not (
                inspect.isfunction(member) or isinstance(member, property)
            ):
                continue
            target = member.fget if isinstance(member, property) else member
            sig = "" if isinstance(member, property) else signature(member)
            text = first_paragraph(target)
            lines.append(f"  - `{attr}{sig}`" + (f": {text}" if text else ""))
        return lines
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or hasattr(obj, "__wrapped__"):
        return [f"- **`{name}{signature(obj)}`**: {first_paragraph(obj)}"]
    if inspect.ismodule(obj):
        return []
    value = repr(obj)
    return [
        f"- `{name}` = `{value}`" if len(value) <= 80 else f"- `{name}` (a {type(obj).__name__})"
    ]


def reference() -> str:
    out = [
        "# tmlib reference",
        "",
        "Generated from the docstrings by `python docs/make_reference.py`; each",
        "docstring's examples run as doctests in `make test`. Modules in the order of",
        "the architecture: the math, the arm on its serial line, drawing, the views,",
        "the widgets, the course tooling.",
        "",
    ]
    for name in MODULES:
        module = importlib.import_module(name)
        out += [f"## `{name}`", "", first_paragraph(module), ""]
        for public in public_names(module):
            out += describe(public, getattr(module, public))
        out.append("")
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    text = reference()
    if "--check" in sys.argv:
        sys.exit(0 if OUT.read_text() == text else "docs/reference.md is out of date")
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(text.splitlines())} lines)")
