"""tmlib.speed as a package: its old names, its layers, and one rule for bad input.

``tmlib.fuzzy`` and ``tmlib.speed_loop`` are aliases for one release: every name
they had must still be there and be the very object of ``tmlib.speed``. Every
controller class must refuse a bad observation or speed the same way.
"""

import subprocess
import sys

import numpy as np
import pytest

from tmlib import speed
from tmlib.errors import BadType, BadValue
from tmlib.speed import controllers, fuzzy

# The public names of the two modules before tmlib.speed (fuzzy had no __all__:
# its module-level names; speed_loop had this __all__).
OLD_FUZZY = """FS INITIAL_SPEED TABLE_7_1_RMS BANG_BANG_THRESHOLD BANG_BANG_SLOW BANG_BANG_FAST
    RMS_UNIVERSE RMS_TERMS SPEED_UNIVERSE SPEED_TERMS MAMDANI_OUTPUT_UNIVERSE
    MAMDANI_OUTPUT_TERMS SUGENO_OUTPUTS Rule RULES ROUGHNESS_UNIVERSE ROUGHNESS_TERMS
    BAND_1200 LOWEST_FREQUENCY membership rms power_spectrum SpectralFeatures
    spectral_features roughness record_microphone SpeedController UncontrolledController
    BangBangController GraduatedController MamdaniSpeedController SugenoSpeedController
    SpectralSpeedController plot_surfaces plot_memberships""".split()
OLD_SPEED_LOOP = """SETUP_SPEED ENVELOPE_WINDOW START_POSE HATCH_X HATCH_Y HATCH_STEP PEN_UP
    hatch_job check_job SimulatorMicrophone running_rms Run perform_run LoopResult
    closed_loop default_controllers Comparison compare plot_rms_history plot_comparison
    plot_drawings""".split()


@pytest.mark.parametrize(
    "old, names", [("tmlib.fuzzy", OLD_FUZZY), ("tmlib.speed_loop", OLD_SPEED_LOOP)]
)
def test_the_old_modules_give_the_same_objects(old, names):
    module = __import__(old, fromlist=["_"])
    assert "deprecated: use tmlib.speed" in module.__doc__
    for name in names:
        assert getattr(module, name) is getattr(speed, name), name


def test_every_public_name_has_one_home():
    for name in speed.__all__:
        obj = getattr(speed, name)
        homes = [
            m
            for m in (speed.audio, controllers, fuzzy, speed.plots, speed.loop)
            if name in m.__all__
        ]
        assert len(homes) == 1 and getattr(homes[0], name) is obj, name


def test_the_package_lists_every_name_of_its_modules():
    # the package repeats loop's names so that `import tmlib.speed` loads no serial line:
    # the two lists must not drift apart
    for m in (speed.audio, controllers, fuzzy, speed.plots, speed.loop):
        assert set(m.__all__) <= set(speed.__all__), m.__name__


def test_audio_controllers_and_fuzzy_import_nothing_of_the_serial_line():
    serial = "{'serial', 'tmlib.client', 'tmlib.sim', 'tmlib.speed.loop'}"
    code = f"import sys, tmlib.speed, tmlib.fuzzy; print(sorted({serial} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --- one rule for a bad observation or speed, in every controller -----------------------


def _controller_classes():
    found, todo = [], [controllers.SpeedController]
    while todo:
        cls = todo.pop()
        for sub in cls.__subclasses__():
            todo.append(sub)
            if not sub.__name__.startswith("_"):
                found.append(sub)
    return found


def _make(cls):
    return cls(200) if cls is speed.UncontrolledController else cls()


def test_every_controller_class_is_checked_here():
    names = {cls.__name__ for cls in _controller_classes()}
    assert names >= {
        "UncontrolledController",
        "BangBangController",
        "GraduatedController",
        "MamdaniSpeedController",
        "SugenoSpeedController",
        "SpectralSpeedController",
    }


