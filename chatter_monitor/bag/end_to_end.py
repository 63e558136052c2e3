"""One bag, end to end: run the pipeline, observe the chatter, write the report folder.

Its files: docs/offline_analysis.md. A run stopped by a signal, in whichever stage, writes
only ``summary.json`` and ``timeline.csv``; an empty bag gets no figures.
"""

from __future__ import annotations

import contextlib
import functools
import signal
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from chatter_monitor.bag import interrupt
from chatter_monitor.bag.chatter import (
    DetectorSettings,
    ObservedChatter,
    intervals_above,
    observe_chatter,
    with_verdict,
)
from chatter_monitor.bag.errors import (
    EXIT_BAD_INPUT,
    EXIT_INCOMPLETE,
    EXIT_OK,
    BagError,
)
from chatter_monitor.bag.heap import return_freed_memory
from chatter_monitor.bag.interrupt import exit_status
from chatter_monitor.bag.outputs import RESULTS_DIR, SUMMARY, ReportFiles
from chatter_monitor.bag.pipeline import AnalysisSettings, run_session
from chatter_monitor.bag.report import summarise, write_summary, write_timeline
from chatter_monitor.bag.results import ResultsWriter
from chatter_monitor.model import ModelError, load_parameters

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

    from numpy.typing import NDArray

    from chatter_monitor.bag.pipeline import ParameterChoice, SessionRun

__all__ = ["BagOutcome", "analyse_bag", "headline", "headline_text", "observe_run",
           "write_parameters"]

PARAMETERS_FILE = "motorcycle_parameters.yaml"


@dataclass
class BagOutcome:
    """What the analysis of one bag reports (picklable)."""

    bag: str
    out_dir: str
    exit_code: int
    error: str | None = None
    headline: dict[str, Any] = field(default_factory=dict)
    """predicted/observed onset, lead time, minimum margin, cycles, durations"""
    interrupted: bool = False
    """stopped by a signal (the report, if any, is partial)"""


class _SignalsInSeconds(Mapping[str, tuple["NDArray", "NDArray", str]]):
    """A run's raw signals with times in s since the bag's start, converted when looked up.

    The detector looks each signal up when it analyses it, so that one signal's times in
    seconds exist at once, not all three for the whole session.
    """

    def __init__(self, run: SessionRun) -> None:
        self._signals = run.signals
        self._t0 = run.info.start_ns

    def __getitem__(self, name: str) -> tuple[NDArray, NDArray, str]:
        s = self._signals[name]
        return s.times_s(self._t0), s.values, s.unit

    def __iter__(self) -> Iterator[str]:
        return iter(self._signals)

    def __len__(self) -> int:
        return len(self._signals)


_SIGNAL_SOURCES = {"swingarm_angle": "suspension", "fz": "tyre_force"}
"""the input each raw signal is tapped from (the wheel speed: its own input, if configured,
else the suspension's JointState)"""


def _missing_signals(run: SessionRun) -> dict[str, str]:
    """The detector's signals the run has no sample of, and why (an input missing, named)."""
    roles = {*run.input_stats, *run.inputs_missing}
    sources = {**_SIGNAL_SOURCES, "wheel_speed": "wheel_speed" if "wheel_speed" in roles
               else "suspension"}
    out = {}
    for name, role in sources.items():
        if name in run.signals:
            continue
        if role in run.inputs_missing:
            out[name] = f"input {role} missing ({run.inputs_missing[role]})"
        elif role in roles:
            out[name] = f"no sample of it in input {role}'s messages"
        else:
            out[name] = f"no input {role} configured"
    return out


def detector_settings(run: SessionRun) -> DetectorSettings:
    """The detector's settings for a run: the wheel speed's threshold is the node's."""
    amplitude = float(run.settings.config.thresholds.observed_chatter_amplitude)
    return DetectorSettings(thresholds={"wheel_speed": amplitude})


def verdict_intervals(run: SessionRun) -> tuple[tuple[float, float], ...]:
    """Where the verdict held "chatter observed" (the observed mode's growth), as intervals (s)."""
    if not run.rows:
        return ()
    return intervals_above(run.times_s(), run.column("observed_chatter"), 0.0,
                           1.5 / run.rate_hz)


def observe_run(run: SessionRun) -> ObservedChatter:
    """The observed chatter of a run: the verdict's, and the detector's on its raw signals.

    The detector's times are in s since the start; a signal with no sample (its input
    missing) is named in ``skipped`` with why.
    """
    observed = observe_chatter(_SignalsInSeconds(run), detector_settings(run))
    observed = with_verdict(observed, verdict_intervals(run))
    return observed._replace(skipped={**_missing_signals(run), **observed.skipped})


