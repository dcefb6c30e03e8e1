"""Exercises in a notebook, and the student release of an instructor's notebook.

The instructor's notebook holds each solution between two marker lines::

    def hand_opening(j3, j6):
        \"\"\"Finger opening in inches from the elbow and hand registers.\"\"\"
        ### BEGIN SOLUTION
        return (j6 - j3) / arm.GRIP_STEPS_PER_INCH
        ### END SOLUTION

and after it a check cell, ``with check.exercise("1.3", points=3) as ex: ...``.
The release replaces what is between the markers (markers included) with a
stub, clears every output and records the exercises in the notebook's metadata:

* inside a function: ``raise NotImplementedError("Exercise 1.3: write hand_opening")``,
  so the check cell reports "not done yet" and the notebook still runs;
* at the top level of a cell: each assigned name becomes ``name = ...`` with a
  comment (``...`` also reads "not done yet" in a check);
* in a Markdown cell: "*Your answer here.*".

Lines that only carry an nbval marker (``# NBVAL_IGNORE_OUTPUT``) are removed:
they are for CI, not for students. Hidden checks, the lines between ``###
BEGIN HIDDEN CHECKS`` and ``### END HIDDEN CHECKS`` in a check cell, are taken
out; the cell calls ``ex.hidden()`` so that what is left need not add up to the
exercise's points. The grader runs them from the key (``make_key``), which
holds every check cell as the instructor wrote it.

The release also marks its cells for nbgrader (``nbgrader_metadata``): each
answer cell a solution cell, each check cell a locked grade cell worth its
exercises' points, and a check cell's source is shown collapsed
(``metadata.jupyter.source_hidden``). ``nbgrader_source`` is the instructor's
notebook as nbgrader's ``source/`` folder wants it.

A notebook may have one numbers cell, ``numbers = check.numbers(...)``
(``tmlib.course.variants``): the numbers its exercises work with. Its Markdown
quotes a number as ``<span title="numbers.NAME">200</span>``: the instructor's
notebook says the default, and a per-student release (``release(...,
roster=..., secret=...)``) rewrites the numbers cell with that student's
values, literally, and the quoted numbers with them. The key keeps the
numbers cell as written (its recipe), so that the grader draws each
student's numbers itself.

>>> import nbformat
>>> nb = nbformat.v4.new_notebook(cells=[
...     nbformat.v4.new_code_cell("def double(x):\\n    ### BEGIN SOLUTION\\n"
...                               "    return 2 * x\\n    ### END SOLUTION"),
...     nbformat.v4.new_code_cell('with check.exercise("0.1", points=2) as ex:\\n    pass'),
... ])
>>> print(release_notebook(nb).cells[0].source)
def double(x):
    raise NotImplementedError("Exercise 0.1: write double")
>>> exercises(nb)
[{'id': '0.1', 'points': 2.0, 'title': None, 'cell': 1}]
"""

from __future__ import annotations

import ast
import copy
import re
from pathlib import Path

__all__ = [
    "BEGIN",
    "END",
    "HIDDEN_BEGIN",
    "HIDDEN_END",
    "METADATA_KEY",
    "KEY_FORMAT",
    "exercises",
    "exercise_calls",
    "release_notebook",
    "release",
    "numbers_cell",
    "numbers_of",
    "run_numbers",
    "fill_numbers",
    "make_key",
    "write_keys",
    "load_key",
    "NBGRADER_SCHEMA",
    "nbgrader_metadata",
    "nbgrader_source",
    "write_nbgrader_sources",
]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
HIDDEN_BEGIN = "### BEGIN HIDDEN CHECKS"
HIDDEN_END = "### END HIDDEN CHECKS"
#: The ``format`` field of a grading key.
KEY_FORMAT = "tmlib-course-key/1"
#: Key of the notebook metadata the release writes: ``{"exercises": [...]}``.
METADATA_KEY = "tmlib_course"

_NBVAL_LINE = re.compile(r"^\s*#\s*NBVAL_\w+\s*$")
_EXERCISE_RE = re.compile(r"""exercise\(\s*["']([^"']+)["']\s*,\s*points\s*=\s*([0-9.]+)""")


