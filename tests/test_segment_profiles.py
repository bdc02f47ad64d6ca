"""A move's start, end and goal from a fitted speed profile, the velocity segmenter's
default: its thresholds find a slowly starting move late (a minimum-jerk move 50 ms
late, and by an amount that differs from move to move, which merging cannot average
away); the fit finds where it began, keeps the thresholds where no profile explains
the samples, and is never further from the truth than they are."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit.cli import main
from petrikit.errors import PluginError
from petrikit.io.demo import Demonstration, save_csv
from petrikit.plugins import registry
from petrikit.plugins.segmenters.profiles import PROFILES, fit_moves, noise_level
from petrikit.plugins.segmenters.velocity import VelocityOptions, VelocitySegmenter


def one_move(profile: str, *, start: float = 0.5, duration: float = 0.6, goal: float = 1.0,
             rate: float = 100.0, noise: float = 0.0, seed: int = 0, end: float = 2.0):
    t = np.round(np.arange(0.0, end, 1.0 / rate), 9)
    x = goal * PROFILES[profile](np.clip((t - start) / duration, 0.0, 1.0))
    return t, x + np.random.default_rng(seed).normal(0.0, noise, len(t))


def moves(t, x, **options):
    segmenter = VelocitySegmenter(VelocityOptions(**options))
    return [s for s in segmenter.segment(t, x, "arm") if not s.is_wait]


def test_a_minimum_jerk_move_is_found_where_it_starts_and_ends():
    t, x = one_move("minimum-jerk", noise=0.0003)
    [late] = moves(t, x, profile="thresholds")
    [fitted] = moves(t, x)
    assert late.start - 0.5 >= 0.04
    assert 1.1 - late.end >= 0.03
    assert fitted.start == pytest.approx(0.5, abs=0.002)
    assert fitted.end == pytest.approx(1.1, abs=0.002)
    assert fitted.goal[0] == pytest.approx(1.0, abs=0.001)          # the settled level
    assert abs(fitted.goal[0] - 1.0) < abs(late.goal[0] - 1.0)


@pytest.mark.parametrize("profile", list(PROFILES))
@pytest.mark.parametrize("noise", [0.0, 0.0005])
def test_every_profile_is_recovered_to_within_a_fraction_of_a_sample(profile, noise):
    t, x = one_move(profile, start=0.433, duration=0.47, goal=-0.8, noise=noise, seed=3)
    [m] = moves(t, x)
    assert m.start == pytest.approx(0.433, abs=0.004)
    assert m.end == pytest.approx(0.903, abs=0.004)
    assert m.goal[0] == pytest.approx(-0.8, abs=0.002)
    [fit] = list(fit_moves(t, x[:, None], np.array([0.0]), np.array([-0.8]),
                                  [profile]))
    assert fit.start == pytest.approx(0.433, abs=0.004)


def test_a_move_no_profile_explains_keeps_the_thresholds():
    """A first-order lag (an exponential approach) is none of the profiles."""
    t = np.round(np.arange(0.0, 3.0, 0.01), 9)
    x = np.where(t > 0.5, 1.0 - np.exp(-(t - 0.5) / 0.1), 0.0)
    x = x + np.random.default_rng(1).normal(0.0, 0.0003, len(t))
    assert moves(t, x) == moves(t, x, profile="thresholds")


def test_a_curved_move_keeps_the_thresholds_and_a_straight_one_in_two_dimensions_fits():
    t = np.round(np.arange(0.0, 2.0, 0.01), 9)
    s = PROFILES["minimum-jerk"](np.clip((t - 0.5) / 0.6, 0.0, 1.0))
    straight = np.stack([s, 0.5 * s], axis=1)
    curved = np.stack([s, 0.3 * np.sin(np.pi * s)], axis=1)
    [m] = moves(t, straight)
    assert m.start == pytest.approx(0.5, abs=0.002)
    assert m.goal == pytest.approx((1.0, 0.5), abs=1e-6)
    assert moves(t, curved) == moves(t, curved, profile="thresholds")


def test_a_slow_component_in_noise_makes_one_move():
    """All its moves slow: a tenth of its largest step lies in the sensor noise, and the
    noise at rest made a move of its own (0.07-0.22 s, to -0.0002) before the noise
    floor on Tgo."""
    t, x = one_move("constant-speed", duration=0.8, goal=0.3, noise=0.0003, end=3.0)
    for profile in ("auto", "thresholds"):
        [m] = moves(t, x, profile=profile)
        assert m.goal[0] == pytest.approx(0.3, abs=0.002)
    assert moves(t, x)[0].start == pytest.approx(0.5, abs=0.003)


def test_the_noise_level_is_read_off_the_still_samples():
    _t, x = one_move("minimum-jerk", noise=0.001, seed=5)
    still = np.abs(np.gradient(x)) < 0.005
    assert noise_level(x, still) == pytest.approx(0.001, rel=0.15)
    assert noise_level(np.zeros(50), np.ones(50, dtype=bool)) == 0.0


@settings(max_examples=60, deadline=None, derandomize=True)
@given(profile=st.sampled_from(list(PROFILES)), start=st.floats(0.3, 0.7),
       duration=st.floats(0.15, 1.0), goal=st.floats(0.2, 2.0), sign=st.sampled_from([-1, 1]),
       noise=st.floats(0.0, 0.001), rate=st.sampled_from([50.0, 100.0, 250.0]),
       seed=st.integers(0, 1000))
def test_the_fit_is_never_further_from_the_start_than_the_thresholds(
        profile, start, duration, goal, sign, noise, rate, seed):
    t, x = one_move(profile, start=start, duration=duration, goal=sign * goal, rate=rate,
                    noise=noise * goal, seed=seed, end=start + duration + 1.0)
    fitted, plain = moves(t, x), moves(t, x, profile="thresholds")
    assert len(fitted) == len(plain) == 1
    step = 1.0 / rate
    assert abs(fitted[0].start - start) <= abs(plain[0].start - start) + step
    assert abs(fitted[0].start - start) <= max(step, 0.01)
    assert abs(fitted[0].end - (start + duration)) <= max(step, 0.01)


def test_a_bad_profile_is_named(tmp_path, capsys):
    with pytest.raises(PluginError, match="profile"):
        registry().create("segmenter", "velocity", {"profile": "bell"})
    t, x = one_move("minimum-jerk")
    path = tmp_path / "demo.csv"
    save_csv(Demonstration(t, {"arm": x[:, None]}, {"arm": ["x"]}), path)
    assert main(["learn", str(path), "--option", "profile=bell"]) == 2
    err = capsys.readouterr().err
    assert "profile" in err
    assert "Traceback" not in err
    out = tmp_path / "task.pn"
    assert main(["learn", str(path), "--option", "profile=minimum-jerk", "-o", str(out)]) == 0
    assert "duration" in out.read_text()


def test_the_option_names_every_profile():
    from typing import get_args

    choices = get_args(VelocityOptions.model_fields["profile"].annotation)
    assert set(choices) == {"auto", "thresholds", *PROFILES}


@pytest.mark.parametrize("scale", [1e-300, 1e-6, 1e6, 1e300])
@pytest.mark.parametrize("profile", ["auto", "thresholds"])
def test_segmentation_does_not_depend_on_the_units(scale, profile):
    """The thresholds are fractions and the noise is read off the samples, so the same
    motion in other units gives the same symbols (samples near 1e308 overflowed the
    step norms and found no move)."""
    t, x = one_move("minimum-jerk", noise=0.0003)
    plain, scaled = moves(t, x, profile=profile), moves(t, x * scale, profile=profile)
    assert len(scaled) == len(plain) == 1
    assert scaled[0].start == pytest.approx(plain[0].start, abs=1e-9)
    assert scaled[0].end == pytest.approx(plain[0].end, abs=1e-9)
    assert scaled[0].goal[0] == pytest.approx(plain[0].goal[0] * scale, rel=1e-9)