def write_parameters(path: Path, choice: ParameterChoice) -> bool:
    """Write the parameter set a bag was analysed with as a parameter file (for the node).

    The source file with the setup's changes applied, written only if it reads back to
    exactly the same parameters; returns whether it was.
    """
    try:
        data = yaml.safe_load(Path(choice.file).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return False
    if not isinstance(data, dict):
        return False
    for name, value in choice.changes.items():
        section, key = (data.setdefault("tyre", {}), name[5:]) if name.startswith(
            "tyre.") else (data, name)
        old = section.get(key)
        section[key] = {**old, "value": value} if isinstance(old, dict) else value
    text = ("# The motorcycle parameters chatter_analyze used: "
            f"{choice.file}" + (f" with {choice.changes}" if choice.changes else "") + "\n"
            + yaml.safe_dump(data, sort_keys=False))
    path.write_text(text, encoding="utf-8")
    try:
        same = load_parameters(path) == choice.params
    except ModelError:
        same = False
    if not same:
        path.unlink()
    return same


def headline(summary: dict[str, Any]) -> dict[str, Any]:
    """The headline of a summary (summary.json): what a command prints for the bag."""
    pred = summary["prediction"]
    margin = pred["min_speed_margin"]
    return {
        "bag": summary["bag"]["name"],
        "duration_s": summary["bag"]["duration_s"],
        "cycles": summary["cycles"]["count"],
        "complete": summary["complete"],
        "interrupted": summary["interrupted"],
        "problem_count": len(summary["problems"]),
        "analysed_until_s": summary["analysed_until_s"],
        "outputs": list(summary["outputs"].values()),
        "skipped_messages": sum(k["count"] or 0 for k in summary["skipped"]
                                if k["reason"].startswith(("lost", "undecodable"))),
        "predicted_onset_s": summary["comparison"]["predicted_onset_s"],
        "observed_onset_s": summary["comparison"]["observed_onset_s"],
        "observed_onset_rule": summary["observed"]["onset_rule"],
        "observed_usable_windows": summary["observed_mode"]["usable_windows"],
        "observed_windows": summary["observed_mode"]["windows"],
        "lead_time_s": summary["comparison"]["lead_time_s"],
        "first_warn_s": pred["first_warn_s"],
        "min_speed_margin": None if margin is None else margin["value"],
        "min_speed_margin_time_s": None if margin is None else margin["time_s"],
        "max_real_part": None if pred["max_real_part"] is None else pred["max_real_part"][
            "value"],
        "verdict": summary["comparison"]["verdict"],
        "observed_onset_after_gap_s": summary["comparison"]["observed_onset_after_gap_s"],
        "estimator_gap_restarts": summary["cycles"]["estimator_gap_restarts"],
        "settling_cycles": summary["cycles"]["statuses"].get("settling", 0),
        "wall_time_s": summary["wall_time_s"],
    }


def _s(x: float | None) -> str:
    return "none" if x is None else f"{x:.2f} s"


def headline_text(o: BagOutcome) -> str:
    """The few lines printed for one bag."""
    if not o.headline:
        return f"chatter_analyze: {o.bag}: error: {o.error}"
    h = o.headline
    speed = (h["duration_s"] / h["wall_time_s"]) if h["wall_time_s"] else float("inf")
    lead = h["lead_time_s"]
    lead_text = "n/a" if lead is None else (f"{lead:+.2f} s ("
                                            + ("ahead" if lead >= 0 else "late") + ")")
    others = [n for n in h.get("outputs", []) if n != "summary.json"]
    until = h.get("analysed_until_s")
    read_to = "" if until is None or until >= h["duration_s"] - 0.1 else (
        f" (analysed to {until:.2f} s)")
    lines = [
        f"chatter_analyze: {o.bag}",
        f"  report          {o.out_dir}/summary.json"
        + (f" ({', '.join(others)})" if others else ""),
        f"  session         {h['duration_s']:.1f} s{read_to}, {h['cycles']} cycles, analysed "
        f"in {h['wall_time_s']:.1f} s ({speed:.1f}x real time)",
        f"  predicted onset {_s(h['predicted_onset_s'])}   observed onset "
        f"{_s(h['observed_onset_s'])}"
        + (f" ({h['observed_onset_rule']})" if h.get("observed_onset_rule") else "")
        + f"   lead time {lead_text}",
        f"  observed mode   {h.get('observed_usable_windows', 0)} of "
        f"{h.get('observed_windows', 0)} windows usable",
        f"  verdict         {h['verdict']}",
    ]
    gap = h.get("observed_onset_after_gap_s")
    if gap:
        lines.append(f"  note            the observed onset follows a gap in the data "
                     f"({gap[0]:.2f}-{gap[1]:.2f} s): the chatter may have begun in it")
    if h.get("estimator_gap_restarts"):
        lines.append(f"  gaps            {h['estimator_gap_restarts']} channel restarts after gaps "
                     f"in the data; {h['settling_cycles']} settling cycles left out of the "
                     "figures")
    if h["min_speed_margin"] is not None:
        lines.append(f"  min margin      {h['min_speed_margin']:+.2f} m/s at "
                     f"{h['min_speed_margin_time_s']:.2f} s")
    if o.interrupted:
        lines.append(f"  INTERRUPTED     partial report up to {h.get('analysed_until_s')} s "
                     "(complete: false, interrupted: true)")
    elif o.exit_code == EXIT_INCOMPLETE:
        n = h.get("problem_count", 0)
        lines.append(f"  INCOMPLETE      complete: false ({n} problem{'s' * (n != 1)}, "
                     f"{h.get('skipped_messages', 0)} messages lost or undecodable): see "
                     "summary.json 'problems' and 'skipped'")
    return "\n".join(lines)


def _stopped(run: SessionRun, signum: int, stage: str) -> None:
    """Mark ``run`` interrupted by ``signum`` in ``stage`` (if the reading was not)."""
    if not run.interrupted:
        run.interrupted = signum or signal.SIGINT
        run.problems.append(f"interrupted ({signal.Signals(run.interrupted).name}) while "
                            f"{stage}: no figures, no results bag")


def analyse_bag(
    bag: str | Path,
    out_dir: str | Path,
    settings: AnalysisSettings,
    *,
    progress: Callable[[int], None] | None = None,
    figures: bool = True,
    stop: Callable[[], int] | None = None,
    stage: Callable[[str], None] | None = None,
) -> BagOutcome:
    """Analyse ``bag`` into ``out_dir``; never raises for a bad bag (the outcome says).

    ``stop`` (polled while reading; a signal number to stop) makes a partial report, as
    does a signal during the detector or the figures (:func:`interrupt.abortable`) or
    before the report is committed. ``stage(name)`` is told each stage as it begins.
    """
    bag, out_dir = Path(bag), Path(out_dir)
    files: ReportFiles | None = None
    tell = stage or (lambda _name: None)
    poll = stop or (lambda: 0)
    try:
        files = ReportFiles(out_dir)
        results = files.path(RESULTS_DIR)
        tell("reading")
        run = run_session(bag, settings, sink=functools.partial(ResultsWriter, results,
                                                                settings.config),
                          progress=progress, stop=stop)
        observed = None
        drawn: list[Path] = []
        where = "observing the chatter"
        try:
            with contextlib.ExitStack() as abortable:
                if stop is not None:  # a signal raises Interrupted here, whatever is running
                    abortable.enter_context(interrupt.abortable())
                if not run.interrupted:
                    tell(where)
                    observed = observe_run(run)
                    # the raw signals are the largest thing the run holds, and nothing
                    # after the detector reads them: let them go before the figures
                    run.signals = {}
                    return_freed_memory()
                if figures and run.rows and not run.interrupted:
                    where = "drawing the figures"
                    tell(where)
                    # matplotlib is loaded here, not with the module: only a report that draws
                    from chatter_monitor.bag.figures import write_figures

                    drawn = write_figures(run, observed, files.tmp)
        except interrupt.Interrupted:
            _stopped(run, interrupt.requested(), where)
        if observed is None:  # stopped before the detector ran, or in it
            observed = with_verdict(ObservedChatter(
                {}, (), detector_settings(run), dict.fromkeys(
                    run.signals, "not observed: the run was interrupted")),
                verdict_intervals(run))
        run.signals = {}  # (interrupted before the detector had them)
        tell("writing the report")
        write_timeline(files.path("timeline.csv"), run, observed)
        if (signum := poll()):  # come while the report was written: it is the partial one
            _stopped(run, signum, "writing the report")
        outputs = {"summary": SUMMARY, "timeline": "timeline.csv"}
        if not run.interrupted:
            outputs["results"] = f"{RESULTS_DIR}/{ResultsWriter.mcap_name(results)}"
            if write_parameters(files.path(PARAMETERS_FILE), run.parameters):
                outputs["motorcycle_parameters"] = PARAMETERS_FILE
            outputs.update((p.stem, p.name) for p in drawn)
        summary = summarise(run, observed, outputs)
        summary["results_counts"] = run.sink_counts if not run.interrupted else {}
        # which of the changes are --change's (the rest are the bag setup's)
        summary["config"]["motorcycle_parameters"]["command_line_changes"] = settings.changes
        write_summary(files.path(SUMMARY), summary)
        files.commit(name.split("/")[0] for name in outputs.values())  # results/ as a whole
    except BaseException as err:  # also a second signal (KeyboardInterrupt): nothing half-named
        if files is not None:
            files.discard()
        if not isinstance(err, BagError):
            raise
        # no report: nothing of the bag could be analysed (a storage that cannot be opened)
        return BagOutcome(str(bag), str(out_dir), EXIT_BAD_INPUT, str(err))
    if run.interrupted:
        code = exit_status(run.interrupted)
    else:
        code = EXIT_OK if run.complete else EXIT_INCOMPLETE
    return BagOutcome(str(bag), str(out_dir), code,
                      None if run.complete else "; ".join(run.problems), headline(summary),
                      interrupted=bool(run.interrupted))