def _python_source(source: str) -> str:
    """Cell source with IPython's ``%magic`` and ``!shell`` lines commented out."""
    return "\n".join(
        "#" + line if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()
    )


def exercise_calls(source: str) -> list[dict]:
    """The ``check.exercise(id, points=..., title=...)`` calls in one cell's source."""
    try:
        tree = ast.parse(_python_source(source))
    except SyntaxError:  # a student's broken cell: the call may still be readable
        return [
            {"id": m[1], "points": float(m[2]), "title": None}
            for m in _EXERCISE_RE.finditer(source)
        ]
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
        if name != "exercise" or not node.args or not isinstance(node.args[0], ast.Constant):
            continue
        kw = {k.arg: k.value.value for k in node.keywords if isinstance(k.value, ast.Constant)}
        points = node.args[1].value if len(node.args) > 1 else kw.get("points")
        if isinstance(node.args[0].value, str) and isinstance(points, int | float):
            title = kw["title"] if isinstance(kw.get("title"), str) else None
            at = (node.lineno, node.col_offset)
            found.append((at, {"id": node.args[0].value, "points": float(points), "title": title}))
    return [call for _, call in sorted(found, key=lambda f: f[0])]


def exercises(nb) -> list[dict]:
    """The exercises a notebook's check cells grade, in order: id, points, title, cell index.

    An exercise checked in two cells is listed once, at its first cell.
    """
    seen: dict[str, dict] = {}
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        for call in exercise_calls(cell.source):
            seen.setdefault(call["id"], {**call, "cell": index})
    return list(seen.values())


def _next_exercise(nb, index: int, after_line: int) -> str | None:
    """Id of the first exercise checked after line ``after_line`` of cell ``index``."""
    first = "\n".join(nb.cells[index].source.splitlines()[after_line:])
    for source in [first] + [c.source for c in nb.cells[index + 1 :] if c.cell_type == "code"]:
        calls = exercise_calls(source)
        if calls:
            return calls[0]["id"]
    return None


def _enclosing_def(lines: list[str], begin: int, indent: str) -> str | None:
    for line in reversed(lines[:begin]):
        m = re.match(r"^(\s*)(?:async\s+)?def\s+(\w+)\s*\(", line)
        if m and len(m[1]) < len(indent):
            return m[2]
    return None


def _assigned_names(solution: list[str]) -> list[str]:
    try:
        tree = ast.parse("\n".join(line.strip() for line in solution))
    except SyntaxError:
        return []
    names = []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if isinstance(node, ast.AnnAssign):
            targets = [node.target]
        for t in targets:
            if isinstance(t, ast.Name) and t.id not in names:
                names.append(t.id)
    return names


def _stub(kind, lines, begin, end, exercise_id):
    """The lines that replace ``lines[begin:end + 1]`` (the markers included)."""
    label = f"Exercise {exercise_id}" if exercise_id else "Exercise"
    if kind == "markdown":
        return ["*Your answer here.*"]
    indent = re.match(r"^\s*", lines[begin])[0]
    function = _enclosing_def(lines, begin, indent)
    if function:
        return [f'{indent}raise NotImplementedError("{label}: write {function}")']
    names = _assigned_names(lines[begin + 1 : end])
    if names:
        return [f"{indent}{name} = ...  # {label}: your answer here" for name in names]
    return [f"{indent}...  # {label}: your code here"]


