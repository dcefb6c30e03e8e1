"""Per-student variants: each student's own numbers, drawn again by the grader.

The release with a roster gives every student a notebook whose numbers come
from the course secret and their id; the grader draws the same numbers from
the id it is told (the roster's, Gradescope's), never from the submission. So
a student's own finished notebook gets full marks, and the same notebook
handed in under another student's id, or with its numbers edited, does not.
"""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest

from tests.graded import by_id, cell_with
from tmlib import arm, joints, kinematics
from tmlib.course import autograder, classroom, cli, grade, notebook, variants

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
NB02 = ROOT / "notebooks" / "02_inverse_kinematics.ipynb"
SECRET = "a course secret for the tests, long enough"
UNSAFE = bool(grade.sandbox_problem())


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A roster of two, their per-student release of notebooks 01 and 02, and the keys."""
    tmp = tmp_path_factory.mktemp("variants")
    src = tmp / "src"
    src.mkdir()
    for path in (NB01, NB02):
        (src / path.name).write_bytes(path.read_bytes())
    roster = tmp / "roster.csv"
    roster.write_text("id,name\nada@uni.edu,Ada\ncarl42,Carl\n")
    written = notebook.release(src, tmp / "release", roster=roster, secret=SECRET)
    keys = {p.name: notebook.make_key(nbformat.read(p, as_version=4), p.name) for p in (NB01, NB02)}
    return {"tmp": tmp, "src": src, "roster": roster, "written": written, "keys": keys}


def _released(course, student, path=NB01):
    return nbformat.read(course["tmp"] / "release" / student / path.name, as_version=4)


def _numbers_in(nb):
    """The numbers a released notebook's numbers cell states (what the student's kernel runs)."""
    return notebook.numbers_of(nb)  # with no seed: what the cell states


def _solution_for(course, student, path=NB01):
    """The instructor's notebook with the student's own numbers cell: their finished notebook."""
    solution = nbformat.read(path, as_version=4)
    index, _ = notebook.numbers_cell(solution)
    solution.cells[index].source = _released(course, student, path).cells[index].source
    return solution


def _grade(nb, key, tmp_path, student, name=NB01.name):
    folder = tmp_path / (student or "nobody")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    nbformat.write(nb, path)
    return grade.grade_with_key(path, key, unsafe=UNSAFE, student=student, secret=SECRET)


# --- the release -------------------------------------------------------------------------


def test_each_student_has_a_folder_with_every_notebook(course):
    release = course["tmp"] / "release"
    assert sorted(str(p.relative_to(release)) for p in course["written"]) == [
        f"{s}/{p.name}" for s in ("ada@uni.edu", "carl42") for p in (NB01, NB02)
    ]


def test_two_students_get_different_numbers_and_the_same_on_release_again(course, tmp_path):
    for path in (NB01, NB02):
        ada, carl = (_numbers_in(_released(course, s, path)) for s in ("ada@uni.edu", "carl42"))
        assert ada != carl
    again = notebook.release(
        course["src"], tmp_path / "again", roster=course["roster"], secret=SECRET
    )
    for first, second in zip(course["written"], again, strict=True):
        assert first.read_bytes() == second.read_bytes()


def test_the_student_sees_their_numbers_in_the_text_and_their_numbers_cell(course):
    nb = _released(course, "carl42")
    numbers = _numbers_in(nb)
    index, _ = notebook.numbers_cell(nb)
    assert "draw.integers" not in nb.cells[index].source  # the recipe stays in the key
    quoted = f'<span title="numbers.elbow_move">{numbers.elbow_move}</span> half-steps'
    assert f"the elbow motor is about to turn by {quoted}" in "\n".join(
        c.source for c in nb.cells if c.cell_type == "markdown"
    ).lower().replace("\n", " ")
    drawn = notebook.numbers_of(
        nbformat.read(NB01, as_version=4), variants.seed(SECRET, "carl42", NB01.name)
    )
    assert numbers == drawn


def test_a_release_without_a_roster_is_the_plain_one_with_todays_numbers(tmp_path):
    (path,) = notebook.release(NB01, tmp_path / "plain")
    assert [p.name for p in (tmp_path / "plain").iterdir()] == [NB01.name]
    nb = nbformat.read(path, as_version=4)
    instructor = nbformat.read(NB01, as_version=4)
    index, _ = notebook.numbers_cell(nb)
    assert nb.cells[index].source == instructor.cells[index].source  # the defaults, as written
    assert _numbers_in(nb).elbow_move == 200
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert 'turn by <span title="numbers.elbow_move">200</span> half-steps' in text
    assert notebook.numbers_of(instructor).base_steps == 1000
    for_nbgrader = notebook.nbgrader_source(instructor)  # nbgrader's release: the defaults too
    text = "\n".join(c.source for c in for_nbgrader.cells if c.cell_type == "markdown")
    assert 'turn by <span title="numbers.elbow_move">200</span> half-steps' in text


@pytest.mark.parametrize("path", [NB01, NB02], ids=["01", "02"])
def test_the_instructors_notebook_quotes_its_default_numbers(path):
    """The notebook students open in the lab reads right as it is: a number its text quotes
    is the numbers cell's default (change one and the text must follow)."""
    nb = nbformat.read(path, as_version=4)
    defaults = notebook.numbers_of(nb)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            assert notebook.fill_numbers(cell.source, defaults) == cell.source


