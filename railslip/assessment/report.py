"""The self-contained HTML report of an assessment (``report.html``).

Built with the standard library (``html.escape``; no template engine, so the base
install needs nothing more) and matplotlib for the figures, which are inlined as
base64 PNG (``data:`` URLs): the file opens anywhere, offline, with no external URL.
Per scenario run, one figure: a row per controller, columns speeds (true, estimated,
wheels), slip ratios, brake cylinder pressure (or the EP actuator's torque), the WSP
valve state (when the brake has valves), and the used against the available adhesion.
"""
import base64
import datetime
import html
import io
import math

import numpy as np

from .metrics import AXLE_METRICS

MAX_POINTS = 600
"""Samples per line in a figure (the series are thinned evenly to at most this)."""

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:24px;
color:#1b1f24;max-width:1500px}
h1{font-size:1.6em;margin-bottom:0.2em} h2{margin-top:1.6em;border-bottom:1px solid #ccd;
padding-bottom:4px} h3{margin-bottom:0.3em}
table{border-collapse:collapse;margin:8px 0 16px 0;font-size:0.86em}
th,td{border:1px solid #d0d4da;padding:3px 7px;text-align:right}
th{background:#eef1f5} td.l,th.l{text-align:left}
.pass{color:#0a7a2f;font-weight:600} .fail{color:#b3001b;font-weight:700}
.na{color:#777} .note{color:#555;font-size:0.9em}
img.fig{max-width:100%;border:1px solid #e2e5ea;margin:6px 0}
nav a{margin-right:10px}
"""


def _fmt(x, digits=4):
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    try:
        f = float(x)
    except (TypeError, ValueError):
        return html.escape(str(x))
    if math.isnan(f):
        return "&ndash;"
    if f != 0 and (abs(f) >= 1e5 or abs(f) < 1e-3):
        return f"{f:.3g}"
    return f"{f:.{digits}g}"


def _mark(passed):
    if passed is None:
        return '<span class="na">n/a</span>'
    return '<span class="pass">&#10004; pass</span>' if passed else \
        '<span class="fail">&#10008; FAIL</span>'


def _thin(n):
    step = max(1, int(math.ceil(n / MAX_POINTS)))
    return slice(None, None, step)


def figure_png(outcomes):
    """One PNG (bytes) for the outcomes of one scenario run (a row per controller)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = len(outcomes)
    has_valves = any("wsp_state" in o.result.series["axles"] for o in outcomes)
    cols = 5 if has_valves else 4
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols, 2.5 * rows + 0.4), squeeze=False,
                             sharex=True)
    for r, o in enumerate(outcomes):
        res = o.result
        s = res.series
        a = s["axles"]
        k = _thin(len(s["time_s"]))
        t = s["time_s"][k]
        n = res.axle_count
        colors = plt.cm.viridis(np.linspace(0, 0.85, n))
        radius = [res.scenario.axle_values(i)["wheel_radius"] for i in range(n)]
        ax = axes[r]
        ax[0].plot(t, s["speed_m_s"][k] * 3.6, "k", lw=1.6, label="true")
        ax[0].plot(t, s["speed_estimate_m_s"][k] * 3.6, "r--", lw=1.1, label="estimate")
        for i in range(n):
            ax[0].plot(t, a["wheel_speed_rad_s"][k, i] * radius[i] * 3.6, color=colors[i],
                       lw=0.6)
        ax[0].set_ylabel(f"{o.controller}\nspeed [km/h]")
        ax[0].legend(fontsize=7, loc="upper right")
        for i in range(n):
            ax[1].plot(t, a["slip_ratio"][k, i], color=colors[i], lw=0.7, label=f"axle {i + 1}")
        ax[1].set_ylabel("slip ratio [-]")
        ax[1].set_ylim(-0.02, 1.02)
        ax[1].legend(fontsize=6, loc="upper right", ncol=2)
        if "cylinder_pressure_Pa" in a:
            for i in range(n):
                ax[2].plot(t, a["cylinder_pressure_Pa"][k, i] / 1e5, color=colors[i], lw=0.7)
            ax[2].set_ylabel("cylinder pressure [bar]")
        else:
            for i in range(n):
                ax[2].plot(t, a["brake_torque_Nm"][k, i] / 1e3, color=colors[i], lw=0.7)
            ax[2].set_ylabel("brake torque [kN m] (EP)")
        c = 3
        valve_ax = ax[3] if has_valves else None
        if has_valves:
            if "wsp_state" in a:
                for i in range(n):
                    ax[3].step(t, a["wsp_state"][k, i] + 0.08 * i, where="post",
                               color=colors[i], lw=0.7)
                ax[3].set_yticks([0, 1, 2, 3], ["apply", "hold", "vent", "lockout"])
                ax[3].set_ylim(-0.2, 3.5)
                ax[3].set_ylabel("WSP valve state")
            else:
                ax[3].text(0.5, 0.5, "no valves (EP actuator)", ha="center", va="center",
                           transform=ax[3].transAxes, fontsize=8)
                ax[3].set_yticks([])
            c = 4
        for i in range(n):
            ax[c].plot(t, a["adhesion_coefficient"][k, i], color=colors[i], lw=0.6)
            ax[c].plot(t, o.available[k, i], color=colors[i], lw=1.0, ls=":")
        ax[c].set_ylabel("mu used (-), available (:)")
        for x in ax:
            x.grid(alpha=0.3)
            x.tick_params(labelsize=7)
            x.yaxis.label.set_size(8)
            if x is not valve_ax:
                x.yaxis.set_major_locator(MaxNLocator(4))
            x.xaxis.set_major_locator(MaxNLocator(5))
        if r == rows - 1:
            for x in ax:
                x.set_xlabel("time [s]", fontsize=8)
    fig.suptitle(outcomes[0].run, fontsize=11)
    fig.subplots_adjust(left=0.06, right=0.99, top=1 - 0.45 / (2.5 * rows + 0.4),
                        bottom=0.5 / (2.5 * rows + 0.4) + 0.02, wspace=0.32, hspace=0.25)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=72)
    plt.close(fig)
    return buf.getvalue()


def _summary_table(result):
    keys = [("stopping_distance_m", "stop [m]"), ("reference_distance_m", "reference [m]"),
            ("distance_extension", "extension"), ("adhesion_utilisation", "utilisation"),
            ("peak_slip_ratio", "peak slip"), ("slide_time_s", "slide [s]"),
            ("wheel_lock_events", "locks"), ("dump_cycles", "dump cycles"),
            ("longest_vent_s", "longest vent [s]"), ("air_vented_kg", "air [kg]"),
            ("estimator_max_error_kmh", "v_ref error [km/h]")]
    out = ['<table id="summary"><tr><th class="l">scenario run</th><th class="l">controller'
           '</th>' + "".join(f"<th>{html.escape(h)}</th>" for _, h in keys) +
           '<th class="l">result</th><th class="l">failed criteria</th></tr>']
    for o in result.outcomes:
        failed = ", ".join(c["criterion"] for c in o.checks if c["passed"] is False)
        out.append(f'<tr><td class="l"><a href="#{html.escape(o.run)}">{html.escape(o.run)}'
                   f'</a></td><td class="l">{html.escape(o.controller)}</td>' +
                   "".join(f"<td>{_fmt(o.vehicle[k])}</td>" for k, _ in keys) +
                   f'<td class="l">{_mark(o.passed)}</td><td class="l">'
                   f'{html.escape(failed)}</td></tr>')
    out.append("</table>")
    return "\n".join(out)


def _criteria_table(result):
    out = ['<table><tr><th class="l">criterion</th><th class="l">metric</th><th class="l">'
           'scope</th><th class="l">bound</th><th class="l">scenarios</th><th class="l">'
           'provenance</th></tr>']
    for c in result.criteria.items:
        out.append(f'<tr><td class="l">{html.escape(c.id)}</td><td class="l">'
                   f'{html.escape(c.metric)}</td><td class="l">{c.scope}</td><td class="l">'
                   f'{html.escape(c.bound())}</td><td class="l">'
                   f'{html.escape(", ".join(c.scenarios))}</td><td class="l">'
                   f'{html.escape(c.provenance)}</td></tr>')
    out.append("</table>")
    return "\n".join(out)


def _run_section(run, outcomes, suite):
    first = outcomes[0]
    scenario = next(s for s in suite.scenarios if s.name == first.scenario)
    parts = [f'<section class="scenario" id="{html.escape(run)}">',
             f"<h2>{html.escape(run)}</h2>",
             f'<p class="note">{html.escape(scenario.checks)} &mdash; initial speed '
             f'{first.speed_kmh:g} km/h; reference stop {first.reference.distance:.1f} m in '
             f'{first.reference.time:.1f} s'
             f'{" (brake demand cap binding)" if first.reference.capped else ""}.</p>']
    cols = ["axle", *AXLE_METRICS]
    for o in outcomes:
        parts.append(f"<h3>{html.escape(o.controller)}: {_mark(o.passed)} &mdash; stop "
                     f"{_fmt(o.vehicle['stopping_distance_m'])} m, {o.result.message}</h3>")
        parts.append("<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in cols) +
                     "</tr>")
        for i, a in enumerate(o.axles):
            parts.append(f"<tr><td>axle {i + 1}</td>" + "".join(
                f"<td>{_fmt(a[c])}</td>" for c in cols[1:]) + "</tr>")
        parts.append("</table>")
        if o.checks:
            parts.append('<table><tr><th class="l">criterion</th><th class="l">bound</th>'
                         '<th>value</th><th class="l">result</th></tr>')
            for c in o.checks:
                parts.append(f'<tr><td class="l">{html.escape(c["criterion"])} '
                             f'({html.escape(c["metric"])}, {c["scope"]})</td><td class="l">'
                             f'{html.escape(c["bound"])}</td><td>{_fmt(c["value"])}</td>'
                             f'<td class="l">{_mark(c["passed"])}</td></tr>')
            parts.append("</table>")
    png = base64.b64encode(figure_png(outcomes)).decode("ascii")
    parts.append(f'<img class="fig" alt="figures of {html.escape(run)}" '
                 f'src="data:image/png;base64,{png}">')
    parts.append("</section>")
    return "\n".join(parts)


def render(result):
    """The report as an HTML string."""
    groups = {}
    for o in result.outcomes:
        groups.setdefault(o.run, []).append(o)
    n_pass = sum(1 for o in result.outcomes if o.passed is True)
    n_fail = sum(1 for o in result.outcomes if o.passed is False)
    veh = result.outcomes[0].result.scenario if result.outcomes else None
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    head = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>railslip assessment</title><link rel=\"icon\" href=\"data:,\"><style>{_CSS}</style></head><body>",
            "<h1>railslip assessment</h1>",
            f'<p class="note">{when}; controllers: {html.escape(", ".join(result.controllers))};'
            f' suite: {html.escape(result.suite.source)}; criteria: '
            f'{html.escape(result.criteria.source)}; '
            + (f"vehicle: {veh.vehicle.axle_count} axles, {veh.vehicle.mass:.0f} kg, estimator "
               f"{html.escape(veh.estimator.kind)}; " if veh else "")
            + f"{len(result.outcomes)} runs in {result.elapsed_s:.1f} s: "
            f'<span class="pass">{n_pass} passed</span>, <span class="fail">{n_fail} failed'
            f"</span>.</p>",
            '<p class="note">Adhesion utilisation &ge; 0.85 on low adhesion is the figure '
            "secondary sources attribute to UIC 541-05; it is UNVERIFIED against the "
            "standard's text. Every other bound is reconstructed (docs/assessment.md).</p>",
            "<nav>" + "".join(f'<a href="#{html.escape(r)}">{html.escape(r)}</a>'
                              for r in groups) + "</nav>",
            "<h2>Summary</h2>", _summary_table(result),
            "<h2>Criteria</h2>", _criteria_table(result)]
    body = [_run_section(run, outs, result.suite) for run, outs in groups.items()]
    return "\n".join(head + body + ["</body></html>"])


def write_report(result, path):
    """Write :func:`render` to ``path`` (UTF-8)."""
    text = render(result)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path