def _release_source(nb, index: int) -> str:
    cell = nb.cells[index]
    lines = cell.source.splitlines()
    out, begin, hidden = [], None, None
    for n, line in enumerate(lines):
        text = line.strip()
        if text == HIDDEN_BEGIN and begin is None:
            if hidden is not None:
                raise ValueError(f"cell {index}: {HIDDEN_BEGIN!r} on line {n + 1} inside another")
            hidden = n
        elif text == HIDDEN_END and begin is None:
            if hidden is None:
                raise ValueError(f"cell {index}: {HIDDEN_END!r} on line {n + 1} has no begin")
            hidden = None
        elif hidden is not None:
            continue
        elif text == BEGIN:
            if begin is not None:
                raise ValueError(
                    f"cell {index}: {BEGIN!r} on line {n + 1} inside the solution "
                    f"begun on line {begin + 1}"
                )
            begin = n
        elif text == END:
            if begin is None:
                raise ValueError(f"cell {index}: {END!r} on line {n + 1} has no {BEGIN!r}")
            out += _stub(cell.cell_type, lines, begin, n, _next_exercise(nb, index, n))
            begin = None
        elif begin is None and not (cell.cell_type == "code" and _NBVAL_LINE.match(line)):
            out.append(line)
    if begin is not None:
        raise ValueError(f"cell {index}: {BEGIN!r} on line {begin + 1} has no {END!r}")
    if hidden is not None:
        raise ValueError(f"cell {index}: {HIDDEN_BEGIN!r} on line {hidden + 1} has no end")
    if HIDDEN_BEGIN in cell.source and ".hidden()" not in cell.source:
        raise ValueError(
            f"cell {index} has hidden checks but never calls ex.hidden(): the release's "
            f"check would not add up to its points"
        )
    return "\n".join(out)


def release_notebook(nb, numbers=None):
    """The student version of an instructor's notebook (a new notebook; ``nb`` is untouched).

    ``numbers``: a student's ``Numbers`` (see ``numbers_of``), written into the
    numbers cell and the Markdown; None keeps the numbers cell as it is and
    fills the Markdown with its defaults. Raises ``ValueError`` naming the cell
    and line of an unbalanced marker.
    """
    student = copy.deepcopy(nb)
    for index, cell in enumerate(student.cells):
        cell.source = _release_source(nb, index)
        cell.metadata.pop("execution", None)
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    _mark_cells(student, nb)
    found = numbers_cell(nb)
    if found is not None:
        index, name = found
        if numbers is None:
            values = numbers_of(nb)
        else:
            values = numbers
            student.cells[index].source = _literal_numbers(nb.cells[index].source, name, numbers)
        for cell in student.cells:
            if cell.cell_type == "markdown":
                cell.source = fill_numbers(cell.source, values, name)
    student.metadata.pop("widgets", None)
    student.metadata[METADATA_KEY] = {
        "exercises": [{k: e[k] for k in ("id", "points", "title")} for e in exercises(nb)]
    }
    return student


# --- per-student numbers ---------------------------------------------------------------


def _numbers_assign(source: str):
    """The ``NAME = check.numbers(...)`` statement of a cell's source, or None."""
    try:
        tree = ast.parse(_python_source(source))
    except SyntaxError:
        return None
    for node in tree.body:
        if (
            isinstance(node, ast.Assign)
            and len(node.targets) == 1
            and isinstance(node.targets[0], ast.Name)
            and isinstance(node.value, ast.Call)
            and isinstance(node.value.func, ast.Attribute)
            and node.value.func.attr == "numbers"
            and isinstance(node.value.func.value, ast.Name)
            and node.value.func.value.id == "check"
        ):
            return node
    return None


def numbers_cell(nb) -> tuple[int, str] | None:
    """(index, the variable's name) of the notebook's numbers cell, or None if it has none.

    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1"),
    ...     nbformat.v4.new_code_cell("numbers = check.numbers(n=(1000, draw.integers(6, 9)))")])
    >>> numbers_cell(nb)
    (1, 'numbers')
    """
    found = [
        (index, node.targets[0].id)
        for index, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        for node in [_numbers_assign(cell.source)]
        if node is not None
    ]
    if len(found) > 1:
        cells = ", ".join(str(index + 1) for index, _ in found)
        raise ValueError(f"cells {cells} each call check.numbers: a notebook has one numbers cell")
    return found[0] if found else None


def numbers_of(nb, student_seed: int | None = None, context: str | None = None):
    """The ``Numbers`` of the notebook's numbers cell: drawn with ``student_seed``, or the defaults.

    The cell runs after the notebook's imports (or ``context``), in a namespace
    of its own. None when the notebook has no numbers cell.
    """
    found = numbers_cell(nb)
    if found is None:
        return None
    index, name = found
    if context is None:
        context = _imports(c.source for c in nb.cells if c.cell_type == "code")
    return run_numbers(nb.cells[index].source, name, context, student_seed)


