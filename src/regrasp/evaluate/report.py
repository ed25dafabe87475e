"""`regrasp report RUN_DIR`: one Markdown and one HTML page of what a run folder holds.

It gathers, where present: the dataset summary and example grid (``RUN_DIR/data``), Table 1
(``RUN_DIR/crossval/table1.md``) with a reliability diagram, and Table 2 per object set
(``RUN_DIR/table2/SET/POLICY/metrics.json``, one folder per policy).
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

from regrasp import fileio
from regrasp.evaluate.table2 import markdown as table2_markdown

POLICY_ORDER = ("tactile_vision", "vision", "cylinder", "random", "learned")


def _table2_sections(run: Path) -> list[str]:
    out = []
    root = run / "table2"
    if not root.is_dir():
        return out
    for set_dir in sorted(p for p in root.iterdir() if p.is_dir()):
        results = {}
        found = {p.name: p for p in set_dir.iterdir() if (p / "metrics.json").is_file()}
        for name in sorted(found, key=lambda n: (POLICY_ORDER + (n,)).index(n)):
            results[name] = json.loads((found[name] / "metrics.json").read_text())
        if results:
            out += [f"## Grasping the `{set_dir.name}` objects (Table 2)", "",
                    table2_markdown(results, set_dir.name),
                    "Per object: success rate (successes/trials). Average: the mean of the "
                    "per-object rates, with the Wilson 95% interval of all trials pooled. "
                    "Regrasps: closes after the first. Force: mean over successful grasps. "
                    "Paper: the real robot's set average (Calandra et al. 2018).", ""]  # fmt: skip
    return out


def build_markdown(run: Path) -> str:
    run = Path(run)
    parts = [f"# regrasp report: `{run}`", ""]
    data = run / "data"
    if data.is_dir():
        from regrasp.data.summary import format_summary, summarize

        summary = format_summary(summarize(data)).splitlines()[:3]  # not the per-object list
        parts += ["## Dataset", "", "```", *summary, "```", ""]
        if (run / "dataset_grid.png").is_file():
            parts += ["![examples: front camera, both GelSight differences](dataset_grid.png)", ""]
    table1 = run / "crossval" / "table1.md"
    if table1.is_file():
        parts += ["## Predicting grasp outcomes (Table 1)", "", table1.read_text(), ""]
        diagrams = sorted(run.glob("crossval/tactile_vision/fold*/reliability.png"))
        if diagrams:
            rel = diagrams[0].relative_to(run)
            parts += [f"![reliability, tactile + vision, {rel.parent.name}]({rel})", ""]
    parts += _table2_sections(run)
    if len(parts) == 2:
        raise FileNotFoundError(f"{run}: nothing to report (no data/, crossval/ or table2/)")
    return "\n".join(parts)


def _inline(text: str) -> str:
    text = html.escape(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", text)


def markdown_to_html(md: str, title: str) -> str:
    """The subset this report uses: headings, paragraphs, pipe tables, code blocks, images."""
    body, lines, i = [], md.splitlines(), 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            body.append("<pre>" + html.escape("\n".join(lines[i + 1 : j])) + "</pre>")
            i = j + 1
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line[level:].strip())}</h{level}>")
            i += 1
        elif line.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                if not all(set(c) <= set("-: ") for c in cells):
                    rows.append(cells)
                i += 1
            head = "".join(f"<th>{_inline(c)}</th>" for c in rows[0])
            rest = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>"
                           for r in rows[1:])  # fmt: skip
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rest}</tbody></table>")
        elif m := re.match(r"!\[(.*)\]\((.*)\)", line):
            body.append(f'<figure><img src="{html.escape(m[2])}" alt="{html.escape(m[1])}">'
                        f"<figcaption>{html.escape(m[1])}</figcaption></figure>")  # fmt: skip
            i += 1
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
            i += 1
        else:
            i += 1
    style = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;"
             "padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;"
             "font-size:13px}th,td{border:1px solid #ccc;padding:4px 8px;text-align:left}"
             "th{background:#f2f2f2}pre{background:#f7f7f7;padding:1em;overflow-x:auto;"
             "font-size:12px}img{max-width:100%;max-height:520px}figcaption{color:#666;"
             "font-size:12px}table{display:block;overflow-x:auto}")  # fmt: skip
    head = f"<meta charset='utf-8'><title>{html.escape(title)}</title><style>{style}</style>"
    return f"<!doctype html><html><head>{head}</head><body>{''.join(body)}</body></html>\n"


def write_report(run: str | Path) -> tuple[Path, Path]:
    run = Path(run)
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run folder")
    md = build_markdown(run)
    fileio.write_text(run / "report.md", md)
    fileio.write_text(run / "report.html", markdown_to_html(md, f"regrasp report {run}"))
    return run / "report.md", run / "report.html"
