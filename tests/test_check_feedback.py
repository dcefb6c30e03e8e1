"""Check cells as a student meets them, in a real Jupyter kernel.

The kernel is started as JupyterLab starts it, with ``JPY_SESSION_NAME`` naming
the notebook (so ``__session__`` is its path); the tests write that notebook as
JupyterLab saves it (each code cell's source and execution count) and run the
cells in the kernel. Covered: a function whose cell was edited but not run
again ("re-run the cell that defines ..."), a name whose cell never ran, the
kernel of another session or of the grader (nothing claimed, nothing crashes),
and the verdict's colours with its words for a screen reader. Last, every check
cell of the course's notebooks has its code collapsed.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import nbformat
import pytest
from jupyter_client import KernelManager

ROOT = Path(__file__).resolve().parents[1]

IMPORT = "from tmlib.course import check"
OLD = "def joint_angle(motor, steps):\n    return stepz / 1125\n"  # a typo: NameError
NEW = "def joint_angle(motor, steps):\n    return steps / 1125\n"
CHECK = (
    'with check.exercise("1.1", points=2) as ex:\n'
    '    ex.near(ex.ask("joint_angle", "base", 1125), 1.0, msg="base at 1125")\n'
    '    ex.equal(ex.value("follow"), 371, msg="the hand motor\'s move")\n'
)
FOLLOW = "follow = 371\n"


class Kernel:
    """A python3 kernel of this venv; ``run(code)`` gives what the cell showed."""

    def __init__(self, cwd: Path, session: Path | None):
        env = {k: v for k, v in os.environ.items() if k != "JPY_SESSION_NAME"}
        env.pop("TMLIB_COURSE_SCORES", None)
        if session is not None:
            env["JPY_SESSION_NAME"] = str(session)  # what the Jupyter server sets
        self.km = KernelManager(kernel_name="python3")
        self.km.kernel_spec.argv[0] = sys.executable
        self.km.start_kernel(cwd=str(cwd), env=env)
        self.kc = self.km.blocking_client()
        self.kc.start_channels()
        self.kc.wait_for_ready(timeout=120)
        self.count = 0

    def run(self, code: str) -> dict:
        """Run ``code`` as a cell: {"count", "text" (stdout and plain forms), "html", "error"}."""
        shown = {"text": "", "html": "", "error": None}

        def hook(msg):
            kind, content = msg["msg_type"], msg["content"]
            if kind == "stream":
                shown["text"] += content["text"]
            elif kind in ("display_data", "execute_result"):
                shown["text"] += content["data"].get("text/plain", "") + "\n"
                shown["html"] += content["data"].get("text/html", "")
            elif kind == "error":
                shown["error"] = f"{content['ename']}: {content['evalue']}"

        reply = self.kc.execute_interactive(code, output_hook=hook, timeout=120)
        self.count = reply["content"]["execution_count"]
        return {"count": self.count, **shown}

    def close(self):
        self.kc.stop_channels()
        self.km.shutdown_kernel(now=True)


@pytest.fixture
def notebook(tmp_path):
    return tmp_path / "01_forward_kinematics.ipynb"


@pytest.fixture
def kernel(tmp_path, notebook):
    k = Kernel(tmp_path, notebook)
    yield k
    k.close()


def save(path: Path, cells: list[tuple[str, int | None]]) -> None:
    """Write ``path`` as JupyterLab saves it: code cells with their sources and counts."""
    nb = nbformat.v4.new_notebook()
    for source, count in cells:
        cell = nbformat.v4.new_code_cell(source)
        cell.execution_count = count
        nb.cells.append(cell)
    nb.cells.insert(0, nbformat.v4.new_markdown_cell("# Notebook 1"))
    nbformat.write(nb, path)


def test_an_edited_function_that_did_not_run_again_says_to_re_run_its_cell(kernel, notebook):
    assert kernel.run(IMPORT)["error"] is None
    defined = kernel.run(OLD)["count"]
    kernel.run(FOLLOW)
    # Before the notebook is saved, the old function's error is all there is to say.
    before = kernel.run(CHECK)
    assert "your code raised NameError: name 'stepz' is not defined" in before["text"], before
    assert "re-run" not in before["text"]

    # The student fixes the cell and saves the notebook, but runs only the check.
    save(notebook, [(IMPORT, 1), (NEW, defined), (FOLLOW, defined + 1), (CHECK, before["count"])])
    stale = kernel.run(CHECK)
    assert stale["error"] is None
    lines = stale["text"].splitlines()
    assert lines[0] == "Exercise 1.1: 0/2", stale
    assert lines[1] == (
        f"  ✗ 0/2  re-run the cell that defines `joint_angle`: it was edited after it ran as "
        f"In [{defined}], so this check would test the old `joint_angle`"
    )
    assert "stepz" not in stale["text"]

    # Run, the cell's function is the one the check tests, and it passes.
    rerun = kernel.run(NEW)["count"]
    save(notebook, [(IMPORT, 1), (NEW, rerun), (FOLLOW, defined + 1), (CHECK, stale["count"])])
    good = kernel.run(CHECK)
    assert good["text"].splitlines()[0] == "Exercise 1.1: 2/2", good


def test_an_edited_variable_cell_says_to_re_run_it(kernel, notebook):
    kernel.run(IMPORT)
    defined = kernel.run(NEW)["count"]
    follow = kernel.run("follow = 0\n")["count"]
    save(notebook, [(IMPORT, 1), (NEW, defined), (FOLLOW, follow)])
    out = kernel.run(CHECK)["text"]
    assert "  ✓ 1/1  base at 1125 is right" in out, out
    assert (
        f"re-run the cell that defines `follow`: it was edited after it ran as In [{follow}]"
        in (out)
    )


def test_a_name_whose_cell_never_ran_names_that_cell(kernel, notebook):
    kernel.run(IMPORT)
    kernel.run(FOLLOW)
    save(notebook, [(IMPORT, 1), (NEW, None), (FOLLOW, 2)])
    out = kernel.run(CHECK)["text"]
    assert out.splitlines()[1] == (
        "  ✗ 0/2  `joint_angle` is not defined: run the cell that defines it "
        "(the cell that starts 'def joint_angle(motor, steps):', which has not run)"
    ), out


def test_a_notebook_saved_by_an_earlier_kernel_claims_nothing(kernel, notebook):
    # The counts in a file saved before this kernel started are another kernel's.
    save(notebook, [(IMPORT, 1), (NEW, 2), (FOLLOW, 3)])
    kernel.km.restart_kernel(now=True)
    kernel.kc.wait_for_ready(timeout=120)
    kernel.run(IMPORT)
    assert kernel.run(OLD)["count"] == 2
    kernel.run(FOLLOW)
    out = kernel.run(CHECK)["text"]
    assert "your code raised NameError: name 'stepz' is not defined" in out, out
    assert "re-run" not in out


@pytest.mark.parametrize("saved", ["not a notebook {", None])
def test_without_a_readable_notebook_the_check_gives_its_usual_feedback(tmp_path, saved):
    # The grader's kernel has no notebook path; a student's may point at a broken file.
    path = tmp_path / "broken.ipynb"
    k = Kernel(tmp_path, path if saved else None)
    try:
        k.run(IMPORT)
        k.run(OLD)
        k.run(FOLLOW)
        if saved:
            path.write_text(saved)
        out = k.run(CHECK)
        assert out["error"] is None
        assert out["text"].splitlines()[:2] == [
            "Exercise 1.1: 0/2",
            "  ✗ 0/2  your code raised NameError: name 'stepz' is not defined "
            "(in joint_angle, line 2)",
        ], out
    finally:
        k.close()


def luminance(hex_colour: str) -> float:
    """Relative luminance (WCAG 2) of '#rrggbb'."""
    channels = [int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)]
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in channels]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def contrast(a: str, b: str) -> float:
    la, lb = sorted((luminance(a), luminance(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def test_the_verdict_is_in_colour_with_words_for_a_screen_reader(kernel):
    kernel.run(IMPORT)
    kernel.run(NEW)
    kernel.run("follow = 300\n")
    out = kernel.run(CHECK)
    text = (
        "Exercise 1.1: 1/2\n"
        "  ✓ 1/1  base at 1125 is right\n"
        "  ✗ 0/1  the hand motor's move is 300, not the right value\n"
    )
    assert out["text"] == text  # the plain form: the same verdict as printed
    page = out["html"]
    assert page.startswith('<pre class="tm-verdict">') and page.endswith("</pre>")
    marks = re.findall(
        r'<span style="color: var\((--jp-[a-z]+-color0), (#[0-9a-f]{6})\); font-weight: bold" '
        r'title="(\w+)"><span aria-hidden="true">(.)</span><span style="[^"]*">(\w+)</span></span>',
        page,
    )
    assert [(m[0], m[2], m[3], m[4]) for m in marks] == [
        ("--jp-success-color0", "passed", "✓", "passed"),
        ("--jp-error-color0", "failed", "✗", "failed"),
    ], page
    for _, colour, *_ in marks:  # where the theme gives no colour, ours reads on white
        assert contrast(colour, "#ffffff") >= 4.5, colour
    assert "the hand motor&#x27;s move is 300, not the right value" in page


NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name[:2] for p in NOTEBOOKS])
def test_every_check_cell_has_its_code_collapsed(path):
    # JupyterLab shows a cell with metadata.jupyter.source_hidden as a placeholder: the
    # student sees the verdict, not the grading code and its named mistakes' answers.
    from tmlib.course.notebook import exercise_calls

    nb = nbformat.read(path, as_version=4)
    checks = [
        i for i, c in enumerate(nb.cells) if c.cell_type == "code" and exercise_calls(c.source)
    ]
    assert checks, f"{path.name} has no check cells"
    shown = [i for i in checks if not nb.cells[i].metadata.get("jupyter", {}).get("source_hidden")]
    assert shown == [], f"{path.name}: check cells {shown} show their code"