def run_numbers(source: str, name: str, context: str, student_seed: int | None):
    """Run a numbers cell's ``source`` after ``context`` (imports); its variable ``name``."""
    from . import variants

    ns: dict = {"__name__": "__tmlib_numbers__"}
    exec(compile(context, "<imports>", "exec"), ns)
    with variants.drawing(student_seed):
        exec(compile(_python_source(source), "<numbers cell>", "exec"), ns)
    found = ns.get(name)
    if not isinstance(found, variants.Numbers):
        raise ValueError(f"the numbers cell's {name!r} is not check.numbers(...): {found!r}")
    return found


# A number the Markdown quotes: <span title="numbers.NAME">200</span>. The instructor's
# notebook reads right as it is (the default, its name on hover); a release rewrites the value.
_QUOTED = re.compile(r'<span title="(\w+)\.(\w+)">([^<]*)</span>')


def fill_numbers(text: str, numbers, name: str = "numbers") -> str:
    """``text`` with the number inside every ``<span title="numbers.NAME">…</span>``
    replaced by that number.

    >>> from tmlib.course.variants import Numbers
    >>> fill_numbers('turn by <span title="numbers.move">200</span> half-steps',
    ...              Numbers({"move": 273}))
    'turn by <span title="numbers.move">273</span> half-steps'
    """

    def value(m):
        if m[1] != name:
            return m[0]
        values = dict(numbers.items())
        if m[2] not in values:
            raise ValueError(
                f"{m[1]}.{m[2]} names no number of the numbers cell ({', '.join(values)})"
            )
        v = values[m[2]]
        return f'<span title="{m[1]}.{m[2]}">{f"{v:g}" if isinstance(v, float) else v}</span>'

    return _QUOTED.sub(value, text)


def _literal_numbers(source: str, name: str, numbers) -> str:
    """The numbers cell for one student: its imports, and ``check.numbers(...)`` of
    their values, literally (the recipe, and any helper of it, stay in the key).

    >>> from tmlib.course.variants import Numbers
    >>> print(_literal_numbers("from tmlib.course.variants import draw\\n"
    ...                        "def ok(n):\\n    return True\\n"
    ...                        "n = check.numbers(a=(1, draw.integers(1, 9)), where=ok)",
    ...                        "n", Numbers({"a": 7})))
    from tmlib.course.variants import draw
    <BLANKLINE>
    # Your own numbers: the exercises below work with them. Changing them changes the
    # questions, not the grader's: it works out your numbers for itself.
    n = check.numbers(
        a=7,
    )
    """
    tree = ast.parse(_python_source(source))
    imports = [
        ast.get_source_segment(source, node)
        for node in tree.body
        if isinstance(node, ast.Import | ast.ImportFrom)
    ]
    head = [
        "# Your own numbers: the exercises below work with them. Changing them changes the",
        "# questions, not the grader's: it works out your numbers for itself.",
    ]
    call = [f"{name} = check.numbers("] + [f"    {k}={v!r}," for k, v in numbers.items()] + [")"]
    return "\n".join(imports + ([""] if imports else []) + head + call)


#: The version of nbgrader's cell metadata the release writes.
NBGRADER_SCHEMA = 3
NBGRADER_HIDDEN_BEGIN = "### BEGIN HIDDEN TESTS"  # nbgrader's own name for hidden checks
NBGRADER_HIDDEN_END = "### END HIDDEN TESTS"


def _grade_id(prefix: str, ids: list[str], taken: set[str]) -> str:
    """A grade id nbgrader accepts (letters, digits, ``_``), unique in ``taken``."""
    base = prefix + "".join("_" + re.sub(r"[^A-Za-z0-9]", "_", i) for i in ids)
    name, n = base, 1
    while name in taken:
        n += 1
        name = f"{base}_{n}"
    taken.add(name)
    return name


