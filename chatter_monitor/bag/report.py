"""The session report: ``summary.json`` and ``timeline.csv``, from a run and the observation.

Keys and columns: docs/offline_analysis.md. Times are seconds since the bag's first message
(``*_s``); absolute ones are ns (``*_ns``).
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.bag.chatter import intervals_above
from chatter_monitor.bag.cycles import OBSERVED_FIELDS
from chatter_monitor.bag.pipeline import CYCLE_FIELDS, OP_FIELDS
from chatter_monitor.health import Level
from chatter_monitor.model import MODE_NAMES
from chatter_monitor.model.risk import risk_basis, uncertain_inputs, uncertain_parameters

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator
    from pathlib import Path

    from numpy.typing import NDArray

    from chatter_monitor.bag.chatter import ObservedChatter
    from chatter_monitor.bag.pipeline import GroundTruth, SessionRun

__all__ = [
    "GROUND_TRUTH_FIELDS",
    "SUMMARY_VERSION",
    "TIMELINE_COLUMNS",
    "ground_truth_errors",
    "model_vs_observed",
    "observed_mode_summary",
    "observed_windows",
    "predicted_intervals",
    "settling_intervals",
    "summarise",
    "write_summary",
    "write_timeline",
]

SUMMARY_VERSION = 2
"""The version of summary.json's layout."""
GROUND_TRUTH_FIELDS = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz", "yaw_rate")
"""Operating-point fields compared with the ground truth when the bag has it."""

_MODE_COLUMNS = tuple(f"{m}_{q}" for m in MODE_NAMES
                      for q in ("frequency_hz", "damping_ratio", "real_part"))
_OBSERVED_COLUMNS = (*(f"observed_{f}" for f in OBSERVED_FIELDS), "observed_mode",
                     "observed_window_end_s", "observed_chatter")
TIMELINE_COLUMNS = ("time_s", "t_ns", "level", "status", "quasistatic", *OP_FIELDS,
                    *_MODE_COLUMNS, "critical_speed", "speed_margin", "chatter_risk",
                    "crossing", *_OBSERVED_COLUMNS)
"""timeline.csv's fixed columns; then ``observed_<signal>_amplitude`` per observed signal
and ``true_<field>`` per ground-truth field, when there are any."""

_SETTLE_S = 1.0  # s after the first estimate before comparing with the ground truth


def _t(x: float | None) -> float | None:
    return None if x is None else round(float(x), 4)


def _spans(intervals: Iterable[tuple[float, float]]) -> list[list[float | None]]:
    return [[_t(a), _t(b)] for a, b in intervals]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def predicted_intervals(run: SessionRun) -> tuple[tuple[float, float], ...]:
    """Cycles at ERROR (the model says the driveline is unstable), as intervals (s)."""
    if not run.rows:
        return ()
    t = run.times_s()
    return intervals_above(t, run.column("level") == int(Level.ERROR), 0.0,
                           1.5 / run.rate_hz)


def settling_intervals(run: SessionRun) -> tuple[tuple[float, float], ...]:
    """Cycles the estimator had not settled for (``settling``), as intervals (s).

    They are not analysed, so no figure, onset or level of the prediction comes from them.
    """
    if not run.rows:
        return ()
    return intervals_above(run.times_s(), run.column("status") == "settling", 0.0,
                           1.5 / run.rate_hz)


def _extreme(run: SessionRun, t: NDArray, name: str, largest: bool) -> dict[str, Any] | None:
    x = run.column(name)
    ok = np.isfinite(x)
    if not np.any(ok):
        return None
    idx = np.flatnonzero(ok)
    k = int(idx[np.argmax(x[ok])] if largest else idx[np.argmin(x[ok])])
    row = run.rows[k]
    return {"value": float(x[k]), "time_s": _t(t[k]), "speed": _finite(row.speed),
            "roll_deg": _finite(math.degrees(row.roll)), "fz": _finite(row.fz),
            "level": Level(row.level).name}


