"""The report of a diff: one self-contained HTML page (images inline as data: URIs, no script,
a Content-Security-Policy that forbids fetching anything) and report.json with the same verdicts.
Every name and value from the user's folders or manifests is HTML-escaped."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from dodgeshade.diff import visuals
from dodgeshade.diff.blobs import largest_blob
from dodgeshade.diff.gates import percent
from dodgeshade.diff.images import align_channels, decode_png, read_bytes
from dodgeshade.diff.metrics import abs_difference, pixel_delta
from dodgeshade.diff.paths import DiffResult, FrameVerdict, shown
from dodgeshade.image_files import encode_png
from dodgeshade.outputs.owned import OwnedFolder

HTML_NAME = "index.html"
JSON_NAME = "report.json"
DEFAULT_LIMIT = 50  # frames shown with pictures; the rest are listed (a page of 1,000 would not open)
_ORDER = {"differ": 0, "new": 1, "missing": 2, "within_tolerance": 3, "identical": 4}

_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 16px; color: #111; background: #fafafa; }
h1 { margin: 0 0 6px; font-size: 22px; } h1.fail { color: #b00020; } h1.ok { color: #1b7f3b; }
h2 { font-size: 17px; margin: 18px 0 6px; }
.frame { background: #fff; border: 1px solid #ccc; padding: 10px; margin: 12px 0; }
.status { font-weight: bold; } .differ, .new, .missing { color: #b00020; } .within_tolerance { color: #8a5a00; }
.pictures { display: flex; flex-wrap: wrap; gap: 10px; align-items: flex-start; }
figure { margin: 0; } figcaption { font-size: 12px; color: #444; }
img { max-width: 290px; height: auto; border: 1px solid #999; image-rendering: pixelated; display: block; }
img.zoom { max-width: 260px; }
table { border-collapse: collapse; margin: 6px 0; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: left; vertical-align: top; }
.fail-gate { color: #b00020; } code { background: #eee; padding: 0 3px; }
"""


def e(value) -> str:
    return html.escape(shown(value), quote=True)


def _img(png: bytes, alt: str, cls: str = "") -> str:
    data = base64.b64encode(png).decode("ascii")
    klass = f' class="{cls}"' if cls else ""
    return f'<img{klass} alt="{e(alt)}" src="data:image/png;base64,{data}">'


def _figure(png: bytes, caption: str, cls: str = "") -> str:
    return f"<figure>{_img(png, caption, cls)}<figcaption>{e(caption)}</figcaption></figure>"


def report_folder(out_dir) -> OwnedFolder:
    """The report's folder as the output policy sees it: only a report writes there
    (dodgeshade.outputs.owned), so a user's index.html is never replaced."""
    return OwnedFolder(out_dir, "dodgeshade diff --report", (HTML_NAME, JSON_NAME), label="--report")


def report_files(result: DiffResult, *, limit: int = DEFAULT_LIMIT) -> dict[str, str]:
    """The report's files, by name: report.json and index.html."""
    return {JSON_NAME: json.dumps(result.as_dict(), indent=2) + "\n", HTML_NAME: render_html(result, limit=limit)}


def write_report(result: DiffResult, out_dir, *, limit: int = DEFAULT_LIMIT) -> Path:
    """Write index.html and report.json into `out_dir` (created if needed; a folder holding other
    files than an earlier report's is refused); returns the page's path."""
    folder = report_folder(out_dir)
    folder.check()
    result.report = folder.path / HTML_NAME
    folder.write_all(report_files(result, limit=limit))
    return result.report