def nbgrader_metadata(nb) -> dict[int, dict]:
    """nbgrader's metadata for the cells of instructor's notebook ``nb``, by cell index.

    An answer cell (one with a solution) is a solution cell (a Markdown one is
    also a manually graded cell worth 0); a check cell is a locked grade cell,
    worth the points of the exercises it is the first to check. Other cells get none.

    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[
    ...     nbformat.v4.new_code_cell("def f():\\n    ### BEGIN SOLUTION\\n"
    ...                               "    return 2\\n    ### END SOLUTION"),
    ...     nbformat.v4.new_code_cell('with check.exercise("0.1", points=2) as ex:\\n    pass')])
    >>> meta = nbgrader_metadata(nb)
    >>> meta[0]["grade_id"], meta[0]["solution"], meta[1]["grade_id"], meta[1]["points"]
    ('answer_0_1', True, 'check_0_1', 2.0)
    """
    first = {e["id"]: e for e in exercises(nb)}
    out: dict[int, dict] = {}
    taken: set[str] = set()
    for index, cell in enumerate(nb.cells):
        calls = exercise_calls(cell.source) if cell.cell_type == "code" else []
        base = {"schema_version": NBGRADER_SCHEMA, "task": False}
        if calls:
            ids = [c["id"] for c in calls]
            points = sum(first[i]["points"] for i in ids if first[i]["cell"] == index)
            out[index] = {
                **base,
                "grade": True,
                "solution": False,
                "locked": True,
                "points": float(points),
                "grade_id": _grade_id("check", ids, taken),
            }
        elif any(line.strip() == BEGIN for line in cell.source.splitlines()):
            lines = cell.source.splitlines()
            after = next(i for i, line in enumerate(lines) if line.strip() == BEGIN)
            following = _next_exercise(nb, index, after)
            meta = {
                **base,
                "grade": cell.cell_type == "markdown",  # nbgrader grades written answers by hand
                "solution": True,
                "locked": False,
                "grade_id": _grade_id("answer", [following or str(index)], taken),
            }
            if meta["grade"]:
                meta["points"] = 0.0
            out[index] = meta
    return out


def _mark_cells(nb, source) -> None:
    """Put ``source``'s nbgrader metadata (same cells, by index) on ``nb``'s cells, and
    collapse the check cells' source."""
    for index, meta in nbgrader_metadata(source).items():
        cell = nb.cells[index]
        cell.metadata["nbgrader"] = dict(meta)
        if meta["grade"] and not meta["solution"]:
            cell.metadata.setdefault("jupyter", {})["source_hidden"] = True


def nbgrader_source(nb):
    """The instructor's notebook ``nb`` for nbgrader's ``source/`` folder (a new notebook).

    The cells carry nbgrader's metadata; the hidden checks are marked with
    nbgrader's ``### BEGIN HIDDEN TESTS`` so that its release strips them; the
    numbers its Markdown quotes are the defaults; and each check cell
    ends with the value of its exercises' scores, which is what nbgrader's
    ``autograde`` reads (a grade cell without a value would score full marks
    whenever it does not raise).

    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[
    ...     nbformat.v4.new_code_cell('with check.exercise("0.1", points=2) as ex:\\n    pass')])
    >>> print(nbgrader_source(nb).cells[0].source.splitlines()[-1])
    round(sum(r["score"] for r in check.recorded()[-1:]), 6)
    """
    out = copy.deepcopy(nb)
    _mark_cells(out, nb)
    found = numbers_cell(nb)
    if found is not None:  # nbgrader's release hands out the defaults: its text says them
        values = numbers_of(nb)
        for cell in out.cells:
            if cell.cell_type == "markdown":
                cell.source = fill_numbers(cell.source, values, found[1])
    for cell in out.cells:
        meta = cell.metadata.get("nbgrader", {})
        if not (meta.get("grade") and not meta.get("solution")):
            continue
        lines = [
            {HIDDEN_BEGIN: NBGRADER_HIDDEN_BEGIN, HIDDEN_END: NBGRADER_HIDDEN_END}.get(
                line.strip(), None
            )
            for line in cell.source.splitlines()
        ]
        source = [
            line if new is None else line[: len(line) - len(line.lstrip())] + new
            for line, new in zip(cell.source.splitlines(), lines, strict=True)
        ]
        count = len(exercise_calls(cell.source))
        source += [
            "# nbgrader scores this cell by its value: the points its checks gave",
            f'round(sum(r["score"] for r in check.recorded()[-{count}:]), 6)',
        ]
        cell.source = "\n".join(source)
    return out


