"""3D view speed: poses per second in the RecordingWindow, beside meshcat-python's own path.

Goal (issue): >= 200 poses a second for the whole arm in the recording window.
The peer packs the same part transforms the way meshcat-python's Visualizer
does, one ``meshcat.commands.SetTransform(...).lower()`` and ``umsgpack.packb``
per part, so the two rows differ only in how the commands are built.

    python -m benchmarks.bench_viz
"""

import numpy as np

from benchmarks._common import best_of
from tmlib import kinematics
from tmlib.viz import PART_NAMES, ArmView, RecordingWindow, arm_transforms
from tmlib.viz.scene import ROOT

N_POSES = 2000
N_FRAMES = 3000  # a drawing job of 100 s at 30 frames a second


def random_poses(n, seed=0):
    """Joint vectors over the arm's ranges."""
    rng = np.random.default_rng(seed)
    low = [-1.5, -0.6, -2.6, -2.0, -3.0, 0.0]
    high = [1.5, 2.5, 0.0, 1.0, 3.0, 3.0]
    return rng.uniform(low, high, size=(n, 6))


def ours(qs):
    view = ArmView(RecordingWindow())

    def run():
        for q in qs:
            view.show_pose(q)

    return run


def meshcat_python(qs):
    import meshcat.commands
    import meshcat.path
    import umsgpack

    paths = [meshcat.path.Path(("teachmover", "arm", name)) for name in PART_NAMES]
    recorded = []

    def run():
        recorded.clear()
        for q in qs:
            for path, matrix in zip(paths, arm_transforms(q), strict=True):
                recorded.append(umsgpack.packb(meshcat.commands.SetTransform(matrix, path).lower()))

    return run


def packing_ours(qs):
    from tmlib.viz.commands import TransformPacker

    packer = TransformPacker([f"{ROOT}/arm/{name}" for name in PART_NAMES])
    transforms = arm_transforms(qs)

    def run():
        for t in transforms:
            packer.pack(t)

    return run


def packing_meshcat(qs):
    import meshcat.commands
    import meshcat.path
    import umsgpack

    paths = [meshcat.path.Path(("teachmover", "arm", name)) for name in PART_NAMES]
    transforms = arm_transforms(qs)

    def run():
        for t in transforms:
            for path, matrix in zip(paths, t, strict=True):
                umsgpack.packb(meshcat.commands.SetTransform(matrix, path).lower())

    return run


def transforms_only(qs):
    def run():
        for q in qs:
            arm_transforms(q)

    return run


def drawing_job(n):
    t = np.linspace(0, 6 * np.pi, n)
    poses = np.column_stack(
        [7 + 2 * np.cos(t), 3 * np.sin(t / 3), 0 * t, np.full(n, -np.pi / 2), 0 * t, 0 * t]
    )
    return kinematics.inverse(poses)


def main():
    qs = random_poses(N_POSES)
    rows = [
        ("ArmView.show_pose -> RecordingWindow", ours(qs)),
        ("arm_transforms + meshcat-python packing", meshcat_python(qs)),
        ("  of which arm_transforms (one pose a call)", transforms_only(qs)),
        ("  packing alone: TransformPacker", packing_ours(qs)),
        ("  packing alone: meshcat SetTransform", packing_meshcat(qs)),
    ]
    print(f"Posing the whole arm ({len(PART_NAMES)} parts), {N_POSES} poses, best of 5:")
    print(f"{'path':44} {'poses/s':>10} {'us/pose':>9}")
    for name, fn in rows:
        seconds = best_of(fn)
        print(f"{name:44} {N_POSES / seconds:10.0f} {1e6 * seconds / N_POSES:9.1f}")
    print("goal: >= 200 poses/s in the RecordingWindow")

    q = drawing_job(N_FRAMES)
    view = ArmView(RecordingWindow())
    seconds = best_of(lambda: view.animate(q, fps=30), repeat=3)
    window = RecordingWindow()
    view2 = ArmView(window)
    view2.animate(q, fps=30)
    anim = view2.scene.animation
    html_seconds = best_of(window.to_html, repeat=3)
    inked = sum(1 for p in window.scene.paths() if p.startswith(f"{ROOT}/ink/"))
    print(
        f"\nanimate: {N_FRAMES} frames in {1e3 * seconds:.1f} ms "
        f"({N_FRAMES / seconds:.0f} frames/s), {len(anim.data) / 1e6:.2f} MB, "
        f"{inked} ink pieces"
    )
    print(
        f"to_html of that scene: {1e3 * html_seconds:.1f} ms, {len(window.to_html()) / 1e6:.2f} MB"
    )


if __name__ == "__main__":
    main()