def _critical_speed_vs_roll(run: SessionRun, bin_deg: float = 1.0) -> list[dict[str, Any]]:
    roll = np.degrees(run.column("roll"))
    crit = run.column("critical_speed")
    speed = run.column("speed")
    ok = np.isfinite(roll) & np.isfinite(crit)
    if not np.any(ok):
        return []
    bins = np.round(roll[ok] / bin_deg) * bin_deg
    out = []
    for b in np.unique(bins):
        sel = bins == b
        out.append({"roll_deg": float(b), "critical_speed": float(np.median(crit[ok][sel])),
                    "critical_speed_min": float(np.min(crit[ok][sel])),
                    "speed": float(np.median(speed[ok][sel])), "cycles": int(sel.sum())})
    return out


def ground_truth_errors(run: SessionRun, delay_s: float = 0.0) -> dict[str, Any] | None:
    """Estimated minus true operating point over the session, per field.

    From ``_SETTLE_S`` after the first estimate, settling cycles left out; ``delay_s``
    compares each estimate with the truth that long before (the estimator's low-pass delay).
    None without a ground truth.
    """
    gt = run.ground_truth
    if gt is None or not run.rows:
        return None
    t_ns = run.column("t_ns").astype(float)
    have = np.isfinite(run.column("speed"))
    if not np.any(have):
        return None
    first = t_ns[np.flatnonzero(have)[0]]
    use = have & (t_ns >= first + _SETTLE_S * 1e9) & (t_ns - delay_s * 1e9 >= gt.t_ns[0]) & (
        t_ns <= gt.t_ns[-1]) & (run.column("status") != "settling")
    fields: dict[str, Any] = {}
    for j, label in enumerate(gt.labels):
        if label not in GROUND_TRUTH_FIELDS or not np.any(use):
            continue
        truth = np.interp(t_ns[use] - delay_s * 1e9, gt.t_ns.astype(float), gt.values[:, j])
        err = run.column(label)[use] - truth
        err = err[np.isfinite(err)]
        if err.size == 0:
            continue
        fields[label] = {"mean": float(np.mean(err)), "rms": float(np.sqrt(np.mean(err ** 2))),
                         "max_abs": float(np.max(np.abs(err))),
                         "true_range": [float(np.min(truth)), float(np.max(truth))]}
    return {"cycles_compared": int(np.count_nonzero(use)), "delay_s": delay_s,
            "fields": fields}


class ObservedWindows(NamedTuple):
    """The distinct fits of the observed mode over a session: one per window, usable or not.

    A fit is reused by the cycles until the next update instant, so a window's figures are
    taken once, at the first cycle that has them.
    """

    cycle: NDArray
    """index of the first cycle with each window"""
    end_s: NDArray
    """window end, s since the bag's start"""
    usable: NDArray
    """bool"""
    status: NDArray
    """the ``observed_mode`` text (object)"""


def observed_windows(run: SessionRun) -> ObservedWindows:
    """The session's distinct observed-mode windows (:class:`ObservedWindows`)."""
    if not run.rows:
        empty = np.zeros(0)
        return ObservedWindows(empty.astype(np.int64), empty, empty.astype(bool),
                               empty.astype(object))
    end = run.column("observed_window_end_ns")
    new = np.r_[True, end[1:] != end[:-1]] & (end >= 0)
    first = np.flatnonzero(new)
    status = run.column("observed_mode")[first]
    return ObservedWindows(first, (end[first] - run.info.start_ns) * 1e-9,
                           status == "ok", status)


def _stats(x: NDArray) -> dict[str, float | None]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"median": None, "min": None, "max": None}
    return {"median": float(np.median(x)), "min": float(np.min(x)), "max": float(np.max(x))}