def render_html(result: DiffResult, *, limit: int = DEFAULT_LIMIT) -> str:
    shown_frames = sorted((f for f in result.frames if f.status != "identical"), key=lambda f: _ORDER[f.status])
    verdict = "OK: every frame matches a golden" if result.ok else "FAILED: differences found"
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta http-equiv="Content-Security-Policy" content="default-src \'none\'; img-src data:; style-src '
        "'unsafe-inline'\">",
        f"<title>dodgeshade diff: {e(verdict)}</title><style>{_STYLE}</style></head><body>",
        f'<h1 class="{"ok" if result.ok else "fail"}">{e(verdict)}</h1>',
        f"<p>{e(result.summary())}<br>expected <code>{e(result.expected)}</code>, actual "
        f"<code>{e(result.actual)}</code><br>"
        f"gates: {e(result.gates.describe())}</p>",
        _overrides_html(result),
    ]
    for index, frame in enumerate(shown_frames[:limit]):
        parts.append(_frame_html(index, frame, result.environment))
    rest = shown_frames[limit:]
    if rest:
        parts.append(f"<h2>{len(rest)} more frames not shown with pictures (raise --report-limit)</h2><table>")
        parts += [f'<tr><td class="status {f.status}">{e(f.status)}</td><td>{e(f.message())}</td></tr>' for f in rest]
        parts.append("</table>")
    if not shown_frames:
        parts.append("<p>Every frame is identical to a golden.</p>")
    parts.append(_environment_html(result.environment))
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _overrides_html(result: DiffResult) -> str:
    rows = []
    for override in [result.overrides.folder, *result.overrides.frames.values()]:
        if override is not None:
            changes = ", ".join(f"{k} = {v}" for k, v in override.changes.items())
            rows.append(
                f"<tr><td><code>{e(override.section)}</code></td><td>{e(changes)}</td><td>{e(override.reason)}</td></tr>"
            )
    if not rows:
        return ""
    return (
        f"<p>Overrides from <code>{e(result.overrides.path)}</code>:</p><table><tr><th>section</th><th>gates</th>"
        f"<th>reason</th></tr>{''.join(rows)}</table>"
    )


def _frame_html(index: int, frame: FrameVerdict, environment: dict) -> str:
    head = (
        f'<section class="frame" id="frame-{index}"><h2>{e(frame.name)} '
        f'<span class="status {frame.status}">{e(frame.status.replace("_", " "))}</span></h2>'
        f"<p>{e(frame.message())}</p>"
    )
    body = []
    if frame.status == "new":
        body.append(
            '<div class="pictures">'
            + _figure(read_bytes(frame.actual), f"actual (no golden): {shown(frame.actual)}")
            + "</div>"
        )
    elif frame.status == "missing":
        body.append(
            '<div class="pictures">'
            + _figure(read_bytes(frame.golden), f"golden (no actual frame): {shown(frame.golden)}")
            + "</div>"
        )
    elif frame.comparison is None:  # goldens of another size (golden update's view)
        body.append(
            '<div class="pictures">'
            + _figure(read_bytes(frame.golden), f"expected: {shown(frame.golden)}")
            + _figure(read_bytes(frame.actual), f"actual: {shown(frame.actual)}")
            + "</div>"
        )
    else:
        body.append(_pictures(frame))
        body.append(_gates_table(frame))
        body.append(_metrics_table(frame))
    if frame.overrides:
        body.append(
            "<p>Overrides in force: "
            + "; ".join(f"<code>{e(o.section)}</code> ({e(o.reason)})" for o in frame.overrides)
            + "</p>"
        )
    body.append(f"<p>Environment: {e(_fingerprint_line(environment))}</p>")
    return head + "".join(body) + "</section>"


