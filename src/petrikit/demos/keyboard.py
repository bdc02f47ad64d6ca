"""The keyboard experiment of the thesis (chapter 5), in simulation.

A robot arm carries a hand with three fingers over a five-key keyboard
(C D E F G).  The arm's position selects which three keys the fingers are
over; a finger whose joint passes ``PRESSED`` presses the key under it, and
the keyboard model turns that into MIDI note-on and note-off.  The
demonstration is a synthetic, human-like performance of the opening of the
Ode to Joy theme (fourteen notes), with jitter in timing and noise in
movement, generated from a seed: nothing is downloaded.

:func:`run_demo` records the demonstration, segments it, learns the task
Petri net, reproduces it at each speed through the ``sim`` executor (with
the thesis's measured execution delays), with and without delay
compensation, replays the trajectory through a first-order lag at high and
low stiffness, records the notes of every run, and measures ETE and IETE.
"""

from __future__ import annotations

import json
import pathlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net
from petrikit.demos.keyboard_table import HAND, table_5_1
from petrikit.errors import RunnerError
from petrikit.extras import require
from petrikit.io.atomic import write_text
from petrikit.io.demo import Demonstration
from petrikit.plugins.executors.sim import Latency, SimExecutor, SimOptions
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.metrics import ete, iete, summary
from petrikit.worlds.keyboard_teacher import MELODY, intended_onsets

__all__ = ["FINGERS", "KEYS", "MELODY", "NOTE", "KeyboardRun", "demonstration",
           "keyboard_notes", "replay", "run_demo"]

KEYS = ("C", "D", "E", "F", "G")
NOTE = {"C": 60, "D": 62, "E": 64, "F": 65, "G": 67}
FINGERS = ("finger1", "finger2", "finger3")
PRESSED = 0.8            # a finger joint beyond this presses its key
RATE = 100.0             # demonstration samples per second
# the thesis's measured execution delays (actual minus commanded duration)
THESIS_LATENCY = {"arm": Latency(mean=0.0156, std=0.0041),
                  "*": Latency(mean=-0.0062, std=0.010)}


def _hand_positions() -> list[int]:
    """The hand sits over E F G for the first seven notes, over C D E for the rest."""
    return [2] * 7 + [0] * 7


def demonstration(*, seed: int = 5, beat: float = 0.5) -> tuple[Demonstration, list[float]]:
    """The synthetic performance and the times of its fourteen note-ons."""
    rng = np.random.default_rng(seed)
    hand = _hand_positions()
    onsets = intended_onsets(rng, beat)    # the same score as the physics world's teacher
    end = onsets[-1] + 1.0
    times = np.round(np.arange(0.0, end, 1.0 / RATE), 6)
    # the arm: to E F G, then over to C D E during the rest
    move_in = (0.3, 0.8)
    move_over = (onsets[6] + 0.3, onsets[7] - 0.2)
    arm = np.interp(times, [0.0, *move_in, *move_over, end],
                    [0.0, 0.0, 2.0, 2.0, 0.0, 0.0])
    arm = arm + rng.normal(0.0, 0.0005, size=arm.shape)
    fingers = {f: np.zeros_like(times) for f in FINGERS}
    for i, note in enumerate(MELODY):
        f = FINGERS[KEYS.index(note) - hand[i]]
        down, hold = 0.08 + float(rng.normal(0, 0.005)), 0.2 + float(rng.normal(0, 0.01))
        on = onsets[i]
        # q reaches PRESSED exactly at the onset: it starts a little before
        start = on - down * PRESSED
        profile = np.interp(times, [start, start + down, start + down + hold,
                                    start + 2 * down + hold], [0.0, 1.0, 1.0, 0.0],
                            left=0.0, right=0.0)
        fingers[f] = np.maximum(fingers[f], profile)
    components = {"arm": arm[:, None]}
    for f in FINGERS:
        components[f] = (fingers[f] + rng.normal(0.0, 0.002, size=times.shape))[:, None]
    dims = {"arm": ["x"], **{f: ["q"] for f in FINGERS}}
    demo = Demonstration(times, components, dims)
    return demo, keyboard_notes(times, {c: v[:, 0] for c, v in components.items()})[0]


def keyboard_notes(times: npt.ArrayLike, tracks: Mapping[str, npt.ArrayLike]
                   ) -> tuple[list[float], list[int]]:
    """Note-on times and notes: a finger crossing PRESSED over a key plays it."""
    t = np.asarray(times, dtype=float)
    arm = np.asarray(tracks["arm"], dtype=float)
    events: list[tuple[float, int]] = []
    for k, f in enumerate(FINGERS):
        q = np.asarray(tracks[f], dtype=float)
        down = np.flatnonzero((q[1:] >= PRESSED) & (q[:-1] < PRESSED)) + 1
        for i in down:
            # the crossing time, interpolated between the two samples
            a, b = q[i - 1], q[i]
            at = t[i - 1] + (t[i] - t[i - 1]) * (PRESSED - a) / (b - a)
            key = round(arm[i]) + k
            if 0 <= key < len(KEYS):
                events.append((float(at), NOTE[KEYS[key]]))
    events.sort()
    return [e[0] for e in events], [e[1] for e in events]


