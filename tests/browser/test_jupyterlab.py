"""tmlib.viz.NotebookWindow in a real JupyterLab, in Chromium: the widget's view
draws the arm, and a pose set from the kernel redraws it."""

from __future__ import annotations

import nbformat

NOTEBOOK = "arm_view.ipynb"
CELLS = [
    "from tmlib.viz import ArmView, NotebookWindow\n"
    "view = ArmView(NotebookWindow(height=420))\n"
    "view",
    "print(view.window)",
]


def write_notebook(folder):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source) for source in CELLS]
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, folder / NOTEBOOK)


def test_the_widget_draws_the_arm_and_follows_the_kernel(lab, page, shots, tools):
    write_notebook(lab.root)
    lab.open(page, NOTEBOOK)
    assert lab.run_all(page) == []
    output = page.locator(".jp-OutputArea-output").first
    canvas = tools.wait_for_webgl(page, output)
    box = canvas.bounding_box()
    assert box["height"] == 420 and box["width"] > 400, box
    home = shots(canvas, "home")
    drawn = tools.not_background(home).mean()
    assert 0.1 < drawn < 0.9, f"{drawn:.1%} of the canvas is not background"

    lab.execute(page, 'view.show_named("Cal Pt")')
    page.wait_for_timeout(500)
    cal_pt = shots(canvas, "cal-pt")
    moved = tools.changed(home, cal_pt).mean()
    assert moved > 0.005, f"posing the arm changed {moved:.2%} of the canvas"

    lab.execute(page, "view.add_ink([[4, -2], [4, 2], [7, 2], [7, -2], [4, -2]])")
    page.wait_for_timeout(500)
    inked = tools.changed(cal_pt, shots(canvas, "ink")).sum()
    assert inked > 100, f"the ink changed {inked} pixels"
    assert "objects" in lab.execute(page, "print(view.window)")

    # A second view of the same widget (a cell shown twice, a page reloaded) gets
    # the whole scene so far from the kernel: the same picture, not an empty room.
    again = tools.wait_for_webgl(page, lab.run_cell(page, "view.window"))
    page.wait_for_timeout(500)
    second = shots(again, "second-view")
    first = shots(canvas, "first-view")
    inside = (slice(1, -1), slice(1, -1))  # a canvas at a fraction of a pixel: its edges blend
    differ = tools.changed(first[inside], second[inside]).mean()
    assert differ < 0.0005, f"the two views differ in {differ:.2%} of their pixels"
    shots(page, "lab")
    assert page.console.errors == []


# What every 3D view's status line showed when it went into the page (before the
# viewer could replace it): its words, its state, whether it was on screen.
WATCH_STATUS = """() => {
  window.tmSeen = [];
  const look = (node) => {
    if (node.nodeType !== 1) return;
    const notes = node.matches('[data-tm="view-status"]')
      ? [node] : node.querySelectorAll('[data-tm="view-status"]');
    for (const n of notes) {
      const shown = n.offsetHeight > 0;
      window.tmSeen.push({ text: n.textContent, state: n.dataset.state, shown });
    }
  };
  new MutationObserver((records) => records.forEach((r) => r.addedNodes.forEach(look)))
    .observe(document.body, { childList: true, subtree: true });
}"""
STATUS = '[data-tm="view-status"]'
LOADING = "loading the 3D view\u2026"


def test_the_view_says_it_is_loading_until_the_viewer_shows(lab, page, shots, tools):
    write_notebook(lab.root)
    lab.open(page, NOTEBOOK)
    page.evaluate(WATCH_STATUS)
    output = lab.run_cell(page, CELLS[0])
    canvas = tools.wait_for_webgl(page, output)
    seen = page.evaluate("window.tmSeen")
    assert seen and seen[0]["text"] == LOADING and seen[0]["state"] == "loading", seen
    assert seen[0]["shown"], seen
    # The viewer took its place, at the height asked for, and the scene came after it.
    assert output.locator(STATUS).count() == 0
    assert output.locator('[data-tm="view"]').bounding_box()["height"] == 420
    drawn = tools.not_background(shots(canvas, "viewer")).mean()
    assert 0.1 < drawn < 0.9, f"{drawn:.1%} of the canvas is not background"
    assert page.console.errors == []


WITHOUT_VIEWER = [
    # The page has no model of that id: as if the viewer's script never came.
    "from tmlib.viz.notebook import NotebookWindow, ViewerBundle\n"
    "NotebookWindow(height=200, _viewer='no-such-model', _viewer_key='withheld')",
    # A script that throws instead of defining meshcat's viewer.
    "broken = ViewerBundle(source=b'throw new Error(\"a broken viewer\")')\n"
    "NotebookWindow(height=200, _viewer=broken.model_id, _viewer_key='broken')",
]


def test_a_view_whose_viewer_fails_says_so_in_the_cell(lab, page, shots):
    write_notebook(lab.root)
    lab.open(page, NOTEBOOK)
    failed = f'{STATUS}[data-state="failed"]'
    # Withheld: the view waits a few seconds for a model the page is still restoring,
    # saying it is loading, and then says what is missing.
    output = lab.run_cell(page, WITHOUT_VIEWER[0])
    status = output.locator(STATUS)
    status.wait_for(state="visible", timeout=30_000)
    assert status.inner_text() == LOADING
    shots(status, "loading")
    output.locator(failed).wait_for(state="visible", timeout=30_000)
    text = status.inner_text()
    assert text.startswith("The 3D view did not start: meshcat's viewer is not in this page")
    assert "no-such-model" in text and "Re-run the cell" in text
    shots(status, "withheld")

    broken = lab.run_cell(page, WITHOUT_VIEWER[1]).locator(failed)
    broken.wait_for(state="visible", timeout=30_000)
    text = broken.inner_text()
    assert text.startswith("The 3D view did not start: meshcat's viewer script failed:")
    assert "a broken viewer" in text and "Re-run the cell" in text
    assert broken.bounding_box()["height"] == 200
    shots(broken, "broken")
    assert page.locator("canvas:not([data-tm])").count() == 0
    assert [e for e in page.console.errors if "anywidget" in e] == [], page.console.errors