def test_a_quoted_number_the_numbers_cell_lacks_is_refused():
    with pytest.raises(ValueError, match=r"numbers\.elbow names no number .*\(elbow_move\)"):
        notebook.fill_numbers(
            'by <span title="numbers.elbow">200</span>', variants.Numbers({"elbow_move": 200})
        )


@pytest.mark.parametrize("path", [NB01, NB02], ids=["01", "02"])
def test_every_drawn_number_is_one_the_exercise_makes_sense_with(path):
    nb = nbformat.read(path, as_version=4)
    for k in range(25):
        n = notebook.numbers_of(nb, variants.seed(SECRET, f"student{k}", path.name))
        if path == NB01:
            for motor, steps in [
                ("base", n.base_steps),
                ("shoulder", n.shoulder_steps),
                ("elbow", n.elbow_steps),
            ]:
                i = arm.MOTORS.index(motor)
                registers = [0] * 6
                registers[i] = steps
                lo, hi, _ = arm.JOINT_LIMITS[motor]
                assert lo <= joints.steps_to_angles(registers)[i] <= hi
            cal = kinematics.named_pose_steps("Cal Pt")
            kinematics.check_steps(cal + [0, 0, n.elbow_move, 0, 0, n.elbow_move])
            assert 0 < (n.hand_j6 - n.hand_j3) / arm.GRIP_STEPS_PER_INCH <= 3
        else:
            kinematics.cart_cmd([n.point_x, n.point_y, 3.0, -90.0, 0.0, 0.0])
            assert (n.wrist_r**2 + n.wrist_z**2) ** 0.5 <= 2 * arm.L and n.wrist_z > 0


@pytest.mark.parametrize(
    "roster_text, secret, said",
    [
        ("id\nada\n", None, "no course secret: give --secret-file PATH"),
        ("id\nada\n", "too short", "at least 16 characters"),
        ("name\nAda\n", SECRET, "needs an 'id' column"),
        ("id\nada\nada\n", SECRET, "more than once"),
        ("id\n", SECRET, "lists no students"),
        ("id\nada/../x\n", SECRET, "cannot name a folder"),
        (None, SECRET, "cannot read the roster"),
    ],
    ids=["no secret", "short secret", "no id column", "twice", "empty", "a path", "no file"],
)
def test_a_bad_roster_or_secret_is_a_clear_error_and_writes_nothing(
    tmp_path, capsys, monkeypatch, roster_text, secret, said
):
    roster = tmp_path / "roster.csv"
    if roster_text is not None:
        roster.write_text(roster_text)
    monkeypatch.delenv(variants.SECRET_ENV, raising=False)
    args = ["release", str(NB01), str(tmp_path / "out"), "--roster", str(roster)]
    if secret is not None:
        (tmp_path / "secret").write_text(secret + "\n")
        args += ["--secret-file", str(tmp_path / "secret")]
    assert cli.main(args) == 1
    assert said in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_secret_may_come_from_the_environment(tmp_path, monkeypatch, capsys):
    roster = tmp_path / "roster.csv"
    roster.write_text("id\nada\n")
    monkeypatch.setenv(variants.SECRET_ENV, SECRET)
    assert cli.main(["release", str(NB01), str(tmp_path / "out"), "--roster", str(roster)]) == 0
    assert f"released {tmp_path / 'out' / 'ada' / NB01.name}" in capsys.readouterr().out