@pytest.mark.parametrize("cls", _controller_classes(), ids=lambda cls: cls.__name__)
@pytest.mark.parametrize(
    "observation, run_speed, error, message",
    [
        (0.005, True, BadType, "speed must be a number, got True"),
        (0.005, "fast", BadType, "speed must be a number, got 'fast'"),
        (0.005, None, BadType, "speed must be a number, got None"),
        (0.005, 246, BadValue, "speed must be a finite number between 0 and 245, got 246"),
        (0.005, -1, BadValue, "speed must be a finite number between 0 and 245, got -1"),
        (0.005, np.nan, BadValue, "speed must be a finite number between 0 and 245, got nan"),
        (True, 240, BadType, "must be a number, got True"),
        ("loud", 240, BadType, "must be a number, got 'loud'"),
        (-0.001, 240, BadValue, "must be a finite number >= 0, got -0.001"),
        (np.nan, 240, BadValue, "must be a finite number >= 0, got nan"),
    ],
)
def test_every_controller_refuses_a_bad_run_alike(cls, observation, run_speed, error, message):
    controller = _make(cls)
    with pytest.raises(error) as caught:
        controller.next_speed(observation, run_speed)
    assert message in str(caught.value)
    assert type(caught.value) is error


@pytest.mark.parametrize("cls", _controller_classes(), ids=lambda cls: cls.__name__)
def test_every_controller_takes_a_good_run(cls):
    for run_speed in (0, 239, np.int64(245), 240.0):
        chosen = _make(cls).next_speed(0.005, run_speed)
        assert type(chosen) is int and 0 <= chosen <= 245


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda: controllers.BangBangController(threshold=-0.001), BadValue, "^threshold must"),
        (lambda: controllers.BangBangController(threshold="loud"), BadType, "^threshold must"),
        (lambda: controllers.BangBangController(slow=246), BadValue, "^slow must .*, got 246"),
        (lambda: controllers.BangBangController(fast=246), BadValue, "^fast must .*, got 246"),
        (lambda: controllers.UncontrolledController(246), BadValue, "^speed must .*, got 246"),
        (lambda: controllers.GraduatedController(large=-1), BadValue, "^large must"),
        (lambda: controllers.GraduatedController(step=0), BadValue, "^step must be >= 1, got 0"),
        (lambda: controllers.GraduatedController(lowest=-1), BadValue, "^lowest must"),
        (lambda: controllers.GraduatedController(highest=246), BadValue, "^highest must"),
        (
            lambda: controllers.GraduatedController(lowest=200, highest=199),
            ValueError,
            r"^lowest \(200\) must not be above highest \(199\)",
        ),
    ],
)
def test_a_controllers_bad_setting_is_named(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_a_controllers_settings_are_kept_and_its_speeds_may_meet():
    bang = controllers.BangBangController(threshold=0.01, slow=200, fast=230)
    assert (bang.threshold, bang.slow, bang.fast) == (0.01, 200, 230)
    assert bang.next_speed(0.0101, 230) == 200 and bang.next_speed(0.01, 200) == 230
    pinned = controllers.GraduatedController(large=0.01, step=3, lowest=200, highest=200)
    assert pinned.next_speed(0.0, 200) == pinned.next_speed(1.0, 200) == 200
    three = controllers.GraduatedController(large=0.01, step=3)
    assert (three.next_speed(0.0099, 100), three.next_speed(0.01, 100)) == (103, 97)
    assert controllers.check_observation(0.5, 239.5) == (0.5, 239.5)  # a speed between steps


def test_the_signal_feature_checks_the_sampling_frequency_it_is_given():
    signal = 0.01 * np.sin(np.arange(1000))
    bang = controllers.BangBangController()
    for call in (
        lambda: bang.feature(signal, fs=0),
        lambda: bang.next_speed_from_signal(signal, 240, fs=-1),
    ):
        with pytest.raises(ValueError, match="sampling frequency must be a positive number"):
            call()
    assert bang.feature(signal, fs=8000) == pytest.approx(np.sqrt(np.mean(signal**2)))
    assert repr(bang) == "<BangBangController 'bang-bang'>"
