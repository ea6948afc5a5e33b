"""A paradigm's tables rendered: Markdown, LaTeX (tables; `report` makes the document) and
HTML (fragments; `report` makes the page)."""

from __future__ import annotations

import html
import re

from .notation import as_html, as_md, effect_text, fmt_num, p_text, statistic_text, sym
from .latex import paradigm_section
from .stats import fmt_level


# In Markdown (and the APA text, which uses its headings) HTML passes through raw: a "<"
# that could open a tag and a "&" that could start an entity are escaped, wherever the text
# came from (a manifest, a study's hypothesis, a layout's sidecar); "p < .001" and
# "Meltzoff & Rao" keep their bytes.
_HTML_START = re.compile(r"<(?=[A-Za-z/!?])|&(?=#?\w+;)")


def md_escape(text: str) -> str:
    return _HTML_START.sub(lambda m: "&lt;" if m.group() == "<" else "&amp;", text)


def _md_table(head, body) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(lines)


def _html_table(head, body, caption) -> str:
    h = "".join(f"<th>{as_html(html.escape(c))}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{as_html(html.escape(c))}</td>" for c in row) + "</tr>"
                for row in body)
    return f"<table>\n<caption>{as_html(html.escape(caption))}</caption>\n<thead><tr>{h}</tr></thead>\n<tbody>{b}</tbody>\n</table>"


def _meta_rows(t: dict) -> list[list[str]]:
    m = t.get("meta")
    if not m:
        return []
    rows = []
    for key, label in (("pooled", f"published, random effects over {m['meta'].cluster} means"
                        if m["meta"].cluster else None),
                       ("pooled_all", "published, random effects over all effect sizes "
                        "(ignores their dependence)")):
        if label is None:
            continue
        for method, pl in m[key].items():
            rows.append([f"{label}, {method}", str(pl["k"]), f"{pl['d']:.2f}",
                         f"[{pl['ci_low']:.2f}, {pl['ci_high']:.2f}]", f"{pl['tau2']:.3f}"])
    for s in m["simulated"]:
        e = 1.96 * s["d_var"] ** 0.5
        rows.append([f"{s['label']} ({m['meta'].measure}, d_z)", str(s["n"]), f"{s['d']:.2f}",
                     f"[{s['d'] - e:.2f}, {s['d'] + e:.2f}]", ""])
    return rows


def _grid(t: dict) -> tuple[list[str], list[list[str]]]:
    """Long format: one row per measure x group."""
    head = ["measure"] + t["factors"] + ["stage", sym("N"), sym("M"), sym("SD"), "95% CI", "CI method"]
    body = []
    for m in t["design"].measures:
        for r in t["rows"]:
            d = r[m.name]
            if d is None:
                continue
            ci = f"[{fmt_num(d.ci_low)}, {fmt_num(d.ci_high)}]" if d.n > 1 else ""
            body.append([m.name] + [r[f] for f in t["factors"]]
                        + [r["stage"], str(d.n), fmt_num(d.mean), fmt_num(d.sd), ci, d.method])
    return head, body


P, P_ADJ = sym("p"), f"{sym('p')} adjusted"
TEST_HEAD = ["measure", "effect", "within", "test", P, P_ADJ, "effect size [CI]", "note"]


def _test_rows(tests) -> list[list[str]]:
    return [[x.measure, x.factor, x.within or "all", statistic_text(x), p_text(x.p), p_text(x.p_adj),
             effect_text(x), x.note] for x in tests]


PATTERN_HEAD = ["published pattern", "measure", "at", "expected", "result", "test", P, P_ADJ,
                "effect size [CI]", f"TOST {P}", f"TOST {P_ADJ}"]


def _pattern_rows(t: dict) -> list[list[str]]:
    out = []
    for r in t["patterns"]:
        pat, test = r["pattern"], r["test"]
        where = ", ".join(f"{k} = {fmt_level(v)}" for k, v in pat.at.items())
        out.append([f"{pat.source} ({pat.status})", pat.measure, where or "all", r["expected"],
                    r["verdict"], statistic_text(test), p_text(test.p), p_text(r["p_adj"]),
                    effect_text(test), p_text(r["p_tost"]), p_text(r["p_tost_adj"])])
    return out


PUB_HEAD = ["measure", "published group", "published", "scale", "status", "source",
            "simulated group", "simulated", "n", "note"]


def _pub_rows(t: dict) -> list[list[str]]:
    return [[str(r[k]) for k in PUB_HEAD] for r in t["published"]]


