"""The page of a characterization report (schema ``inskit.characterization/1``): the log and its
quality, the Allan deviation per sensor, the noise terms, the paper's table, the model and its
check, the guidance and the export snippets.

The model and the exports come from the library's reader (:func:`inskit.characterization.reportfile.model_from_report`) and
the exporters themselves (:func:`inskit.export.export`), so the snippets are what
``inskit export-ekf-config`` writes for the same report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from ..errors import InskitError
from ..export import export
from ..characterization.reportfile import model_from_report
from ..model.imu import ImuErrorModel
from ..units import DEG_PER_RAD
from .figures import figure_png
from .curves import SENSOR_NAMES, adev_plot_spec
from .page import Page, esc, key_unit, kv_rows, num, png_figure, qty_cell, table

__all__ = ["TERM_ORDER", "model_table", "report_page", "snippets"]

TERM_ORDER = (("white", "N", "angle/velocity random walk"), ("bias_instability", "B", "bias instability"),
              ("random_walk", "K", "rate random walk"), ("quantization", "Q", "quantization"),
              ("ramp", "R", "rate ramp"))
#: the snippets the page carries: (format, title, the command that writes the same file)
SNIPPETS = (("kalibr", "Kalibr imu.yaml", "inskit export-ekf-config REPORT --format kalibr"),
            ("px4", "PX4 EKF2 parameters (QGroundControl .params), default step EKF2_PREDICT_US = 10000",
             "inskit export-ekf-config REPORT --format px4"),
            ("ardupilot", "ArduPilot EKF3 parameters (.param), its own step at a 400 Hz loop",
             "inskit export-ekf-config REPORT --format ardupilot"))


def _g(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, Mapping) or k not in d:
            return default
        d = d[k]
    return d


def _verdict(word: str) -> str:
    cls = word if word in ("pass", "fail", "static", "moving") else "other"
    return f'<span class="verdict {cls}">{esc(word)}</span>'


def _warnings(items) -> str:
    return "".join(f'<p class="warn">{esc(w)}</p>' for w in items or ())


def _quality(doc: Mapping) -> str:
    src = doc.get("source") or {}
    q = src.get("quality") or {}
    gaps = q.get("gaps") or {}
    sat = q.get("saturated") or {}
    temp = q.get("temp_span_c")
    rows = [
        ("file", f"<td>{esc(src.get('path') or '(in memory)')}</td>"),
        ("format, sensor", f"<td>{esc(src.get('format'))}, {esc(src.get('sensor'))}</td>"),
        ("samples analysed", qty_cell(src.get("samples"), path="source/samples")),
        ("sample rate", qty_cell(src.get("sample_rate_hz"), "Hz", path="source/sample_rate_hz")),
        ("duration", qty_cell(src.get("duration_s"), "s", path="source/duration_s")),
        ("rate from", f"<td>{esc(q.get('rate_source'))}</td>"),
        ("time base", f"<td>{esc(q.get('timestamp_kind'))}: {esc(q.get('policy'))}</td>"),
        ("gaps", f'<td class="num">{esc(gaps.get("count", 0))} (largest {num(gaps.get("largest_s"))} s, '
                 f'{esc(gaps.get("missing_samples", 0))} samples missing)</td>'),
        ("stamp jitter (RMS)", qty_cell(q.get("jitter_s"), "s", path="source/quality/jitter_s")),
        ("largest latency", qty_cell(q.get("max_latency_s"), "s", path="source/quality/max_latency_s")),
        ("stamps back / duplicated / non-finite samples",
         f'<td class="num">{esc(q.get("non_monotonic"))} / {esc(q.get("duplicated"))} / {esc(q.get("non_finite"))}</td>'),
        ("saturated samples", "<td>" + (esc(", ".join(f"{k} {v}" for k, v in sat.items())) or "—") + "</td>"),
        ("temperature span", qty_cell(temp, "°C", path="source/quality/temp_span_c") if temp is not None
         else "<td>no temperature in the log</td>"),
        ("MAVLink packets lost", "<td>—</td>" if q.get("packet_loss") is None
         else qty_cell(q.get("packet_loss"), path="source/quality/packet_loss")),
    ]
    out = table(("", ""), [(k, v) for k, v in rows], cls="kv")
    gl = gaps.get("list") or []
    if gl:
        out += table(("gap at sample", "at t [s]", "length [s]", "missing samples"),
                     [(str(g.get("index")), num(g.get("t_s")), num(g.get("duration_s")), str(g.get("missing_samples")))
                      for g in gl], caption=f"gaps (first {len(gl)})")
    out += _warnings(q.get("warnings"))
    details = src.get("details")
    if details:
        out += ("<details><summary>what the reader found in the file</summary>"
                + table(("", ""), kv_rows(details, root="source/details/"), cls="kv") + "</details>")
    return out


def _timeline(st: Mapping, duration_s) -> str:
    """The motion panel: the log's time axis with its static (green) and moving (red) stretches;
    the analysed ones underlined. An inline SVG, so it shows without JavaScript and in print."""
    if not duration_s:
        return ""
    w, h = 900.0, 46.0
    x = lambda t: 10 + (w - 20) * max(0.0, min(1.0, float(t) / float(duration_s)))  # noqa: E731
    rects = []
    for s in st.get("static") or []:
        rects.append(f'<rect x="{x(s["t_start_s"]):.1f}" y="6" width="{max(0.5, x(s["t_stop_s"]) - x(s["t_start_s"])):.1f}" '
                     f'height="18" fill="#6abf69"><title>at rest {num(s["t_start_s"])}-{num(s["t_stop_s"])} s</title></rect>')
    for s in st.get("moving") or []:
        rects.append(f'<rect x="{x(s["t_start_s"]):.1f}" y="6" width="{max(0.5, x(s["t_stop_s"]) - x(s["t_start_s"])):.1f}" '
                     f'height="18" fill="#d9534f"><title>moving {num(s["t_start_s"])}-{num(s["t_stop_s"])} s</title></rect>')
    for s in st.get("used") or []:
        rects.append(f'<rect x="{x(s["t_start_s"]):.1f}" y="27" width="{max(0.5, x(s["t_stop_s"]) - x(s["t_start_s"])):.1f}" '
                     f'height="4" fill="#1b5e20"/>')
    return (f'<svg class="timeline" viewBox="0 0 {w:.0f} {h:.0f}" role="img" '
            f'aria-label="static and moving stretches over the log">'
            f'<rect x="10" y="6" width="{w - 20:.0f}" height="18" fill="#eee"/>{"".join(rects)}'
            f'<text x="10" y="43" font-size="11">0 s</text>'
            f'<text x="{w - 10:.0f}" y="43" font-size="11" text-anchor="end">{num(duration_s)} s</text></svg>')


def _motion(doc: Mapping) -> str:
    st = doc.get("stationarity")
    if not st:
        return "<p>The report does not say whether the log was at rest (written before the check existed).</p>"
    out = (f"<p>Verdict: {_verdict(str(st.get('verdict')))}; analysed: {esc(st.get('selection'))}; "
           f"moving in total {num(st.get('moving_total_s'))} s; window {num(st.get('window_s'))} s.</p>"
           f"<p>{esc(st.get('method'))}</p>")
    # the whole log's time line: the source's duration is what was analysed (a stretch of it, maybe)
    ends = [s.get("t_stop_s") or 0.0 for k in ("static", "moving") for s in st.get(k) or []]
    out += _timeline(st, max([_g(doc, "source", "duration_s") or 0.0] + ends))
    stretches = [("at rest", s) for s in st.get("static") or []] + [("moving", s) for s in st.get("moving") or []]
    stretches.sort(key=lambda p: p[1].get("t_start_s") or 0.0)
    if stretches:
        out += table(("state", "from [s]", "to [s]", "length [s]", "peak rate", "angle turned"),
                     [(w, num(s.get("t_start_s")), num(s.get("t_stop_s")), num(s.get("duration_s")),
                       f"{num(_g(s, 'peak_rate', 'value'))} {_g(s, 'peak_rate', 'unit', default='')}",
                       f"{num(_g(s, 'angle', 'value'))} {_g(s, 'angle', 'unit', default='')}")
                      for w, s in stretches[:50]], caption="stretches")
    thr = {k: v for k, v in st.items() if k in ("threshold", "thresholds", "gyro_noise_rad_s", "accel_noise_m_s2")}
    if thr:
        out += ("<details><summary>noise floors and thresholds of the test</summary>"
                + table(("", ""), kv_rows(thr, root="stationarity/"), cls="kv") + "</details>")
    return out


def _temperature(doc: Mapping) -> str:
    t = doc.get("temperature")
    if not t:
        span = _g(doc, "source", "quality", "temp_span_c")
        return ("<p>No temperature in the log.</p>" if span is None else
                f"<p>Temperature span {num(span)} °C; no bias-against-temperature fit was asked "
                "(<code>--temperature-compensation</code>).</p>")
    out = (f"<p>Span {num(t.get('span_c'))} °C; compensation: {esc(t.get('compensation'))}"
           + (f"; {esc(t['note'])}" if t.get("note") else "") + ".</p>")
    rows = []
    for name, f in (t.get("fits") or {}).items():
        sl, qd = f.get("slope") or {}, f.get("quadratic") or {}
        rows.append((name, qty_cell(sl.get("value"), sl.get("unit"), sigma=sl.get("std"),
                                    path=f"temperature/fits/{name}/slope/value"),
                     qty_cell(qd.get("value"), qd.get("unit"), sigma=qd.get("std"),
                              path=f"temperature/fits/{name}/quadratic/value"),
                     "yes" if qd.get("significant") else "no"))
    if rows:
        out += table(("channel", "bias slope ± 1σ", "quadratic ± 1σ", "quadratic significant"), rows,
                     caption="bias against temperature")
    return out


def _front_end(doc: Mapping) -> str:
    """The sensor's front end (a low-pass, a hold, quantization): a ``front_end`` block per channel (and/or one for
    the log), shown key by key; a number's unit is its key's suffix."""
    blocks = [(name, c["front_end"]) for name, c in (doc.get("channels") or {}).items()
              if isinstance(c.get("front_end"), Mapping)]
    out = ""
    if blocks:
        keys = list(dict.fromkeys(k for _, b in blocks for k in b))
        rows = []
        for name, b in blocks:
            cells = [name]
            for k in keys:
                v = b.get(k)
                unit = key_unit(k)
                if (isinstance(v, (int, float)) and not isinstance(v, bool)) or (v is None and unit):
                    cells.append(qty_cell(v, unit, path=f"channels/{name}/front_end/{k}"))
                elif isinstance(v, Mapping) and "value" in v:
                    cells.append(qty_cell(v.get("value"), v.get("unit"), path=f"channels/{name}/front_end/{k}/value"))
                else:
                    cells.append("—" if v is None else str(v))
            rows.append(cells)
        out += table(["axis"] + [k.replace("_", " ") for k in keys], rows, cls="front-end",
                     caption="the sensor's front end (low-pass, sample-and-hold or quantization) found on each axis")
    fe = doc.get("front_end")
    if fe:
        rows = kv_rows(fe, root="front_end/") if isinstance(fe, Mapping) else [("front_end", f"<td>{esc(fe)}</td>")]
        out += table(("", ""), rows, cls="kv", caption="the sensor's front end")
    return ("<h3>The sensor's front end</h3>" + out) if out else ""


def _gravity(doc: Mapping) -> str:
    st = doc.get("statistics") or {}
    if "accel_mean_norm" not in st:
        return ""
    n, g = st["accel_mean_norm"], st.get("standard_gravity") or {}
    return (f"<p>Gravity check: the mean specific force has norm "
            f"{qty_cell(n.get('value'), n.get('unit'), path='statistics/accel_mean_norm/value', tag='span')} "
            f"(standard gravity {num(g.get('value'))} {esc(g.get('unit'))}).</p>")


def _term_row(ch: str, kind: str, term: Mapping, method: str, label: tuple, base: str) -> list[str]:
    name, sym, words = label
    head = [f"<td>{esc(ch)}</td>", f"<td>{esc(sym)} <span class=\"absent\">{esc(words)}</span></td>",
            f"<td>{esc(method)}</td>"]
    if term.get("value") is None:
        why = term.get("reason") or "absent"
        code = f" ({term['code']})" if term.get("code") else ""
        return head + [f'<td colspan="4" class="absent" data-path="{esc(base)}/value" data-value="">'
                       f"absent: {esc(why)}{esc(code)}</td>"]
    quoted = term.get("quoted") or []
    cells = [qty_cell(q.get("value"), q.get("unit"), sigma=q.get("sigma"), path=f"{base}/quoted/{i}/value")
             for i, q in enumerate(quoted[:2])]
    cells += ["<td></td>"] * (2 - len(cells))
    cells.append(qty_cell(term.get("value"), term.get("unit"), sigma=term.get("sigma"), path=f"{base}/value"))
    tau = term.get("tau_s")
    cells.append(qty_cell(tau, "s", path=f"{base}/tau_s") if tau else "<td>—</td>")
    return head + cells


def _terms(doc: Mapping) -> str:
    out = []
    chans = doc.get("channels") or {}
    for kind in ("gyro", "accel"):
        rows = []
        for ch, c in chans.items():
            if c.get("kind") != kind:
                continue
            for method, block, base in (("graphical", c.get("graphical") or {}, f"channels/{ch}/graphical"),
                                        ("fit", _g(c, "fit", "terms", default={}), f"channels/{ch}/fit/terms")):
                for label in TERM_ORDER:
                    term = block.get(label[0])
                    if term is None or (term.get("value") is None and label[0] in ("quantization", "ramp")):
                        continue  # Q and R are listed only when found (as the printed table does)
                    rows.append(_term_row(ch, kind, term, method, label, f"{base}/{label[0]}"))
        if rows:
            out.append(table(("axis", "term", "method", "quoted unit", "second quoted unit", "SI ± 1σ",
                              "read at tau"), rows, cls="terms", caption=f"{SENSOR_NAMES[kind]} noise terms"))
    fits = [(ch, c.get("fit") or {}) for ch, c in chans.items()]
    out.append(table(("axis", "reduced chi²", "chi²", "dof", "tau range fitted [s]", "left out"),
                     [(ch, qty_cell(f.get("reduced_chi2"), path=f"channels/{ch}/fit/reduced_chi2"),
                       qty_cell(f.get("chi2"), path=f"channels/{ch}/fit/chi2"), str(f.get("dof")),
                       f"{num(f.get('tau_from_s'))} – {num(f.get('tau_to_s'))}",
                       "; ".join(f"{d.get('term')}: {d.get('reason')}" for d in f.get("dropped") or []) or "—")
                      for ch, f in fits], caption="weighted fit of the whole curve"))
    return "".join(out)


def _paper_table(doc: Mapping) -> str:
    """The reference paper's table: slope and end of the -1/2 region N was read from, N at 1 s,
    B with tau1, K and Q (gyro in deg, accelerometer in m/s), as ``inskit characterize --paper``."""
    rows = []
    for ch, c in (doc.get("channels") or {}).items():
        gyro = c.get("kind") == "gyro"
        f = DEG_PER_RAD if gyro else 1.0
        rate, n_unit = ("deg/s", "deg/sqrt(s)") if gyro else ("m/s^2", "m/s/sqrt(s)")
        g = c.get("graphical") or {}
        n, b, k, q = (g.get(t) or {} for t in ("white", "bias_instability", "random_walk", "quantization"))
        # the -1/2 region holding tau = 1 s, where N is read (else the first -1/2 region)
        halves = [r for r in c.get("regions") or [] if r.get("nominal_slope") == -0.5]
        region = next((r for r in halves if (r.get("tau_from_s") or 0) <= (n.get("tau_s") or 1.0) <= (r.get("tau_to_s") or 0)),
                      halves[0] if halves else None)
        rows.append((ch, "—" if region is None else num(region.get("slope")),
                     "—" if region is None else f"{num(region.get('tau_to_s'), 3)} s",
                     "—" if n.get("value") is None else f"{num(n['value'] * f)} {n_unit}",
                     "—" if b.get("value") is None else f"{num(b['value'] * f)} {rate}",
                     "—" if b.get("value") is None or not b.get("tau_s") else f"{num(b['tau_s'], 3)} s",
                     "not determined" if k.get("value") is None else f"{num(k['value'] * f)} {rate}/sqrt(s)",
                     "negligible" if q.get("value") is None else f"{num(q['value'] * f)} {'deg' if gyro else 'm/s'}"))
    return table(("axis", "slope of −1/2 region", "region ends at", "N (tau0 = 1 s)", "B", "tau1", "K", "Q"),
                 rows, cls="paper", caption="the reference paper's table (graphical read-off)")


def _model(doc: Mapping) -> str:
    rows = []
    for ch, c in (doc.get("channels") or {}).items():
        m, chk = c.get("model") or {}, c.get("model_check") or {}
        base = f"channels/{ch}/model"
        gm = "; ".join(f"σ {num(_g(g, 'sigma', 'value'))} {esc(_g(g, 'sigma', 'unit', default=''))}, "
                       f"T {num(g.get('correlation_time_s'))} s" for g in m.get("gauss_markov") or []) or "none"
        wd, rw, qz = (m.get(k) or {} for k in ("white_density", "random_walk_density", "quantization"))
        within = chk.get("within_intervals")
        rows.append((ch, qty_cell(wd.get("value"), wd.get("unit"), path=f"{base}/white_density/value"),
                     f"<td>{gm}</td>",
                     qty_cell(rw.get("value"), rw.get("unit"), path=f"{base}/random_walk_density/value"),
                     qty_cell(qz.get("value"), qz.get("unit"), path=f"{base}/quantization/value"),
                     f"{num(m.get('tau_min_s'))} – {num(m.get('tau_max_s'))}",
                     qty_cell(chk.get("worst_ratio"), path=f"channels/{ch}/model_check/worst_ratio"),
                     qty_cell(chk.get("tau_at_worst_s"), "s", path=f"channels/{ch}/model_check/tau_at_worst_s"),
                     "—" if chk.get("fraction_within_interval") is None
                     else f"{100 * chk['fraction_within_interval']:.0f} %",
                     f"<td>{_verdict('pass' if within else 'fail') if within is not None else '—'}</td>",
                     m.get("basis") or ""))
    return ("<p>The error model a filter is given: white noise + first-order Gauss-Markov biases + random "
            "walk (+ quantization), and how its closed-form ADEV follows the measured curve.</p>"
            + table(("axis", "white density N", "Gauss-Markov biases", "random walk K", "quantization Q",
                     "tau range [s]", "worst ratio", "at tau", "inside the intervals", "within", "basis"),
                    rows, cls="model"))


def model_table(imu: ImuErrorModel) -> str:
    """The error model of each channel of ``imu`` (as a filter is given it), read from the model
    object rather than a document: white density, Gauss-Markov biases, random walk, quantization."""
    from ..allan.terms import TERM_UNITS

    rows = []
    for name in imu.names:
        m = imu[name]
        u = TERM_UNITS[m.kind]
        gm = "; ".join(f"σ {num(g.sigma_si)} {esc(m.rate_unit)}, T {num(g.correlation_time_s)} s"
                       for g in m.gauss_markov) or "none"
        rows.append((name, qty_cell(m.white_si_per_sqrt_hz, u["white"]), f"<td>{gm}</td>",
                     qty_cell(m.random_walk_si_per_s_per_sqrt_hz, u["random_walk"]),
                     qty_cell(m.quantization_si_s, u["quantization"]), m.basis))
    return table(("axis", "white density N", "Gauss-Markov biases", "random walk K", "quantization Q", "basis"),
                 rows, cls="model")


def _guidance(doc: Mapping) -> str:
    out = []
    for ch, c in (doc.get("channels") or {}).items():
        items = c.get("guidance") or []
        if items:
            out.append(f"<h3>{esc(ch)}</h3><ul>" + "".join(f"<li>{esc(g)}</li>" for g in items) + "</ul>")
    return "".join(out) or "<p>No advice: the recording resolved every term it could.</p>"


def snippets(imu: ImuErrorModel | None, why: str) -> str:
    """The Kalibr, PX4 and ArduPilot files of ``imu`` as the exporters write them (default options)."""
    if imu is None:
        return f'<p class="warn">No export: {esc(why)}</p>'
    out = ["<p>What <code>inskit export-ekf-config</code> writes for this report (default options); "
           "each file's comment lines state the conversion used (continuous density to per-step "
           "standard deviation at the filter's step, the axis rule, the source of each number).</p>"]
    for fmt, title, cmd in SNIPPETS:
        try:
            res = export(imu, fmt)
        except InskitError as exc:
            out.append(f"<h3>{esc(title)}</h3><p class=\"warn\">not exported: {esc(exc)}</p>")
            continue
        warns = ("" if not res.warnings else '<ul class="warn">' + "".join(f"<li>{esc(w)}</li>" for w in res.warnings)
                 + "</ul>")
        # the exporter's own header lines that say how each value was obtained ("VALUE <- FORMULA")
        conv = [ln[2:] for ln in res.text.splitlines() if ln.startswith("# ") and " <- " in ln]
        conv_html = ("" if not conv else "<p>Conversions used:</p><ul class=\"conversions\">"
                     + "".join(f"<li><code>{esc(c)}</code></li>" for c in conv) + "</ul>")
        out.append(f"<h3>{esc(title)}</h3><p><code>{esc(cmd)}</code></p>" + conv_html + warns
                   + f'<pre class="snippet" data-format="{esc(fmt)}">{esc(res.text)}</pre>')
    return "".join(out)


def report_page(doc: Mapping, *, source: str | None = None) -> Page:
    """The page of a characterization report ``doc`` (a dict as :func:`read_report` returns);
    ``source`` is the report's path, if it came from a file."""
    src = doc.get("source") or {}
    name = Path(src.get("path") or "in-memory log").name
    page = Page(title=f"IMU characterization: {name}", kind="characterization")
    page.facts = [("log", name), ("rate", f"{num(src.get('sample_rate_hz'))} Hz"),
                  ("duration", f"{num(src.get('duration_s'))} s"),
                  ("at rest", str(_g(doc, "stationarity", "verdict", default="not assessed"))),
                  ("report", source or "(not written)"), ("created", str(doc.get("created"))),
                  ("inskit", str(doc.get("inskit_version"))), ("schema", str(doc.get("schema")))]
    try:
        imu, why = model_from_report(dict(doc), report_path=source), ""
    except InskitError as exc:  # a report whose model cannot be read: the page still shows the rest
        imu, why = None, str(exc)
    models = {n: imu[n] for n in imu.names} if imu is not None else {}
    page.section("log", "The log and its quality",
                 _quality(doc) + "<h3>At rest or not</h3>" + _motion(doc) + "<h3>Temperature</h3>"
                 + _temperature(doc) + _front_end(doc) + _gravity(doc) + _warnings(doc.get("warnings")))
    chans = doc.get("channels") or {}
    conf = _g(doc, "options", "confidence")
    specs = [s for s in (adev_plot_spec(k, chans, models, conf) for k in ("gyro", "accel")) if s is not None]
    plots = "".join(page.plot(spec) for spec in specs)
    fig = png_figure(figure_png(specs), "Allan deviation of each axis", "Allan deviation of each axis with its "
                     "intervals (error bars), the weighted fit (solid), the filter model (dotted) and the "
                     "graphical read-off points (N at 1 s, B at the minimum, K at 3 s).")
    page.section("adev", "Allan deviation", plots + fig.replace('class="static-plot"', 'class="static-plot js-hide"'))
    page.section("terms", "Noise terms", _terms(doc) + _paper_table(doc))
    page.section("model", "The filter model and its check", _model(doc))
    page.section("guidance", "Guidance", _guidance(doc))
    page.section("exports", "Exports", snippets(imu, why))
    return page
