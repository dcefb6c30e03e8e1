"""``tmlib course`` (also ``tmlib-course``): release student notebooks, grade one, execute one.

::

    tmlib course release notebooks/ release/          # student versions of every notebook
    tmlib course release notebooks/ release/ --roster roster.csv --secret-file secret.txt
                                                      # release/ID/...: each student's own numbers
    tmlib course key notebooks/ keys/                 # the grading keys: checks, no solutions
    tmlib course grade submission.ipynb --key keys/01_forward_kinematics.key.json --out results/
    tmlib course grade-all submissions/ --key keys/01_forward_kinematics.key.json \\
        --roster roster.csv --jobs 2 --out grades/     # the class: gradebook.csv, and feedback
    tmlib course autograder notebooks/01_forward_kinematics.ipynb --out autograder.zip
                                                      # Gradescope's bundle: the key, a wheel
    tmlib course nbgrader notebooks/01_forward_kinematics.ipynb course/source/ps1/
                                                      # for nbgrader: its cell metadata set
    tmlib course execute notebooks/01_forward_kinematics.ipynb   # save outputs for nbval

``grade --key`` runs the key's checks, never the submission's, in the grader's
own process, and the submission in a sandbox; where no sandbox can be had it
refuses (exit 1) unless ``--unsafe``. ``grade`` exits 0 whenever it wrote a
results file, whatever the submission did; every command exits 2 for a usage
error and 1 when it could not do its job. The course secret of per-student
numbers comes from ``--secret-file PATH`` or the environment variable
``TMLIB_COURSE_SECRET``; ``grade --student ID`` (and ``grade-all``, which takes
each submission's name as its student's id) grades with that student's numbers.

>>> _parser().parse_args(["grade", "submission.ipynb"]).cell_timeout
60.0
"""

from __future__ import annotations

import argparse
import os
import sys

from . import grade as _grade
from . import notebook as _notebook

PROG = "tmlib-course"  #: the command's name in its messages (``tmlib course`` through ``tmlib``)

# The commands that write files from the instructor's notebooks (SRC OUT_DIR): what each
# calls, and the line it prints for every file written.
_WRITERS = {
    "release": (_notebook.release, "released {}"),
    "key": (_notebook.write_keys, "key written to {}"),
    "nbgrader": (_notebook.write_nbgrader_sources, "nbgrader source written to {}"),
}


def _parser(prog: str = PROG) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog, description="Release, grade and execute the course notebooks."
    )
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser(
        "release", help="write student notebooks: solutions stubbed, outputs cleared"
    )
    r.add_argument("src", help="the instructor's notebooks (a directory, or one .ipynb)")
    r.add_argument("out_dir", help="where the student notebooks go (not the source directory)")
    r.add_argument(
        "--roster",
        default=None,
        help="a CSV with an id column: OUT_DIR/ID/ for each student, with their own numbers",
    )
    _secret_arg(r)

    k = sub.add_parser("key", help="write grading keys: the checks, hidden ones too, no solutions")
    k.add_argument("src", help="the instructor's notebooks (a directory, or one .ipynb)")
    k.add_argument("out_dir", help="where the NAME.key.json files go")

    g = sub.add_parser("grade", help="run a submission and write Gradescope's results.json")
    g.add_argument("notebook", help="the submitted .ipynb")
    g.add_argument(
        "--key",
        default=None,
        help="the grading key (NAME.key.json, or the instructor's notebook): its checks "
        "replace the submission's",
    )
    g.add_argument(
        "--unsafe",
        action="store_true",
        help="grade even where no sandbox can be had (the results say so)",
    )
    g.add_argument(
        "--out", default=None, help="results file, or a directory for results.json (default: .)"
    )
    g.add_argument(
        "--student",
        default=None,
        help="the student's id: their numbers, where the key has per-student numbers",
    )
    _secret_arg(g)
    g.add_argument(
        "--cell-timeout",
        type=float,
        default=_grade.CELL_TIMEOUT,
        help=f"seconds per cell before it is interrupted (default {_grade.CELL_TIMEOUT:g})",
    )
    g.add_argument(
        "--timeout",
        type=float,
        default=_grade.TOTAL_TIMEOUT,
        help=f"seconds for the whole notebook (default {_grade.TOTAL_TIMEOUT:g})",
    )

    a = sub.add_parser("grade-all", help="grade a folder of submissions: a gradebook and feedback")
    a.add_argument("submissions", help="ID.ipynb files, or ID/ folders with one notebook each")
    a.add_argument("--key", required=True, help="the grading key, or the instructor's notebook")
    a.add_argument("--out", required=True, help="where gradebook.csv and ID/ folders go")
    a.add_argument("--roster", default=None, help="a CSV with an id column: the whole class")
    a.add_argument("--jobs", type=int, default=1, help="submissions graded at once (default 1)")
    a.add_argument("--unsafe", action="store_true", help="grade even without a sandbox")
    _secret_arg(a)
    for q in (a,):
        q.add_argument("--cell-timeout", type=float, default=_grade.CELL_TIMEOUT)
        q.add_argument("--timeout", type=float, default=_grade.TOTAL_TIMEOUT)

    n = sub.add_parser(
        "nbgrader", help="write the notebooks for nbgrader's source/ folder (its metadata set)"
    )
    n.add_argument("src", help="the instructor's notebooks (a directory, or one .ipynb)")
    n.add_argument("out_dir", help="an assignment folder of nbgrader's source/, e.g. source/ps1")

    z = sub.add_parser(
        "autograder", help="build a Gradescope autograder zip: the key and a tmlib wheel"
    )
    z.add_argument("notebook", help="the instructor's notebook (its solutions stay out)")
    z.add_argument("--out", required=True, help="the .zip to write")
    z.add_argument("--wheel", default=None, help="a tmlib wheel (default: built from here)")
    _secret_arg(z)
    z.add_argument(
        "--student-field",
        default="email",
        help="which of Gradescope's user fields is the roster's id: email (default) or id",
    )
    z.add_argument(
        "--visibility",
        default="visible",
        help="when students see results: visible, after_due_date, after_published or hidden",
    )

    e = sub.add_parser("execute", help="run notebooks and save their outputs (for nbval)")
    e.add_argument("notebooks", nargs="+", help="the .ipynb files to run in place")
    e.add_argument(
        "--cell-timeout", type=float, default=_grade.CELL_TIMEOUT, help="seconds per cell"
    )
    return p


