"""The report of a results folder (`infantsim report`): every paradigm's tables in one
format, its figures, its APA text, and the terminal summary of a run."""

from __future__ import annotations

import html
import os
from dataclasses import replace
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError
from infantsim.records import find_results, load_paradigm

from .account_tables import apa_sentence
from .accounts import account_table
from .apa import key_tests, method_paragraph, results_paragraphs, sweep_sentence, sweeps
from .hypotheses import hypothesis_frame, hypothesis_paragraphs, read_power_summary
from .figures import write_figures
from .formats import md_escape, render
from .latex import document
from .notation import apa, as_md, p_text, plain, sym
from .tables import paradigm_tables
from .tidy import tidy


SUMMARY_LINES = 12          # a paradigm's summary at most (the full tables: the report)


def _test_line(x, label: bool = False) -> str:
    """A test in one line; a planned comparison led by its label."""
    where = f" ({x.within})" if x.within else ""
    if not label:
        return f"  {x.measure}, {x.factor}{where}: {apa(x)}"
    what = (x.note or "").split("; ")[0]
    result = apa(replace(x, note="")) if x.test != "none" else apa(x)
    return f"  {what + ', ' if what else ''}{x.measure}, {x.factor}{where}: {result}"


def _published_lines(t: dict) -> list[str]:
    """One line per published measure: each published value beside the simulated group, or
    the range over the groups it applies to."""
    by = {}
    for r in t["published"]:
        if r["scale"] != "text":
            by.setdefault((r["measure"], r["scale"]), {}).setdefault(
                (r["published group"], r["published"]), []).append(r)
    out = []
    for (m, scale), values in by.items():
        parts = []
        for (where, value), rows in values.items():
            sims = [float(r["simulated"]) for r in rows if r["simulated"] != ""]
            sim = (rows[0]["simulated"] if len(rows) == 1 else
                   f"{min(sims):.2f} to {max(sims):.2f} over {len(rows)} groups" if sims else "")
            parts.append(f"{where}: {value} vs {sim}")
        out.append(f"  published {m} ({scale}) vs simulated: " + "; ".join(parts))
    return out


def summary(t: dict, report_path: Path | None = None) -> str:
    """A short summary for the terminal (at most SUMMARY_LINES lines): N, the key effects
    (largest first), one line per planned comparison (a sweep in one line), per published
    pattern and per published value, the accounts, and where the full tables are."""
    n = sum(r[t["design"].measures[0].name].n for r in t["rows"]
            if r.get(t["design"].measures[0].name) is not None)
    head = [f"{t['paradigm']}: {t['design'].study} ({len(t['rows'])} groups, N = {n})"]
    rest = []
    for item in sweeps(t["contrasts"]):
        rest.append("  " + sweep_sentence(*item) if isinstance(item, tuple) else _test_line(item, True))
    rest += [f"  {r['verdict']}: {r['pattern'].source} [{apa(r['test'])}; TOST {sym('p')} "
             f"{p_text(r['p_tost'])}]" for r in t["patterns"]]
    rest += _published_lines(t)
    if t.get("accounts") is not None and t["accounts"]["rows"]:
        rest.append("  accounts: " + apa_sentence(t["accounts"], t["paradigm"]))
    tail = [f"  full tables: {report_path}"] if report_path is not None else []
    room = SUMMARY_LINES - len(head) - len(tail)
    key = [_test_line(x) for x in key_tests(t, max(1, min(3, room - len(rest))))]
    body = key + rest
    if len(body) > room:
        body = body[:room - 1] + [f"  ... {len(body) - room + 1} more lines in the report"]
    return plain("\n".join(head + body + tail))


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
                         power_dir, root=Path(folder))


def prose(t: dict, subjects: pd.DataFrame, power_dir: Path | None = None) -> dict:
    """A paradigm's APA 7 text: the Method, then the Results (key effects, the study's
    hypotheses, the planned comparisons and published patterns, the accounts)."""
    res = results_paragraphs(t, subjects)
    key, rest = (res[:1], res[1:]) if res and res[0].startswith("Results. ") else ([], res)
    results = key + hypothesis_paragraphs(t, subjects, power_dir) + rest
    if t.get("accounts") is not None:
        results.append(apa_sentence(t["accounts"], t["paradigm"]))
    if results and not results[0].startswith("Results. "):
        results[0] = "Results. " + results[0]
    return {"method": method_paragraph(t, subjects), "results": results}


def _latex_figures(folder: Path, root: Path) -> list[tuple[str, str]]:
    """The folder's figures as (path from the report's folder, caption)."""
    rel = Path(os.path.relpath(folder, root))
    return [((rel / png.name).as_posix(), f"{folder.name}: {png.stem.replace('_', ' ')}")
            for png in sorted(Path(folder).glob("*.png"))]


def render_report(items, fmt: str, csv_dir: Path, power_dir: Path | None = None,
                  root: Path | None = None) -> str:
    """`report` from tables already computed: [(tables, subjects, paradigm folder)]. `root`:
    the folder the LaTeX report is written in (its figures' paths start there; default
    the folder above the first paradigm's)."""
    from infantsim.records import atomic_write, table_bytes
    parts, frames, figure, table = [], {}, 1, 1
    root = Path(root) if root is not None else (Path(items[0][2]).parent if items else Path("."))
    for t, subjects, folder in items:
        if fmt == "csv":
            for k, v in tidy(t).items():
                frames.setdefault(k, []).append(v)
            hyp = hypothesis_frame(t, subjects)
            if len(hyp):
                frames.setdefault("hypotheses", []).append(hyp)
            continue
        text = prose(t, subjects, power_dir)
        if fmt == "apa":
            parts.append(as_md(md_escape(f"## {t['paradigm']}: {t['design'].study}\n\n"
                                         + "\n\n".join([text["method"], *text["results"]]))))
        elif fmt == "html":
            figures, figure = _embed(folder, figure)      # numbered through the report
            fragment = render(t, "html", text, table=table)
            table += fragment.count("<table>")            # tables numbered on from there
            parts.append(fragment + figures)
        elif fmt == "latex":
            parts.append(render(t, "latex", text, _latex_figures(folder, root)))
        else:
            parts.append(render(t, fmt, text))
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
        return document(parts)
    return ("\n\n".join(parts) + "\n") if fmt == "apa" else "\n".join(parts)
