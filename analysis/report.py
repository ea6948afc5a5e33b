"""The report of a results folder (`infantsim report`): every paradigm's tables in one
format, its figures, its APA text, and the terminal summary of a run."""

from __future__ import annotations

import html
from dataclasses import replace
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError
from infantsim.records import find_results, load_paradigm

from .account_tables import apa_sentence
from .accounts import account_table
from .apa import apa_paragraphs, hypothesis_paragraphs, method_paragraph, read_power_summary
from .figures import write_figures
from .formats import LATEX_PREAMBLE, md_escape, render
from .notation import apa, p_text
from .tables import paradigm_tables
from .tidy import tidy


def summary(t: dict, report_path: Path | None = None) -> str:
    """A short summary for the terminal: N, the verdicts, the planned comparisons, the
    published values and each factorial interaction of a measure that has them."""
    n = sum(r[t["design"].measures[0].name].n for r in t["rows"]
            if r.get(t["design"].measures[0].name) is not None)
    lines = [f"{t['paradigm']}: {t['design'].study} ({len(t['rows'])} groups, N = {n})"]
    key = ({r["pattern"].measure for r in t["patterns"]} | {r["measure"] for r in t["published"]}
           | ({t["meta"]["meta"].measure} if t.get("meta") else set()))
    key = key or {t["design"].measures[0].name}
    for m in sorted(key):
        mine = [x for x in t["tests"] if x.measure == m and x.test != "none"]
        inter = [x for x in mine if " x " in x.factor]
        for x in (inter or mine[:4]):
            where = f" ({x.within})" if x.within and not inter else ""
            lines.append(f"  {x.measure}, {x.factor}{where}: {apa(x)}")
    for r in t["patterns"]:
        lines.append(f"  {r['verdict']}: {r['pattern'].source} "
                     f"[{apa(r['test'])}; TOST p {p_text(r['p_tost'])}]")
    for x in t["contrasts"]:
        what = (x.note or x.factor).split("; ")[0]
        result = apa(replace(x, note="")) if x.test != "none" else apa(x)
        lines.append(f"  {what}, {x.factor}{' (' + x.within + ')' if x.within else ''}: {result}")
    for r in t["published"]:
        if r["scale"] != "text":
            lines.append(f"  published {r['measure']} {r['published group']}: {r['published']} "
                         f"({r['scale']}), simulated {r['simulated']} [{r['simulated group']}]")
    if t.get("accounts") is not None and t["accounts"]["rows"]:
        lines.append("  accounts: " + apa_sentence(t["accounts"], t["paradigm"]))
    if report_path is not None:
        lines.append(f"  full tables: {report_path}")
    return "\n".join(lines)


def _embed(folder: Path, first: int = 1) -> tuple[str, int]:
    """The folder's figures as numbered HTML figures, from `first`; (html, next number)."""
    import base64
    out = []
    pngs = sorted(Path(folder).glob("*.png"))
    for k, png in enumerate(pngs, first):
        data = base64.b64encode(png.read_bytes()).decode()
        what = png.stem.replace("_", " ")
        out.append(f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(what)}">'
                   f"<figcaption><b>Figure {k}.</b> {html.escape(Path(folder).name)}: "
                   f"{html.escape(what)} (<code>{html.escape(png.name)}</code>)</figcaption></figure>")
    return "\n".join(out), first + len(pngs)


HTML_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.85em; }}
caption {{ text-align: left; font-weight: bold; padding: 0.3em 0; }}
th, td {{ border: 1px solid #bbb; padding: 0.2em 0.5em; }}
img {{ max-width: 100%; }}
</style>
</head>
<body>
<h1>{title}</h1>
{body}
</body>
</html>
"""


def report(folder: Path, fmt: str = "md", out: Path | None = None, equal_var: bool = False,
           correction: str = "holm", power_dir: Path | None = None) -> str:
    """The report of every paradigm under `folder`: Markdown, a LaTeX document, a
    standalone HTML page (figures embedded), APA text, or (csv) tidy tables written to
    `out` (default `folder/tables`), one CSV per table kind; returns the text to print."""
    if power_dir is not None:               # checked before any work
        if fmt != "apa":
            raise InfantsimError("--power is read only with --format apa; add --format apa")
        read_power_summary(Path(power_dir))
    items = []
    for p in find_results(Path(folder)):
        manifest, subjects, trials = load_paradigm(p)
        t = paradigm_tables(manifest, subjects, trials, equal_var, correction)
        t["accounts"] = account_table(p, manifest, subjects)
        write_figures(t, subjects, p)
        items.append((t, subjects, p))
    return render_report(items, fmt, Path(out) if out is not None else Path(folder) / "tables",
                         power_dir)


def render_report(items, fmt: str, csv_dir: Path, power_dir: Path | None = None) -> str:
    """`report` from tables already computed: [(tables, subjects, paradigm folder)]."""
    from infantsim.records import atomic_write, table_bytes
    parts, frames, figure = [], {}, 1
    for t, subjects, folder in items:
        if fmt == "csv":
            for k, v in tidy(t).items():
                frames.setdefault(k, []).append(v)
        elif fmt == "apa":
            paras = ([method_paragraph(t, subjects)] + hypothesis_paragraphs(t, subjects, power_dir)
                     + apa_paragraphs(t, subjects))
            if t.get("accounts") is not None:
                        paras.append(apa_sentence(t["accounts"], t["paradigm"]))
            parts.append(md_escape(f"## {t['paradigm']}: {t['design'].study}\n\n" + "\n\n".join(paras)))
        elif fmt == "html":
            figures, figure = _embed(folder, figure)      # numbered through the report
            parts.append(render(t, "html") + figures)
        else:
            parts.append(render(t, fmt))
    if fmt == "csv":
        csv_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for k, v in frames.items():
            atomic_write(csv_dir / f"{k}.csv", table_bytes(pd.concat(v, ignore_index=True)))
            written.append(str(csv_dir / f"{k}.csv"))
        return "\n".join(written) + "\n"
    if fmt == "html":
        return HTML_PAGE.format(title="infantsim report", body="\n".join(parts))
    if fmt == "latex":
        return LATEX_PREAMBLE + "\n" + "\n".join(parts) + "\\end{document}\n"
    return "\n".join(parts) + ("\n" if fmt == "apa" else "")