# A check cell as a student meets it: its code collapsed, its verdict in colour, and a
# fixed function whose cell was saved but not run again named, not graded.
CHECK_NOTEBOOK = "check.ipynb"
CHECK_CELLS = [
    "from tmlib.course import check",
    "def joint_angle(motor, steps):\n    return stepz / 1125",  # a typo: NameError
    'with check.exercise("1.1", points=1) as ex:\n'
    '    ex.near(ex.ask("joint_angle", "base", 1125), 1.0, msg="base at 1125")',
]
FIXED = "def joint_angle(motor, steps):\n    return steps / 1125"


def run_cell_at(page, index, timeout=60_000):
    """Run the notebook's cell ``index`` as it is now; return its outputs as the model has them."""
    return page.evaluate(
        """async (index) => {
          const app = window.jupyterapp, nb = app.shell.currentWidget.content;
          nb.activeCellIndex = index;
          await app.commands.execute("notebook:run-cell");
          const outputs = nb.widgets[index].model.outputs;
          return Array.from({ length: outputs.length }, (_, k) => outputs.get(k).toJSON());
        }""",
        index,
    )


def outputs_of(page, index):
    """The outputs of the notebook's cell ``index``, as the model has them."""
    return page.evaluate(
        """(index) => {
          const cell = window.jupyterapp.shell.currentWidget.content.widgets[index];
          const outputs = cell.model.outputs;
          return Array.from({ length: outputs.length }, (_, k) => outputs.get(k).toJSON());
        }""",
        index,
    )


def verdict_of(outputs):
    (shown,) = [o for o in outputs if "text/html" in o.get("data", {})]
    text = shown["data"]["text/plain"]
    return text if isinstance(text, str) else "".join(text)


def mark_colours(page, cell):
    """The rendered colour of each mark in cell ``cell``'s verdict, with its screen-reader word."""
    return page.evaluate(
        """(index) => {
          const cell = window.jupyterapp.shell.currentWidget.content.widgets[index];
          return Array.from(cell.node.querySelectorAll(".tm-verdict span[title]")).map((m) => [
            m.querySelector('[aria-hidden="true"]').textContent, getComputedStyle(m).color,
            m.textContent]);
        }""",
        cell,
    )


def test_a_check_cell_collapsed_coloured_and_asking_for_a_re_run(lab, page, shots):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source) for source in CHECK_CELLS]
    nb.cells[2].metadata["jupyter"] = {"source_hidden": True}
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, lab.root / CHECK_NOTEBOOK)
    lab.open(page, CHECK_NOTEBOOK)
    assert lab.run_all(page) == []
    cell = page.locator(".jp-Notebook .jp-Cell").nth(2)
    # The grading code is collapsed: its editor is not on the page, a placeholder is.
    assert page.evaluate(
        "() => window.jupyterapp.shell.currentWidget.content.widgets[2].inputHidden"
    )
    assert cell.locator(".jp-InputPlaceholder").is_visible()
    assert not cell.locator(".jp-InputArea-editor").is_visible()
    assert "ex.ask" not in cell.inner_text()  # the placeholder shows no more than "with check"
    text = verdict_of(outputs_of(page, 2))
    assert text.startswith("Exercise 1.1: 0/1\n  ✗ 0/1  your code raised NameError: name 'stepz'")
    # Red for the student's eye (the light theme's error colour), "failed" for a screen reader,
    # in a span of one pixel.
    assert mark_colours(page, 2) == [["✗", "rgb(183, 28, 28)", "✗failed"]]
    for word in cell.locator(".tm-verdict span[title] > span:not([aria-hidden])").all():
        box = word.bounding_box()
        assert box["width"] <= 1 and box["height"] <= 1, box
    shots(cell, "check-failed")

    # The student fixes the function and saves, but runs only the check.
    page.evaluate(
        """(source) => {
          const nb = window.jupyterapp.shell.currentWidget.content;
          nb.widgets[1].model.sharedModel.setSource(source);
        }""",
        FIXED,
    )
    page.evaluate("() => window.jupyterapp.commands.execute('docmanager:save')")
    page.wait_for_function(
        "() => !window.jupyterapp.shell.currentWidget.context.model.dirty", timeout=30_000
    )
    stale = verdict_of(run_cell_at(page, 2))
    assert stale.splitlines()[1].startswith(
        "  ✗ 0/1  re-run the cell that defines `joint_angle`: it was edited after it ran as In ["
    ), stale
    assert "stepz" not in stale
    shots(cell, "check-re-run")

    # Run, the fixed function passes: a green mark that says "passed".
    run_cell_at(page, 1)
    assert verdict_of(run_cell_at(page, 2)).splitlines()[0] == "Exercise 1.1: 1/1"
    assert mark_colours(page, 2) == [["✓", "rgb(27, 94, 32)", "✓passed"]]
    shots(cell, "check-passed")
    assert page.console.errors == []