def _pictures(frame: FrameVerdict) -> str:
    expected_bytes, actual_bytes = read_bytes(frame.golden), read_bytes(frame.actual)
    expected, actual = align_channels(decode_png(frame.golden, expected_bytes), decode_png(frame.actual, actual_bytes))
    absdiff = abs_difference(expected, actual)
    delta = pixel_delta(absdiff)
    over = delta > frame.gates.threshold
    blob = largest_blob(over)
    amplified, gain = visuals.amplified_difference(absdiff, frame.gates.threshold)
    mask = visuals.mask_image(expected, over, blob)
    region = visuals.worst_region(delta, over, blob, frame.comparison.worst)
    x0, y0, x1, y1 = region
    where = f"x {x0}-{x1 - 1}, y {y0}-{y1 - 1}"
    figures = [
        _figure(expected_bytes, f"expected: {shown(frame.golden.name)}"),
        _figure(actual_bytes, f"actual: {shown(frame.actual.name)}"),
        _figure(encode_png(amplified), f"difference x{gain}"),
        _figure(encode_png(mask), f"over {frame.gates.threshold} counts (red), largest blob boxed"),
    ]
    zooms = [
        _figure(encode_png(visuals.zoom(expected, region)), f"expected, zoom of {where}", "zoom"),
        _figure(encode_png(visuals.zoom(actual, region)), f"actual, zoom of {where}", "zoom"),
        _figure(encode_png(visuals.zoom(amplified, region)), f"difference x{gain}, zoom", "zoom"),
    ]
    return f'<div class="pictures">{"".join(figures)}</div><div class="pictures">{"".join(zooms)}</div>'


def _gates_table(frame: FrameVerdict) -> str:
    rows = []
    for r in frame.comparison.results:
        klass = "" if r.passed else ' class="fail-gate"'
        rows.append(f"<tr{klass}><td>{e(r.gate)}</td><td>{'pass' if r.passed else 'FAIL'}</td><td>{e(r.why)}</td></tr>")
    return "<table><tr><th>gate</th><th>verdict</th><th>why</th></tr>" + "".join(rows) + "</table>"


def _metrics_table(frame: FrameVerdict) -> str:
    m = frame.comparison.metrics

    def number(value, fmt):
        return "n/a" if value is None else format(value, fmt)

    cells = [
        ("max error", f"{m['max_error']} counts"),
        ("mean error", number(m["mean_error"], ".4g") + " counts"),
        ("RMSE", number(m["rmse"], ".4g") + " counts"),
        ("PSNR", "infinite" if m["psnr_db"] is None else f"{m['psnr_db']:.2f} dB"),
        ("SSIM", number(m["ssim"], ".5f")),
        ("FLIP", "not installed" if m["flip"] is None else f"{m['flip']:.5f}"),
        ("changed pixels", f"{m['changed_pixels']:,}"),
        ("over threshold", f"{m['over_pixels']:,} ({percent(m['over_fraction'])})"),
        ("largest blob", f"{m['largest_blob_pixels']:,} pixels"),
        ("size", f"{frame.comparison.width} x {frame.comparison.height}"),
    ]
    return "<table>" + "".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in cells) + "</table>"


def _fingerprint_line(environment: dict) -> str:
    def side(env):
        if not env:
            return "no manifest"
        gl = env.get("gl", {})
        bits = [env.get("platform"), gl.get("renderer"), gl.get("version"), env.get("problem")]
        return ", ".join(str(b) for b in bits if b) or "manifest without platform or GL"

    d = environment.get("diffed_on", {})
    return (
        f"actual rendered with {side(environment.get('actual'))}; goldens with {side(environment.get('expected'))}; "
        f"diffed on {d.get('system')}, Python {d.get('python')}"
    )


def _environment_html(environment: dict) -> str:
    rows = []
    for side in ("actual", "expected"):
        env = environment.get(side)
        if not env:
            rows.append(f"<tr><th>{side}</th><td colspan=2>no manifest</td></tr>")
            continue
        for key, value in _flatten(env):
            rows.append(f"<tr><th>{side}</th><td>{e(key)}</td><td>{e(value)}</td></tr>")
    for key, value in _flatten(environment.get("diffed_on", {})):
        rows.append(f"<tr><th>diffed on</th><td>{e(key)}</td><td>{e(value)}</td></tr>")
    return "<h2>Environment</h2><table>" + "".join(rows) + "</table>"


def _flatten(d: dict, prefix: str = ""):
    for key, value in d.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value