def replay(demo: Demonstration, *, tau: float, speed: float = 1.0,
           rate: float = 1000.0) -> dict[str, npt.NDArray[np.float64]]:
    """The thesis's baseline: the demonstrated trajectory, played ``speed`` times faster
    through a first-order lag of time constant ``tau`` (high stiffness: small tau)."""
    t = demo.times / speed
    out: dict[str, npt.NDArray[np.float64]] = {}
    fine = np.arange(t[0], t[-1], 1.0 / rate)
    alpha = min(1.0, (1.0 / rate) / tau)
    for c, x in demo.components.items():
        target = np.interp(fine, t, x[:, 0])
        y = np.empty_like(target)
        y[0] = target[0]
        for k in range(1, len(target)):
            y[k] = y[k - 1] + alpha * (target[k] - y[k - 1])
        out[c] = y
    out["__time__"] = fine
    return out


def _reproduced_tracks(demo: Demonstration, log: Sequence[tuple[Any, float, float]],
                       end: float, rate: float = 1000.0) -> dict[str, npt.NDArray[np.float64]]:
    """Piecewise-linear trajectories of what the simulated components did."""
    fine = np.arange(0.0, end + 0.5, 1.0 / rate)
    tracks: dict[str, npt.NDArray[np.float64]] = {"__time__": fine}
    for c, x in demo.components.items():
        points_t, points_x = [0.0], [float(x[0, 0])]
        for symbol, start, stop in sorted((e for e in log if e[0].component == c),
                                          key=lambda e: e[1]):
            points_t += [start, max(stop, start + 1e-6)]
            points_x += [points_x[-1], float(symbol.goal[0])]
        tracks[c] = np.interp(fine, points_t, points_x)
    return tracks


@dataclass
class KeyboardRun:
    method: str
    speed: float
    onsets: list[float]
    notes: list[int]
    ete: list[float] = field(default_factory=list)
    iete: list[float] = field(default_factory=list)
    delays: dict[str, dict[str, float]] = field(default_factory=dict)
    pooled_delays: dict[str, dict[str, float]] = field(default_factory=dict)  # arm, hand
    # per component: how many symbols the controller commanded faster than it can move
    below_capability: dict[str, int] = field(default_factory=dict)
    pressed_by: list[str] = field(default_factory=list)    # per key event (physics world)

    def row(self) -> dict[str, Any]:
        e, i = summary(self.ete), summary(self.iete)
        return {"method": self.method, "speed": self.speed, "notes": len(self.notes),
                "in_order": self.notes == [NOTE[n] for n in MELODY],
                "ete_mean": 1000 * e["mean"], "ete_std": 1000 * e["std"],
                "iete_mean": 1000 * i["mean"], "iete_std": 1000 * i["std"],
                "iete_abs_mean": 1000 * float(np.mean(np.abs(self.iete))) if self.iete
                else 0.0,
                "iete_abs_std": 1000 * float(np.std(np.abs(self.iete))) if self.iete
                else 0.0}


def _measure(run: KeyboardRun, demo_onsets: list[float]) -> KeyboardRun:
    scaled = [t / run.speed for t in demo_onsets]
    n = min(len(scaled), len(run.onsets))
    if n:
        run.ete = [float(v) for v in ete(scaled[:n], run.onsets[:n])]
        run.iete = [float(v) for v in iete(scaled[:n], run.onsets[:n])] if n > 1 else []
    return run


def _play_tpn(net: Net, demo: Demonstration, speed: float, *, seed: int,
              compensate: bool) -> KeyboardRun:
    from petrikit.profiles.tpn.metrics import delays

    sim = SimExecutor(SimOptions.model_validate({"latency": THESIS_LATENCY, "seed": seed}))
    report = TPNController(net, sim, seed=1.0 / speed, compensate=compensate).run()
    sim.close()
    tracks = _reproduced_tracks(demo, sim.log, report.time)
    onsets, notes = keyboard_notes(tracks["__time__"], tracks)
    method = "tpn-compensated" if compensate else "tpn"
    return KeyboardRun(method, speed, onsets, notes, delays=delays(report.dispatched),
                       pooled_delays=delays(report.dispatched, HAND))


SPEEDS = (0.1, 10.0)
"""The slowest and fastest reproduction the demo plays."""