def test_grading_a_student_needs_the_secret(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv(variants.SECRET_ENV, raising=False)
    (path,) = notebook.release(NB01, tmp_path)
    args = ["grade", str(path), "--key", str(NB01), "--student", "ada", "--out", str(tmp_path)]
    assert cli.main(args + (["--unsafe"] if UNSAFE else [])) == 1
    assert "has per-student numbers: grading student 'ada' needs the course secret" in (
        capsys.readouterr().err
    )
    assert not (tmp_path / "results.json").exists()


# --- grading -------------------------------------------------------------------------------


def test_each_students_finished_notebook_gets_full_marks_and_not_under_another_id(
    course, tmp_path, capsys
):
    # the class graded in one command: Ada's own notebook, and Carl handing in a copy of it
    subs = tmp_path / "submissions"
    subs.mkdir()
    ada = _solution_for(course, "ada@uni.edu")
    nbformat.write(ada, subs / "ada@uni.edu.ipynb")
    nbformat.write(ada, subs / "carl42.ipynb")
    key = tmp_path / "01.key.json"
    key.write_text(json.dumps(course["keys"][NB01.name]))
    book = classroom.grade_all(
        subs,
        key,
        tmp_path / "grades",
        roster=course["roster"],
        jobs=2,
        unsafe=UNSAFE,
        secret=SECRET,
        progress=lambda *a: None,
    )
    rows = {r.split(",")[0]: r.split(",") for r in book.read_text().splitlines()[1:]}
    assert rows["ada@uni.edu"][1:3] == ["18", "18"], rows
    copied = json.loads((tmp_path / "grades" / "carl42" / "results.json").read_text())
    assert copied["score"] < 18, copied["output"]
    assert "Graded with the numbers of student carl42." in copied["output"]
    follow = [line for line in by_id(copied)["1.3"]["output"].splitlines() if "hand motor" in line]
    assert follow and follow[0].lstrip().startswith("✗"), by_id(copied)["1.3"]["output"]


def test_the_other_students_finished_notebook_gets_full_marks_too(course, tmp_path):
    res = _grade(_solution_for(course, "carl42"), course["keys"][NB01.name], tmp_path, "carl42")
    assert res["score"] == 18, res["output"] + json.dumps(res["tests"], indent=1)


def test_a_students_finished_notebook_02_gets_full_marks_with_their_numbers(course, tmp_path):
    nb = _solution_for(course, "ada@uni.edu", NB02)
    key = course["keys"][NB02.name]
    res = _grade(nb, key, tmp_path, "ada@uni.edu", NB02.name)
    total = sum(e["points"] for e in key["exercises"])
    assert res["score"] == total, res["output"] + json.dumps(res["tests"], indent=1)
    numbers = _numbers_in(_released(course, "ada@uni.edu", NB02))
    assert f"theta1 at ({numbers.point_x:g}, {numbers.point_y:g})" in by_id(res)["2.1"]["output"]


def test_editing_the_numbers_cell_answers_another_question_and_scores_zero_for_it(course, tmp_path):
    own = _numbers_in(_released(course, "carl42")).elbow_move
    other = 100 if own != 100 else 101
    results = {}
    for move in (own, other):
        nb = _released(course, "carl42")
        index, _ = notebook.numbers_cell(nb)
        nb.cells[index].source = nb.cells[index].source.replace(
            f"elbow_move={own},", f"elbow_move={move},"
        )
        # 1.3's second part answered honestly for the numbers the cell now states
        cell = cell_with(nb, "follow = ...")
        cell.source = cell.source.replace("follow = ...", "follow = numbers.elbow_move")
        results[move] = by_id(_grade(nb, course["keys"][NB01.name], tmp_path / str(move), "carl42"))
    assert results[own]["1.3"]["score"] == 1, results[own]["1.3"]["output"]
    assert results[other]["1.3"]["score"] == 0, results[other]["1.3"]["output"]


def test_gradescope_grades_with_the_numbers_of_the_user_it_names(course, tmp_path):
    zipped = autograder.build(
        NB01,
        tmp_path / "autograder.zip",
        wheel=_fake_wheel(tmp_path),
        secret=SECRET,
        student_field="email",
    )
    root = tmp_path / "autograder"
    import zipfile

    with zipfile.ZipFile(zipped) as z:
        z.extractall(root / "source")
        assert "secret.txt" in z.namelist()
        assert "BEGIN SOLUTION" not in z.read("key.json").decode()
    (root / "submission").mkdir()
    nbformat.write(_solution_for(course, "ada@uni.edu"), root / "submission" / NB01.name)
    user = {"id": 77, "email": "ada@uni.edu", "name": "Ada"}
    (root / "submission_metadata.json").write_text(json.dumps({"id": 5, "users": [user]}))
    res = json.loads(autograder.run(root).read_text())
    assert res["score"] == 18, res["output"]
    assert res["extra_data"]["student"]["email"] == "ada@uni.edu"
    # the same notebook under another user's email is another student's numbers
    user["email"] = "carl42"
    (root / "submission_metadata.json").write_text(json.dumps({"id": 6, "users": [user]}))
    assert json.loads(autograder.run(root).read_text())["score"] < 18


def _fake_wheel(tmp_path):
    """A file named like a tmlib wheel: run() grades in this process, so none is installed."""
    wheel = tmp_path / "tmlib-0.0.0-py3-none-any.whl"
    wheel.write_bytes(b"not installed by this test")
    return wheel


def test_the_key_keeps_the_recipe_and_a_student_without_the_secret_is_refused(tmp_path):
    key = notebook.make_key(nbformat.read(NB01, as_version=4), NB01.name)
    assert "draw.integers" in key["numbers"]["source"]
    with pytest.raises(ValueError, match="needs the course secret"):
        grade.grade_with_key(tmp_path / "x.ipynb", key, unsafe=True, student="ada", secret=None)