def _secret_arg(p) -> None:
    p.add_argument(
        "--secret-file",
        default=None,
        help="the course secret of per-student numbers (default: $TMLIB_COURSE_SECRET)",
    )


def _secret(args, needed: bool):
    """The course secret (--secret-file, or the environment); None if not needed nor given."""
    from . import variants

    if not needed and args.secret_file is None and not os.environ.get(variants.SECRET_ENV):
        return None
    return variants.course_secret(args.secret_file)


def main(argv=None, prog: str = PROG) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    args = _parser(prog).parse_args(argv)
    name = f"{prog} {args.command}"
    if args.command in _WRITERS:
        write, said = _WRITERS[args.command]
        try:
            if args.command == "release" and args.roster is not None:
                secret = _secret(args, needed=True)
                written = write(args.src, args.out_dir, roster=args.roster, secret=secret)
            else:
                if args.command == "release" and args.secret_file is not None:
                    print(f"{name}: --secret-file goes with --roster", file=sys.stderr)
                    return 2
                written = write(args.src, args.out_dir)
        except (ValueError, OSError) as e:
            print(f"{name}: {e}", file=sys.stderr)
            return 1
        for path in written:
            print(said.format(path))
        return 0
    if args.command == "autograder":
        from . import autograder

        try:
            out = autograder.build(
                args.notebook,
                args.out,
                wheel=args.wheel,
                visibility=args.visibility,
                secret=_secret(args, needed=False),
                student_field=args.student_field,
            )
        except (ValueError, OSError) as e:
            print(f"{name}: {e}", file=sys.stderr)
            return 1
        print(f"autograder written to {out}")
        return 0
    if args.command == "grade-all":
        from . import classroom

        if args.jobs < 1 or args.cell_timeout <= 0 or args.timeout <= 0:
            print(f"{name}: --jobs and the time limits must be positive", file=sys.stderr)
            return 2
        problem = _grade.sandbox_problem()
        if problem and not args.unsafe:
            print(
                f"{name}: no sandbox to grade in: {problem} (--unsafe grades without one)",
                file=sys.stderr,
            )
            return 1
        try:
            secret = _secret(args, needed=False)
            book = classroom.grade_all(
                args.submissions,
                args.key,
                args.out,
                roster=args.roster,
                jobs=args.jobs,
                cell_timeout=args.cell_timeout,
                total_timeout=args.timeout,
                unsafe=args.unsafe,
                secret=secret,
            )
        except (ValueError, OSError) as e:
            print(f"{name}: {e}", file=sys.stderr)
            return 1
        print(f"gradebook written to {book}")
        return 0
    if args.command == "grade":
        if args.cell_timeout <= 0 or args.timeout <= 0:
            print(f"{name}: time limits must be positive", file=sys.stderr)
            return 2
        if args.key is None:
            if args.student is not None:
                print(f"{name}: --student needs --key (the key draws the numbers)", file=sys.stderr)
                return 2
            res = _grade.grade(args.notebook, args.cell_timeout, args.timeout)
        else:
            try:
                res = _grade.grade_with_key(
                    args.notebook,
                    args.key,
                    args.cell_timeout,
                    args.timeout,
                    unsafe=args.unsafe,
                    student=args.student,
                    secret=_secret(args, needed=False) if args.student is not None else None,
                )
            except (_grade.Refused, ValueError, OSError) as e:
                print(f"{name}: {e}", file=sys.stderr)
                return 1
            if "extra_data" in res:
                print(f"WARNING: {res['extra_data']['warning']}", file=sys.stderr)
        target = _grade.write_results(res, args.out)
        print(_grade.summary(res))
        print(f"results written to {target}")
        return 0
    for path in args.notebooks:
        try:
            _grade.execute(path, args.cell_timeout)
        except Exception as e:  # a failing cell: say which, keep the file as it was
            print(f"{name}: {path}: {type(e).__name__}: {e}", file=sys.stderr)
            return 1
        print(f"executed {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