def write_nbgrader_sources(src, out_dir) -> list[Path]:
    """Write ``nbgrader_source`` of every notebook of ``src`` (a directory, or one notebook)
    into ``out_dir`` (an assignment folder of nbgrader's ``source/``); returns the paths."""
    import nbformat

    src, out_dir = Path(src), Path(out_dir)
    sources = _sources(src)
    if any((out_dir / s.name).resolve() == s.resolve() for s in sources):
        raise ValueError(f"choose another output directory than {out_dir}: it holds {src}")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for path in sources:
        try:
            nb = nbgrader_source(nbformat.read(path, as_version=4))
        except ValueError as e:
            raise ValueError(f"{path.name}: {e}") from None
        nbformat.write(nb, out_dir / path.name)
        written.append(out_dir / path.name)
    return written


def _sources(src: Path) -> list[Path]:
    if src.is_dir():
        sources = sorted(src.glob("*.ipynb"))
        if not sources:
            raise ValueError(f"no notebooks (*.ipynb) in {src}")
        return sources
    if src.suffix == ".ipynb" and src.is_file():
        return [src]
    raise ValueError(f"{src} is neither a directory of notebooks nor a notebook")


def release(src, out_dir, roster=None, secret=None) -> list[Path]:
    """Release every notebook of directory ``src`` (or the one notebook ``src``) into ``out_dir``.

    With ``roster`` (a CSV with an ``id`` column) and the course ``secret``:
    ``out_dir/ID/NAME.ipynb`` for every student, each with that student's
    numbers. Returns the paths written. Refuses to write over the source
    notebooks; a bad roster or secret writes nothing.
    """
    import nbformat

    src, out_dir = Path(src), Path(out_dir)
    sources = _sources(src)
    if any((out_dir / s.name).resolve() == s.resolve() for s in sources):
        raise ValueError(
            f"the release would overwrite the instructor's notebooks in {src}: "
            f"choose another output directory than {out_dir}"
        )
    students = _roster_students(roster, secret) if roster is not None else None
    books = {path: nbformat.read(path, as_version=4) for path in sources}
    todo = []  # (target, notebook): all made before anything is written
    for path, nb in books.items():
        try:
            if students is None:
                todo.append((out_dir / path.name, release_notebook(nb)))
                continue
            found = numbers_cell(nb)
            context = _imports(c.source for c in nb.cells if c.cell_type == "code")
            for student in students:
                numbers = None
                if found is not None:
                    from . import variants

                    seed = variants.seed(secret, student, path.name)
                    numbers = numbers_of(nb, seed, context)
                todo.append((out_dir / student / path.name, release_notebook(nb, numbers)))
        except ValueError as e:
            raise ValueError(f"{path.name}: {e}") from None
    written = []
    for target, student_nb in todo:
        nbformat.validate(student_nb)
        target.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(student_nb, target)
        written.append(target)
    return written


def _roster_students(roster, secret) -> list[str]:
    """The roster's ids, each fit to name a folder, with a usable secret; else ValueError."""
    from . import classroom, variants

    if secret is None:
        raise ValueError(
            f"a release with a roster needs the course secret: --secret-file PATH or "
            f"{variants.SECRET_ENV}"
        )
    variants.seed(secret, "probe", "probe.ipynb")  # refuses a secret too short
    try:
        students = classroom.read_roster(roster)
    except OSError as e:
        raise ValueError(f"cannot read the roster {str(roster)!r}: {e}") from None
    if not students:
        raise ValueError(f"the roster {str(roster)!r} lists no students")
    bad = [s for s in students if classroom.folder_name(s) != s or s.startswith(".")]
    if bad:
        raise ValueError(
            f"the roster {str(roster)!r} has ids that cannot name a folder: {bad[:5]} "
            f"(letters, digits and - _ . @ only, not starting with a dot)"
        )
    return students