def run_demo(*, speeds: Sequence[float] = (1, 2, 3), seed: int = 5,
             out: str | pathlib.Path | None = None,
             progress: Callable[[str], object] | None = None) -> dict[str, Any]:
    """The whole experiment; writes MIDI, the net, report.json and plots to ``out``.

    ``speeds`` lie between :data:`SPEEDS` (0.1 to 10 times the demonstration's pace):
    the reproduction is sampled at 1 kHz, so its memory grows as 1 / speed.
    """
    low, high = SPEEDS
    for speed in speeds:
        if not (isinstance(speed, int | float) and low <= speed <= high):
            raise RunnerError(f"speed {speed!r} is outside {low:g} to {high:g} (times the "
                              "demonstration's pace)")
    say = progress or (lambda text: None)
    say("recording the demonstration")
    demo, demo_onsets = demonstration(seed=seed)
    _, demo_notes = keyboard_notes(demo.times, {c: v[:, 0] for c, v in demo.components.items()})
    say("segmenting and learning the task Petri net")
    net = learn(demo, name="keyboard", options={"min_wait": 0.05})
    runs: list[KeyboardRun] = []
    for speed in speeds:
        say(f"reproducing at speed {speed:g}")
        for compensate in (False, True):
            runs.append(_measure(_play_tpn(net, demo, speed, seed=seed, compensate=compensate),
                                 demo_onsets))
        for name, tau in (("replay-high", 0.01), ("replay-low", 0.06)):
            tracks = replay(demo, tau=tau, speed=speed)
            onsets, notes = keyboard_notes(tracks["__time__"], tracks)
            runs.append(_measure(KeyboardRun(name, speed, onsets, notes), demo_onsets))
    report: dict[str, Any] = {
        "melody": [NOTE[n] for n in MELODY], "demonstration_notes": demo_notes,
        "demonstration_onsets": demo_onsets, "net": {"places": len(net.places),
                                                     "transitions": len(net.transitions)},
        "runs": [r.row() | {"notes_played": r.notes, "onsets": r.onsets, "ete": r.ete,
                            "iete": r.iete, "delays": r.delays,
                            "pooled_delays": r.pooled_delays} for r in runs]}
    report["table_5_1"] = table_5_1(report["runs"])
    if out is not None:
        say("writing MIDI files, the net, report.json and plots")
        _write(pathlib.Path(out), net, demo_onsets, demo_notes, runs, report)
    return report


def _write(out: pathlib.Path, net: Net, demo_onsets: list[float], demo_notes: list[int],
           runs: list[KeyboardRun], report: dict[str, Any]) -> None:
    from petrikit.dsl import print_net
    from petrikit.io.midi import write_midi

    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "keyboard.pn", print_net(net))
    write_midi(str(out / "demonstration.mid"),
               [(n, t, t + 0.25) for n, t in zip(demo_notes, demo_onsets, strict=True)])
    for r in runs:
        write_midi(str(out / f"{r.method}-x{r.speed:g}.mid"),
                   [(n, t, t + 0.25 / r.speed) for n, t in zip(r.notes, r.onsets, strict=True)])
    write_text(out / "report.json", json.dumps(report, indent=2))
    _plots(out, runs)


def _plots(out: pathlib.Path, runs: list[KeyboardRun]) -> None:
    matplotlib = require("matplotlib", extra="robot", purpose="the keyboard demo's plots")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for metric in ("ete", "iete"):
        fig = metric_figure(runs, metric)
        fig.savefig(out / f"{metric}.png", dpi=100, bbox_inches="tight")
        plt.close(fig)


# each method its own marker and dash, and a small sideways shift, so that two methods
# with equal errors (both replays, often) are both seen rather than one under the other
_STYLES = [("o", "-"), ("s", "--"), ("^", "-."), ("D", ":"), ("v", "-"), ("P", "--")]


def metric_figure(runs: Sequence[KeyboardRun], metric: str) -> Any:
    """The ETE (or IETE) per key event of every run, one panel per speed."""
    import matplotlib.pyplot as plt

    speeds = sorted({r.speed for r in runs})
    methods = list(dict.fromkeys(r.method for r in runs))
    fig, axes = plt.subplots(len(speeds), 1, figsize=(8, 2.6 * len(speeds)), squeeze=False)
    for ax, speed in zip(axes[:, 0], speeds, strict=True):
        for r in runs:
            if r.speed != speed:
                continue
            k = methods.index(r.method)
            marker, dash = _STYLES[k % len(_STYLES)]
            shift = 0.12 * (k - (len(methods) - 1) / 2)
            values = [1000 * v for v in getattr(r, metric)]
            start = 0 if metric == "ete" else 1
            ax.plot([start + i + shift for i in range(len(values))], values, marker=marker,
                    linestyle=dash, markersize=4, linewidth=1.2, alpha=0.85, label=r.method)
        ax.set_title(f"{metric.upper()} per event, speed x{speed:g}")
        ax.set_xlabel("event")
        ax.set_ylabel("ms")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