def sections(t: dict) -> list[tuple[str, str, list, list]]:
    """Every table of the report: (kind, title, head, body), in order."""
    head, body = _grid(t)
    c = t["correction"]
    out = [("descriptives", f"{t['paradigm']}: {t['design'].study}", head, body)]
    if t["tests"]:
        out.append(("tests", f"Tests ({'Student' if t['equal_var'] else 'Welch'}; factorial: "
                    f"OLS, type III; p adjusted: {c} over this table; a two-level effect is the "
                    "first level minus the second; partial η² with its 90% CI, d with its 95% CI)",
                    TEST_HEAD, _test_rows(t["tests"])))
    if t["contrasts"]:
        out.append(("contrasts", f"Planned comparisons (p adjusted: {c} over this table)",
                    TEST_HEAD, _test_rows(t["contrasts"])))
    if t["published"]:
        out.append(("published", "Published values (each on its own scale)", PUB_HEAD, _pub_rows(t)))
    if t["patterns"]:
        out.append(("patterns", f"Published patterns (a null needs equivalence, TOST; the "
                    f"results use the p values adjusted by {c} over this table)", PATTERN_HEAD,
                    _pattern_rows(t)))
    if t.get("accounts") is not None:
        out += account_sections(t["accounts"])
    metas = _meta_rows(t)
    if metas:
        out.append(("meta", "Meta-analysis (statsmodels combine_effects; forest_plot.png)",
                    ["effect sizes", "k or n", "d", "95% CI", "tau2"], metas))
    from .meta import by_age_rows
    agehead, ages = by_age_rows((t.get("meta") or {}).get("by_age", []))
    if ages:
        out.append(("meta_by_age", "Meta-analysis by age: each account beside the infants of "
                    "that age (forest_by_age.png)", agehead, ages))
    for cv, ch, cb in t.get("curves", []):
        out.append((f"curve_{cv.y}", f"Learning curve: mean {cv.y} by {cv.x} (columns: "
                    f"{' x '.join(t['factors'])})", ch, cb))
    trh, trb = t.get("trajectory", ([], []))
    if trh:
        params = next(iter((t["manifest"].get("params") or {}).values()), {})
        rule = ("usable: in use, its chained use (the model comparison of gate bayes) above 0.5; "
                "the stage is the number of leading terms in use" if params.get("gate") == "bayes"
                else f"usable: evidence at least {params.get('usable_evidence', 1.0):g}; the stage is "
                "the number of leading terms usable")
        out.append(("trajectory", "Developmental trajectory: stage reached, evidence per term "
                    "(effective observations per free parameter), use per term where measured, "
                    f"and % of infants for whom each term is usable ({rule}; development.png)",
                    trh, trb))
    return out


def account_sections(res: dict) -> list[tuple[str, str, list, list]]:
    """The accounts table (`infantsim.analysis.accounts`) and its cells; a paradigm with
    no published group mean gets a one-row table that says so."""
    from . import account_tables as accounts
    head, body = accounts.table_rows(res)
    note = "; ".join(accounts.notes(res))
    if not head:
        return [("accounts", "Accounts against the infant data (experience graded, experience "
                 "threshold, maturation)", ["note"], [[note or "not compared"]])]
    out = [("accounts", accounts.title(res) + (f". {note[0].upper() + note[1:]}" if note else ""),
            head, body)]
    ch, cb = accounts.cell_rows(res)
    if ch:
        out.append(("accounts_cells", "Accounts by published cell: each account's simulated "
                    "mean beside the published one", ch, cb))
    return out


DESCRIPTIVES = (f"Descriptives: {sym('M')}, {sym('SD')} and the 95% CI of each group (the "
                "interval of the measure's kind)")


def render(t: dict, fmt: str = "md", text: dict | None = None, figures=(), table: int = 1) -> str:
    """One paradigm's report: its title, its Method and Results (`text`, from
    `infantsim.analysis.apa`), then its tables, as Markdown, a LaTeX section (`figures`:
    [(path, caption)] included in place; `latex.document` makes the document) or an HTML
    fragment (tables numbered from `table`; `report` makes the page)."""
    secs = sections(t)
    paras = [] if text is None else [text["method"], *text["results"]]
    if fmt == "md":
        parts = [f"## {secs[0][1]}", ""] + [x for p in paras for x in (p, "")]
        parts += [DESCRIPTIVES, "", _md_table(secs[0][2], secs[0][3])]
        for _, title, h, b in secs[1:]:
            parts += ["", title, "", _md_table(h, b)]
        return as_md(md_escape("\n".join(parts) + "\n"))
    if fmt == "latex":
        return paradigm_section(secs[0][1], text, [((DESCRIPTIVES if k == 0 else title), h, b)
                                                  for k, (_, title, h, b) in enumerate(secs)], figures)
    if fmt == "html":
        out = [f"<h2>{html.escape(secs[0][1])}</h2>"]
        out += [f"<p>{as_html(html.escape(p))}</p>" for p in paras]
        out += [_html_table(h, b, f"Table {k}. " + (DESCRIPTIVES if k == table else title))
                for k, (_, title, h, b) in enumerate(secs, table)]
        return "\n".join(out) + "\n"
    raise ValueError(fmt)