# --- the grading key -------------------------------------------------------------------


def _digest(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _imports(sources) -> str:
    """The top-level import statements of ``sources``: what a check may use unasked."""
    lines = []
    for source in sources:
        try:
            tree = ast.parse(_python_source(source))
        except SyntaxError:
            continue
        for node in tree.body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                text = ast.unparse(node)
                if text not in lines:
                    lines.append(text)
    return "\n".join(lines)


def make_key(nb, name: str = "notebook") -> dict:
    """The grading key of an instructor's notebook: its checks, none of its solutions.

    ``exercises``: id, points and title of each; ``checks``: each check cell's
    id, the id of the cell before it, and its source with the hidden checks;
    ``context``: the notebook's imports, which the checks run after in the
    grader; ``released``: a SHA-256 of every released cell, by cell id; and
    ``numbers``, for a notebook with a numbers cell: its id, variable and source.

    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[
    ...     nbformat.v4.new_code_cell("import numpy as np\\ndef f():\\n    ### BEGIN SOLUTION\\n"
    ...                               "    return 2\\n    ### END SOLUTION"),
    ...     nbformat.v4.new_code_cell('with check.exercise("0.1", points=2) as ex:\\n'
    ...                               '    ex.equal(ex.ask("f"), 2, points=2)')])
    >>> key = make_key(nb, "demo.ipynb")
    >>> key["exercises"], key["context"], "return 2" in str(key)
    ([{'id': '0.1', 'points': 2.0, 'title': None}], 'import numpy as np', False)
    """
    student = release_notebook(nb)
    found = exercises(nb)
    check_cells = sorted({e["cell"] for e in found})
    checks = []
    for index in check_cells:
        cell = nb.cells[index]
        if BEGIN in cell.source:
            raise ValueError(f"cell {index}: a check cell holds a solution ({BEGIN!r})")
        before = next(
            (nb.cells[i].get("id") for i in range(index - 1, -1, -1) if i not in check_cells),
            None,
        )
        checks.append(
            {
                "cell_id": cell.get("id"),
                "after": before,
                "exercises": [c["id"] for c in exercise_calls(cell.source)],
                "source": cell.source,
            }
        )
    key = {
        "format": KEY_FORMAT,
        "notebook": name,
        "exercises": [{k: e[k] for k in ("id", "points", "title")} for e in found],
        "checks": checks,
        "context": _imports(c.source for c in student.cells if c.cell_type == "code"),
        "released": {c.get("id"): _digest(c.source) for c in student.cells},
    }
    numbers = numbers_cell(nb)
    if numbers is not None:  # the recipe: the grader draws each student's numbers itself
        index, variable = numbers
        key["numbers"] = {
            "cell_id": nb.cells[index].get("id"),
            "name": variable,
            "source": nb.cells[index].source,
        }
    return key


def write_keys(src, out_dir) -> list[Path]:
    """Write ``NAME.key.json`` for every notebook of ``src`` (a directory, or one notebook)."""
    import json

    import nbformat

    src, out_dir = Path(src), Path(out_dir)
    sources = _sources(src)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for path in sources:
        try:
            key = make_key(nbformat.read(path, as_version=4), path.name)
        except ValueError as e:
            raise ValueError(f"{path.name}: {e}") from None
        target = out_dir / (path.stem + ".key.json")
        target.write_text(json.dumps(key, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        written.append(target)
    return written


def load_key(path) -> dict:
    """A grading key from a key file, or made from the instructor's notebook itself.

    Raises ``ValueError`` for a file that is neither.
    """
    import json

    import nbformat

    path = Path(path)
    if path.suffix == ".ipynb":
        return make_key(nbformat.read(path, as_version=4), path.name)
    try:
        key = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ValueError(f"cannot read the key {path}: {e}") from None
    if not isinstance(key, dict) or key.get("format") != KEY_FORMAT:
        raise ValueError(f"{path} is not a grading key (no format {KEY_FORMAT!r})")
    ids = [e.get("id") for e in key.get("exercises", [])]
    if len(ids) != len(set(ids)):
        raise ValueError(f"{path}: an exercise id appears twice: {ids}")
    return key
