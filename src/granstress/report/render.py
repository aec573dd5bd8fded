"""Rendering of the report: one self-contained HTML page, Markdown, results.json.

The HTML page embeds its figures as base64 PNG data and its style sheet inline; it
loads nothing from anywhere, so it opens offline. The Markdown file refers to the
PNG files written beside it under ``figures/``. ``results.json`` holds every
number shown in the two (checks, tables, per-section results).

Paragraph text may contain ``backtick`` spans, rendered as code.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from typing import Any

from granstress.core.serialize import dumps
from granstress.report.core import GENERATOR_TAG, REPORT_FORMAT, Section, fmt

_CODE = re.compile(r"`([^`]+)`")

CSS = """
body { font-family: Georgia, 'DejaVu Serif', serif; max-width: 70em; margin: 2em auto;
       padding: 0 1em; color: #111; background: #fff; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #888; padding-bottom: 0.15em;
     margin-top: 2em; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
code { font-family: 'DejaVu Sans Mono', monospace; font-size: 0.9em; background: #f2f2f2;
       padding: 0 0.2em; }
blockquote { margin: 0.6em 0; padding: 0.4em 1em; border-left: 4px solid #999;
             background: #f7f7f7; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; margin: 0.6em 0 1em 0; font-size: 0.85em; }
caption { caption-side: top; text-align: left; font-style: italic; padding-bottom: 0.3em; }
th, td { border: 1px solid #aaa; padding: 0.2em 0.5em; text-align: right; }
th { background: #e6e6e6; }
td.text, th.text { text-align: left; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ccc; }
figcaption { font-size: 0.9em; font-style: italic; }
.badge { display: inline-block; font-family: 'DejaVu Sans', sans-serif; font-weight: bold;
         font-size: 0.8em; padding: 0.1em 0.5em; border: 2px solid #000; margin-left: 0.5em;
         vertical-align: middle; }
.pass { background: #fff; color: #000; }
.fail { background: #000; color: #fff; }
.verdict { font-family: 'DejaVu Sans', sans-serif; font-weight: bold; margin: 0.5em 0; }
.note { border: 1px dashed #666; padding: 0.4em 0.8em; background: #fafafa; }
.meta { color: #444; font-size: 0.9em; }
"""


@dataclass
class RunInfo:
    """Facts about one report run, shown in the header and in results.json.

    Attributes
    ----------
    version : str
        granstress version.
    quick : bool
        Whether ``--quick`` was used.
    seed : int
        Base seed.
    created : str
        ISO time stamp.
    seconds : float
        Total wall time.
    environment : dict
        Python and library versions.
    """

    version: str
    quick: bool
    seed: int
    created: str
    seconds: float = 0.0
    environment: dict[str, str] = field(default_factory=dict)


def _inline(text: str) -> str:
    """Escape text for HTML and turn backtick spans into ``<code>``."""
    out = html.escape(text, quote=False)
    return _CODE.sub(lambda m: f"<code>{m.group(1)}</code>", out)


def _cell_html(x: Any) -> str:
    cls = ' class="text"' if isinstance(x, str) else ""
    return f"<td{cls}>{_inline(fmt(x))}</td>"


def _status_badge(sec: Section) -> str:
    cls = "pass" if sec.passed else "fail"
    return f'<span class="badge {cls}">{html.escape(sec.status)}</span>'


def _verdict_line(sec: Section) -> str:
    """The one-line verdict of a section (worst check first when failing)."""
    if not sec.available:
        return f"FAIL: not available ({sec.missing})."
    if sec.error:
        return f"FAIL: the computation raised an error: {sec.error}"
    if not sec.checks:
        return "FAIL: no check was computed."
    failed = [c for c in sec.checks if not c.passed]
    worst = max(
        sec.checks,
        key=lambda c: (
            (c.deviation / c.tolerance) if c.tolerance > 0 else (0 if c.passed else 1e300)
        ),
    )
    if failed:
        c = failed[0]
        return (
            f"FAIL: {len(failed)} of {len(sec.checks)} checks failed; first: {c.name} "
            f"(deviation {fmt(c.deviation)} > tolerance {fmt(c.tolerance)})."
        )
    return (
        f"PASS: {len(sec.checks)} checks passed; largest relative deviation: {worst.name} "
        f"(deviation {fmt(worst.deviation)}, tolerance {fmt(worst.tolerance)})."
    )


_CHECKS_CAPTION = "Checks (PASS when deviation <= tolerance)"
_CHECKS_COLUMNS = ["check", "deviation", "tolerance", "verdict", "how measured"]


def _check_rows(sec: Section) -> list[list[Any]]:
    """Rows of a section's checks table (HTML and Markdown alike)."""
    return [
        [c.name, c.deviation, c.tolerance, "PASS" if c.passed else "FAIL", c.detail]
        for c in sec.checks
    ]


def render_html(sections: list[Section], info: RunInfo) -> str:
    """The self-contained HTML report.

    Parameters
    ----------
    sections : list of Section
        Computed sections.
    info : RunInfo
        Run facts.

    Returns
    -------
    str
    """
    parts = _html_head(sections, info)
    parts += _html_summary(sections)
    for i, s in enumerate(sections, 1):
        parts += _section_html(i, s)
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _html_head(sections: list[Section], info: RunInfo) -> list[str]:
    """Document head, title, run facts, overall verdict and units."""
    n_pass = sum(s.passed for s in sections)
    return [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>granstress: Ball &amp; Grinev reproduced</title>",
        f"<style>{CSS}</style></head><body>",
        "<h1>The stress transmission universality classes of periodic granular arrays"
        " &mdash; reproduced</h1>",
        '<p class="meta">R. C. Ball and D. V. Grinev\'s claims, each recomputed by '
        f"granstress {html.escape(info.version)} from the contact geometry alone. "
        f"Run: {'quick' if info.quick else 'default'}, seed {info.seed}, "
        f"{html.escape(info.created)}, {info.seconds:.1f} s. "
        + html.escape(", ".join(f"{k} {v}" for k, v in info.environment.items()))
        + "</p>",
        '<p class="verdict">'
        + (
            f"All {len(sections)} sections pass."
            if n_pass == len(sections)
            else f"{len(sections) - n_pass} of {len(sections)} sections FAIL."
        )
        + "</p>",
        "<p>Units: lengths in units of the lattice spacing (the nearest-neighbour "
        "distance of the regular array), forces in units of the applied load, stresses "
        "as dimensionless tensors (only their directions in the space of symmetric "
        "tensors matter). Subspaces of tensors are compared by the sine of their largest "
        "principal angle (Frobenius inner product).</p>",
    ]


def _html_summary(sections: list[Section]) -> list[str]:
    """The summary table: one row per section with its verdict."""
    parts = [
        '<div class="scroll"><table><caption>Summary</caption><tr><th class="text">section</th>'
        '<th class="text">verdict</th><th>checks</th><th>time (s)</th></tr>',
    ]
    for s in sections:
        parts.append(
            f'<tr><td class="text"><a href="#{s.key}">{_inline(s.title)}</a></td>'
            f'<td class="text">{html.escape(s.status)}</td>'
            f"<td>{sum(c.passed for c in s.checks)}/{len(s.checks)}</td>"
            f"<td>{s.seconds:.1f}</td></tr>"
        )
    parts.append("</table></div>")
    return parts


def _section_html(i: int, s: Section) -> list[str]:
    """Section ``i`` of the page: the claim, what was computed, checks, verdict."""
    parts = [
        f'<h2 id="{s.key}">{i}. {_inline(s.title)}{_status_badge(s)}</h2>',
        "<h3>The paper</h3>",
        f"<blockquote>{_inline(s.paper)}</blockquote>",
        "<h3>What granstress computed</h3>",
    ]
    if not s.available:
        parts.append(
            f'<p class="note">Not available: {_inline(s.missing)}. The section '
            "cannot be checked and fails.</p>"
        )
    for p in s.text:
        parts.append(f"<p>{_inline(p)}</p>")
    for t in s.tables:
        parts.append(_table_html(t.display_caption, t.columns, t.display_rows))
    for f in s.figures:
        b64 = base64.b64encode(f.png).decode("ascii")
        parts.append(
            f'<figure><img alt="{html.escape(f.caption)}" '
            f'src="data:image/png;base64,{b64}"><figcaption>{_inline(f.caption)}'
            "</figcaption></figure>"
        )
    parts += (
        ["<h3>Findings of this study</h3>", *(f"<p>{_inline(n)}</p>" for n in s.findings)]
        if s.findings
        else []
    )  # noqa: E501
    for n in s.notes:
        parts.append(f'<p class="note"><b>Where this differs from the paper.</b> {_inline(n)}</p>')
    if s.error:
        parts.append(f'<p class="note">Error: {_inline(s.error)}</p>')
    if s.checks:
        parts.append(_table_html(_CHECKS_CAPTION, _CHECKS_COLUMNS, _check_rows(s)))
    parts.append(f'<p class="verdict">{_inline(_verdict_line(s))}</p>')
    return parts


def _table_html(caption: str, columns: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f'<th class="text">{_inline(c)}</th>' for c in columns)
    body = "".join("<tr>" + "".join(_cell_html(x) for x in r) + "</tr>" for r in rows)
    return (
        f'<div class="scroll"><table><caption>{_inline(caption)}</caption><tr>{head}</tr>'
        f"{body}</table></div>"
    )


def _md_cell(x: Any) -> str:
    return fmt(x).replace("|", "\\|").replace("\n", " ")


def _md_table(caption: str, columns: list[str], rows: list[list[Any]]) -> list[str]:
    out = [f"*{caption}*", ""]
    out.append("| " + " | ".join(_md_cell(c) for c in columns) + " |")
    out.append("|" + "|".join(" --- " for _ in columns) + "|")
    for r in rows:
        out.append("| " + " | ".join(_md_cell(x) for x in r) + " |")
    out.append("")
    return out


def render_markdown(sections: list[Section], info: RunInfo) -> str:
    """The Markdown report (figures referenced as ``figures/<name>.png``).

    Parameters
    ----------
    sections : list of Section
        Computed sections.
    info : RunInfo
        Run facts.

    Returns
    -------
    str
    """
    n_pass = sum(s.passed for s in sections)
    out = [
        "# The stress transmission universality classes of periodic granular arrays — reproduced",
        "",
        f"R. C. Ball and D. V. Grinev's claims, each recomputed by granstress {info.version} "
        f"from the contact geometry alone. Run: {'quick' if info.quick else 'default'}, "
        f"seed {info.seed}, {info.created}, {info.seconds:.1f} s. "
        + ", ".join(f"{k} {v}" for k, v in info.environment.items()),
        "",
        f"**All {len(sections)} sections pass.**"
        if n_pass == len(sections)
        else f"**{len(sections) - n_pass} of {len(sections)} sections FAIL.**",
        "",
        "Units: lengths in units of the lattice spacing, forces in units of the applied "
        "load; tensor subspaces are compared by the sine of their largest principal angle.",
        "",
    ]
    out += _md_table(
        "Summary",
        ["section", "verdict", "checks", "time (s)"],
        [
            [
                s.title,
                s.status,
                f"{sum(c.passed for c in s.checks)}/{len(s.checks)}",
                f"{s.seconds:.1f}",
            ]
            for s in sections
        ],
    )
    for i, s in enumerate(sections, 1):
        out += [f"## {i}. {s.title} — {s.status}", "", "### The paper", ""]
        out += ["> " + s.paper, "", "### What granstress computed", ""]
        if not s.available:
            out += [f"Not available: {s.missing}. The section cannot be checked and fails.", ""]
        for p in s.text:
            out += [p, ""]
        for t in s.tables:
            out += _md_table(t.display_caption, t.columns, t.display_rows)
        for f in s.figures:
            out += [f"![{f.caption}]({f.filename})", "", f"*{f.caption}*", ""]
        out += (
            ["### Findings of this study", "", *(x for n in s.findings for x in (n, ""))]
            if s.findings
            else []
        )  # noqa: E501
        for n in s.notes:
            out += [f"**Where this differs from the paper.** {n}", ""]
        if s.error:
            out += [f"Error: {s.error}", ""]
        if s.checks:
            out += _md_table(_CHECKS_CAPTION, _CHECKS_COLUMNS, _check_rows(s))
        out += [f"**{_verdict_line(s)}**", ""]
    return "\n".join(out) + "\n"


def render_json(sections: list[Section], info: RunInfo) -> str:
    """``results.json``: every number of the report, strict JSON.

    Parameters
    ----------
    sections : list of Section
        Computed sections.
    info : RunInfo
        Run facts.

    Returns
    -------
    str
    """
    doc = {
        "generator": GENERATOR_TAG,
        "format": REPORT_FORMAT,
        "version": info.version,
        "quick": info.quick,
        "seed": info.seed,
        "created": info.created,
        "seconds": info.seconds,
        "environment": info.environment,
        "passed": all(s.passed for s in sections),
        "sections": [s.to_dict() for s in sections],
    }
    return dumps(doc)