def _median(x: NDArray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else None


def _unusable_reason(status: str) -> str:
    """A status text without its figures: "window not full (1.2 of 4.0 s)" -> "window not full"."""
    return status.split(" (")[0].split(":")[0]


def observed_mode_summary(run: SessionRun) -> dict[str, Any]:
    """summary.json ``observed_mode``: the estimator's settings and per-window statistics."""
    st = run.settings.config.observed_mode
    w = observed_windows(run)
    k = w.cycle[w.usable]
    figures: dict[str, Any] = {}
    for name in ("frequency_hz", "damping_ratio", "real_part"):
        figures[name] = {**_stats(run.column(f"observed_{name}")[k]),
                         "median_se": _median(run.column(f"observed_{name}_se")[k])}
    amplitude = run.column("observed_amplitude")[k]
    first_usable = w.end_s[w.usable][0] if k.size else None
    return {
        "settings": {"window_s": st.window_s, "band_hz": list(st.band_hz),
                     "update_hz": st.update_hz, "channels": list(st.channels)},
        "windows": int(w.cycle.size),
        "usable_windows": int(k.size),
        "first_usable_s": _t(first_usable),
        "unusable": dict(Counter(_unusable_reason(str(x)) for x in w.status[~w.usable])),
        **figures,
        "amplitude": _stats(amplitude),
        "chatter_observed_cycles": int(np.count_nonzero(run.column("observed_chatter")))
        if run.rows else 0,
    }


def model_vs_observed(run: SessionRun) -> dict[str, Any]:
    """summary.json ``model_vs_observed``: observed minus predicted over the usable windows.

    Each window is set against the model's figures at the cycle nearest its centre (a
    window of T s stands for the mode T/2 before its end); a window whose cycle there has no
    model figures is left out. Per figure: ``bias`` (mean of observed minus predicted),
    ``rms_se`` (the RMS of that difference in the window's standard errors: about 1 when
    model and data agree within the estimator's uncertainty), ``within_90_percent`` (the
    part within 1.645 se), ``windows`` compared.
    """
    w = observed_windows(run)
    out: dict[str, Any] = {"windows": 0}
    if not run.rows or not np.any(w.usable):
        return out
    window_s = run.settings.config.observed_mode.window_s
    t = run.times_s()
    centre = w.end_s[w.usable] - 0.5 * window_s
    at = np.clip(np.searchsorted(t, centre), 0, t.size - 1)
    k = w.cycle[w.usable]
    compared = 0
    for name in ("frequency_hz", "damping_ratio", "real_part"):
        obs = run.column(f"observed_{name}")[k]
        se = run.column(f"observed_{name}_se")[k]
        pred = run.column(f"driveline_{name}")[at]
        ok = np.isfinite(obs) & np.isfinite(se) & (se > 0.0) & np.isfinite(pred)
        d, z = obs[ok] - pred[ok], (obs[ok] - pred[ok]) / se[ok]
        compared = max(compared, int(ok.sum()))
        out[name] = {"windows": int(ok.sum()),
                     "bias": float(np.mean(d)) if d.size else None,
                     "rms_se": float(np.sqrt(np.mean(z * z))) if z.size else None,
                     "within_90_percent": float(np.mean(np.abs(z) <= 1.645))
                     if z.size else None}
    out["windows"] = compared
    return out


def _observed(observed: ObservedChatter) -> dict[str, Any]:
    st = observed.settings
    signals = {}
    for name, sc in observed.signals.items():
        signals[name] = {
            "unit": sc.unit, "sample_rate_hz": round(sc.sample_rate_hz, 3),
            "onset_s": _t(sc.onset_s), "intervals_s": _spans(sc.intervals),
            "transients_s": _spans(sc.transients), "gaps_s": _spans(sc.gaps),
            "quiet_level": sc.quiet_level, "threshold": sc.threshold,
            "peak_amplitude": sc.peak_amplitude, "peak_time_s": _t(sc.peak_time_s),
        }
    growth = None
    if observed.growth is not None:
        g = observed.growth
        growth = {"signal": g.signal, "window_s": _spans([g.window_s])[0],
                  "frequency_hz": g.frequency_hz, "growth_rate": g.growth_rate}
    return {
        "onset_s": _t(observed.onset_s),
        "onset_rule": observed.onset_rule,
        "intervals_s": _spans(observed.intervals),
        "verdict_intervals_s": _spans(observed.verdict_intervals),
        "envelope_intervals_s": _spans(observed.envelope_intervals),
        "signals": signals, "skipped_signals": observed.skipped, "growth": growth,
        "detector": {"band_hz": list(st.band_hz), "window_s": st.window_s,
                     "quiet_window_s": st.quiet_window_s,
                     "thresholds": dict(st.thresholds),
                     "min_duration_s": st.min_duration_s, "sustain_ratio": st.sustain_ratio,
                     "min_signals": st.min_signals},
    }


def _gap_before(observed: ObservedChatter) -> list[float] | None:
    """The gap in the data the observed onset comes right after, if it does."""
    onset = observed.onset_s
    if onset is None:
        return None
    margin = observed.settings.window_s + 0.1
    for sc in observed.signals.values():
        for a, b in sc.gaps:
            if b <= onset <= b + margin:
                return _spans([(a, b)])[0]
    return None


def _verdict(predicted: float | None, observed: float | None) -> str:
    if predicted is None and observed is None:
        return "no instability predicted, no chatter observed"
    if predicted is None:
        return "chatter observed, not predicted"
    if observed is None:
        return "instability predicted, no chatter observed"
    return ("predicted before it was observed" if predicted <= observed
            else "observed before it was predicted")


def _at(run: SessionRun, t_s: float | None, name: str) -> float | None:
    if t_s is None or not run.rows:
        return None
    t = run.times_s()
    k = int(np.clip(np.searchsorted(t, t_s), 0, len(t) - 1))
    return _finite(run.column(name)[k])


def _rel_s(run: SessionRun, t_ns: int | None) -> float | None:
    return None if t_ns is None else round((t_ns - run.info.start_ns) * 1e-9, 4)


def _messages(run: SessionRun) -> dict[str, Any]:
    out = {}
    for name, a in run.accounts.items():
        out[name] = {
            "type": a.msgtype, "use": a.use, "listed": a.listed, "in_metadata": a.in_metadata,
            "read": a.read, "analysed": a.analysed,
            "skipped": {"lost": a.lost, "undecodable": a.undecodable,
                        "not_analysed": a.not_analysed, "not_read": a.not_read},
            "skipped_total": None if a.lost is None else a.skipped,
            "first_s": _rel_s(run, a.first_ns), "last_s": _rel_s(run, a.last_ns),
        }
    return out


def _skipped(run: SessionRun) -> list[dict[str, Any]]:
    out = [{"topic": k.topic, "type": k.msgtype, "reason": k.reason, "count": k.count,
            "time_range_s": [_rel_s(run, k.start_ns), _rel_s(run, k.end_ns)],
            "time_range_ns": [k.start_ns, k.end_ns]} for k in run.skipped]
    config = run.settings.config
    for role, why in run.inputs_missing.items():  # an input the configuration expects
        topic = config[f"inputs.{role}.topic"]
        if topic not in run.accounts:  # in the bag: its messages are accounted for above
            out.append({"topic": topic, "type": config[f"inputs.{role}.type"],
                        "reason": f"missing: input {role} ({why})", "count": 0,
                        "time_range_s": [None, None], "time_range_ns": [None, None]})
    return out


def _lost_storage(run: SessionRun) -> list[dict[str, Any]]:
    return [{"file": span.file, "byte_offset": span.offset, "kind": span.kind,
             "reason": span.reason,
             "time_range_s": [_rel_s(run, span.start_ns), _rel_s(run, span.end_ns)],
             "messages": None if span.per_topic is None else sum(
                 t.count for t in span.per_topic.values()),
             "per_topic": None if span.per_topic is None else {
                 k: {"count": v.count, "time_range_s": [_rel_s(run, v.first_ns),
                                                         _rel_s(run, v.last_ns)]}
                 for k, v in span.per_topic.items()}}
            for span in run.lost]


_INDEX_NOTES = {
    "metadata.yaml": "listed: metadata.yaml's topics_with_message_count",
    "mcap summary": "listed: the MCAP summary's statistics (channel message counts); no "
                    "metadata.yaml",
    "none": "no index survives (no metadata.yaml, no MCAP summary): listed and lost are "
            "null, the counts are what was read",
}


def summarise(run: SessionRun, observed: ObservedChatter,
              outputs: dict[str, str] | None = None) -> dict[str, Any]:
    """The summary as a JSON-ready dict (keys: docs/offline_analysis.md, 'summary.json')."""
    info = run.info
    t = run.times_s() if run.rows else np.zeros(0)
    levels = run.column("level") if run.rows else np.zeros(0)
    unstable = predicted_intervals(run)
    onset_pred = unstable[0][0] if unstable else None
    # a settling cycle is WARN for want of a verdict, not for one
    judged = run.column("status") != "settling" if run.rows else np.zeros(0, bool)
    warn = np.flatnonzero((levels == int(Level.WARN)) & judged)
    first_warn = float(t[warn[0]]) if warn.size else None
    onset_obs = observed.onset_s
    lead = None if onset_pred is None or onset_obs is None else onset_obs - onset_pred
    statuses = Counter(run.column("status").tolist()) if run.rows else Counter()
    delay = run.settings.config.estimator.delay_s  # the low-pass's low-frequency group delay
    return {
        "summary_version": SUMMARY_VERSION,
        "bag": {"path": str(info.path), "name": info.name, "storage": info.storage,
                "start_time_ns": info.start_ns, "duration_s": round(info.duration_s, 6),
                "message_count": info.message_count},
        "complete": run.complete,
        "interrupted": bool(run.interrupted),
        "problems": run.problems,
        "index": {"source": info.index, "metadata": info.metadata,
                  "note": _INDEX_NOTES.get(info.index, "")},
        "skipped": _skipped(run),
        "lost_storage": _lost_storage(run),
        "inputs_missing": run.inputs_missing,
        "unknown_topics": [{"topic": t, "type": run.accounts[t].msgtype if t in run.accounts
                            else "", "messages": run.read_counts.get(t, 0)}
                           for t in run.unknown_topics],
        "analysed_until_s": _rel_s(run, run.rows[-1].t_ns) if run.rows else None,
        "stopped_at_s": _rel_s(run, run.stopped_at_ns) if run.interrupted else None,
        "setup": run.setup, "setup_source": run.setup_source,
        "config": {"node_parameters": run.settings.config_path,
                   "motorcycle_parameters": {"source": run.parameters.source,
                                             "file": run.parameters.file,
                                             "changes": run.parameters.changes},
                   "rate_hz": run.rate_hz},
        "messages": _messages(run),
        "inputs": run.input_stats,
        "cycles": {"count": len(run.rows), "statuses": dict(statuses),
                   "levels": {lv.name: int(np.count_nonzero(levels == int(lv))) for lv in Level},
                   "estimator_resets": run.estimator_resets,
                   "estimator_gap_restarts": run.estimator_gap_restarts,
                   "settling_s": _spans(settling_intervals(run)),
                   "out_of_order_samples": run.out_of_order},
        "prediction": {
            "onset_s": _t(onset_pred),
            "unstable_intervals_s": _spans(unstable),
            "first_warn_s": _t(first_warn),
            "driveline_frequency_hz_at_onset": _at(run, onset_pred, "driveline_frequency_hz"),
            "driveline_real_part_at_observed_onset": _at(run, onset_obs, "driveline_real_part"),
            "min_speed_margin": _extreme(run, t, "speed_margin", largest=False),
            "min_damping_ratio": _extreme(run, t, "driveline_damping_ratio", largest=False),
            "max_real_part": _extreme(run, t, "driveline_real_part", largest=True),
            "max_chatter_risk": _extreme(run, t, "chatter_risk", largest=True),
            "chatter_risk_basis": {
                "basis": risk_basis(run.parameters.params, run.settings.config.input_sd),
                "parameters": uncertain_parameters(run.parameters.params),
                "inputs": uncertain_inputs(run.settings.config.input_sd)},
        },
        "critical_speed_vs_roll": _critical_speed_vs_roll(run),
        "observed": _observed(observed),
        "observed_mode": observed_mode_summary(run),
        "model_vs_observed": model_vs_observed(run),
        "comparison": {"predicted_onset_s": _t(onset_pred), "observed_onset_s": _t(onset_obs),
                       "lead_time_s": _t(lead),
                       "warn_lead_time_s": _t(None if first_warn is None or onset_obs is None
                                              else onset_obs - first_warn),
                       "verdict": _verdict(onset_pred, onset_obs),
                       "observed_onset_after_gap_s": _gap_before(observed)},
        "level_changes": [{"time_s": _t((c.t_ns - info.start_ns) * 1e-9), "t_ns": c.t_ns,
                           "from": None if c.before is None else c.before.name,
                           "to": c.after.name, "message": c.message}
                          for c in run.level_changes],
        "ground_truth": None if run.ground_truth is None else {
            "errors": ground_truth_errors(run),
            "errors_delay_compensated": ground_truth_errors(run, delay),
        },
        "notes": run.notes,
        "outputs": outputs or {},
        "wall_time_s": round(run.wall_time_s, 3),
    }


def _timeline_names(run: SessionRun, observed: ObservedChatter) -> list[str]:
    """timeline.csv's header: the fixed columns, then the observed and true ones."""
    names = ["time_s", *(f for f in CYCLE_FIELDS if f != "observed_window_end_ns"),
             *(f"observed_{n}_amplitude" for n in observed.signals)]
    if run.ground_truth is not None and run.rows:
        names += [f"true_{label}" for label in run.ground_truth.labels]
    return [*TIMELINE_COLUMNS, *(n for n in names if n not in TIMELINE_COLUMNS)]


def _true_at(gt: GroundTruth, t_ns: NDArray, gt_t: NDArray) -> dict[str, NDArray]:
    """The ground truth at cycle times ``t_ns`` (float), NaN outside its time range.

    Interpolated from the stretch of the ground truth around them only, as np.interp would.
    """
    if t_ns.size == 0:
        return {label: np.zeros(0) for label in gt.labels}
    k0 = max(0, int(np.searchsorted(gt_t, t_ns.min(), side="right")) - 2)
    k1 = min(gt_t.size, int(np.searchsorted(gt_t, t_ns.max(), side="right")) + 2)
    inside = (t_ns >= gt.t_ns[0]) & (t_ns <= gt.t_ns[-1])
    return {label: np.where(inside, np.interp(t_ns, gt_t[k0:k1], gt.values[k0:k1, j]), np.nan)
            for j, label in enumerate(gt.labels)}


def _timeline_chunks(run: SessionRun, observed: ObservedChatter, size: int
                     ) -> Iterator[dict[str, NDArray]]:
    """timeline.csv's columns for ``size`` cycles at a time, in order."""
    gt = run.ground_truth
    gt_t = gt.t_ns.astype(float) if gt is not None else None
    for start in range(0, len(run.rows), size):
        cols: dict[str, NDArray] = {name: run.rows.column(name, start, start + size)
                                    for name in CYCLE_FIELDS}
        t = (cols["t_ns"] - run.info.start_ns) * 1e-9
        cols["time_s"] = t
        end = cols.pop("observed_window_end_ns")
        cols["observed_window_end_s"] = np.where(end >= 0, (end - run.info.start_ns) * 1e-9,
                                                 np.nan)
        cols["level"] = np.asarray([Level(int(v)).name for v in cols["level"]], dtype=object)
        for name, sc in observed.signals.items():
            cols[f"observed_{name}_amplitude"] = np.interp(t, sc.t_s, sc.amplitude,
                                                           left=np.nan, right=np.nan)
        if gt is not None and gt_t is not None:
            for label, values in _true_at(gt, cols["t_ns"].astype(float), gt_t).items():
                cols[f"true_{label}"] = values
        yield cols


def _cells(column: NDArray) -> list[str]:
    """A column's CSV cells: true/false, floats to 9 digits (empty where not finite), text."""
    if column.dtype == bool:
        return ["true" if v else "false" for v in column.tolist()]
    if column.dtype.kind == "f":
        cells = list(map("{:.9g}".format, column.tolist()))
        for k in np.flatnonzero(~np.isfinite(column)).tolist():
            cells[k] = ""
        return cells
    return [_quoted(str(v)) for v in column.tolist()]


def _quoted(text: str) -> str:
    """``text`` as a CSV cell (csv.QUOTE_MINIMAL)."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


_TIMELINE_CHUNK = 1024
"""cycles formatted at once: the timeline is written as it is made, not held whole"""


def write_timeline(path: Path, run: SessionRun, observed: ObservedChatter) -> None:
    """One row per cycle; empty cells where a figure is NaN."""
    names = _timeline_names(run, observed)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(names)
        for cols in _timeline_chunks(run, observed, _TIMELINE_CHUNK):
            # formatted a column at a time, then joined by rows (as the csv module writes
            # them, four times faster)
            f.write("".join(",".join(row) + "\r\n"
                            for row in zip(*(_cells(cols[n]) for n in names), strict=True)))


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    """summary.json (NaN written as null)."""
    def clean(x: Any) -> Any:
        if isinstance(x, float):
            return x if math.isfinite(x) else None
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if isinstance(x, np.generic):
            return clean(x.item())
        return x
    path.write_text(json.dumps(clean(summary), indent=2, default=str) + "\n", encoding="utf-8")
