"""ANFIS training time per motor (thesis Appendix A): tmlib.anfis beside anfis-toolbox.

Each motor is trained on the 81-point mesh with Table A-3's membership count and
epochs, then checked against ``cart_cmd`` on the 625-point test mesh. The peer,
anfis-toolbox's hybrid trainer (least squares + plain gradient descent, its
default learning rate), starts from the same bell membership functions and runs
the same number of epochs. Goal: all six motors trained in <= 1 s, so a notebook
can retrain them while a student watches. Then Figure A-11, training time
against the membership count, for the base motor at 150 epochs.

    python -m benchmarks.bench_anfis
"""

import time
import warnings

import numpy as np

from tmlib import anfis, arm
from tmlib.kinematics import cart_cmd

REPEAT = 5


def best_of(fn, repeat=REPEAT):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def peer_fit(xy, y, n_mfs, epochs):
    from anfis_toolbox import ANFISRegressor
    from anfis_toolbox.membership import BellMF

    premises = anfis.initial_premises(xy, n_mfs)
    config = {i: {"membership_functions": [BellMF(*p) for p in premises[i]]} for i in range(2)}
    reg = ANFISRegressor(inputs_config=config, optimizer="hybrid", epochs=epochs)
    # Its fixed step overshoots on the large-gradient motors: keep its overflow quiet.
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return reg.fit(xy, y)


def main():
    matrix = anfis.training_matrix()
    xy = matrix[:, :2]
    test = anfis.mesh(density=3)
    truth = cart_cmd(anfis.poses_on_table(test), anfis.ROLL_FRAME)
    try:
        import anfis_toolbox  # noqa: F401

        have_peer = True
    except ImportError:
        have_peer = False

    head = f"{'motor':<12} {'MFs':>3} {'epochs':>6} {'tmlib s':>8} {'RMSE':>6} {'max err':>7}"
    print(head + (f" {'peer s':>8} {'RMSE':>6} {'max err':>7}" if have_peer else ""))
    total = 0.0
    for k, motor in enumerate(arm.MOTORS):
        y = matrix[:, 6 + k]
        n, epochs = anfis.TABLE_A3_MFS[motor], anfis.TABLE_A3_EPOCHS[motor]
        seconds, model = best_of(lambda y=y, n=n, e=epochs: anfis.Anfis(n, e).fit(xy, y))
        total += seconds
        worst = np.abs(np.rint(model.predict(test)) - truth[:, k]).max()
        line = (
            f"{motor:<12} {n:>3} {epochs:>6} {seconds:>8.3f} {model.errors_.min():>6.3f} "
            f"{worst:>7.0f}"
        )
        if have_peer:
            peer_s, reg = best_of(lambda y=y, n=n, e=epochs: peer_fit(xy, y, n, e), 3)
            peer_rmse = np.sqrt(np.mean((reg.predict(xy) - y) ** 2))
            peer_worst = np.abs(np.rint(reg.predict(test)) - truth[:, k]).max()
            line += f" {peer_s:>8.3f} {peer_rmse:>6.3f} {peer_worst:>7.0f}"
        print(line)
    mark = "yes" if total <= 1.0 else "NO"
    print(f"all six motors: {total:.3f} s (goal <= 1 s: {mark}); RMSE and max err in half-steps,")
    print("max err = max |ANFIS - cart_cmd| over the 625-point test mesh; the peer steps")
    print("lr * gradient where MATLAB (and tmlib) step a set length along it")
    if not have_peer:
        print("(anfis-toolbox is not installed: pip install -e '.[dev]' for the peer columns)")

    print("\nFigure A-11: base motor, 150 epochs")
    print(f"{'MFs':>3} {'rules':>5} {'tmlib s':>8} {'per epoch ms':>12}")
    for n in range(2, 8):
        seconds, _ = best_of(lambda n=n: anfis.Anfis(n, 150).fit(xy, matrix[:, 6]))
        print(f"{n:>3} {n * n:>5} {seconds:>8.3f} {seconds / 150 * 1e3:>12.2f}")


if __name__ == "__main__":
    main()
