"""The report as a LaTeX document: a paper appendix that compiles with a small TeX
(Debian's texlive-latex-recommended: booktabs, longtable, float, graphicx). Each paradigm is
a section with its Method, Results, tables and figures in place ([H]); a table takes the
text width, its columns sized by their contents, at 8 pt (\\footnotesize in a 10 pt
article), a wide one split into parts that repeat its first column."""

from __future__ import annotations

import re

from .notation import pieces, plain


_LATEX = (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
          ("$", r"\$"), ("{", r"\{"), ("}", r"\}"), ("~", r"\textasciitilde{}"),
          ("^", r"\textasciicircum{}"), ("<", r"$<$"), (">", r"$>$"), ("≤", r"$\leq$"),
          ("≥", r"$\geq$"), ("η²", r"$\eta^2$"), ("χ²", r"$\chi^2$"), ("η", r"$\eta$"),
          ("χ", r"$\chi$"), ("²", r"$^2$"), ("−", "-"), ("×", r"$\times$"), ("–", "--"),
          ("ρ", r"$\rho$"), ("Δ", r"$\Delta$"), ("σ", r"$\sigma$"), ("α", r"$\alpha$"), ("±", r"$\pm$"), ("|", r"$|$"))


_ESCAPE = re.compile("|".join(re.escape(a) for a, _ in _LATEX))
_TO = dict(_LATEX)


def latex_escape(s: str) -> str:
    """Text-mode LaTeX in one pass (an escape's own braces are not escaped again); a
    character beyond Latin-1 that the table does not name becomes ?."""
    s = _ESCAPE.sub(lambda m: _TO[m.group()], s)
    return "".join(ch if ord(ch) < 256 else "?" for ch in s)


# Column widths from the cells' lengths: 8 pt Computer Modern runs 4.25 pt a digit and up
# to ~4.6 pt a lower-case letter, a capital up to ~6.8 pt (and so Δ, set in math); A4 less
# 2 cm margins leaves ~483 pt; a column pads 3 pt each side. Calibrated on the default
# battery's compile (tests/test_tables.py counts Overfull boxes): a first pass at 5 pt for
# every character overflowed single-letter columns (N) and capitals (TOST, ΔAIC), so each
# column got at least two characters and capitals their own width.
CHAR_PT, CAPITAL_PT, TEXT_PT, PAD_PT = 4.6, 6.8, 480.0, 6.0


def _pt(word: str) -> float:
    return max(sum(CAPITAL_PT if ch.isupper() or ord(ch) > 127 else CHAR_PT for ch in word),
               2 * CHAR_PT)


def latex_text(s: str) -> str:
    """Report text as LaTeX: escaped, symbols in italics, long names breakable at _ and /."""
    out = "".join(f"\\textit{{{latex_escape(x)}}}" if italic else latex_escape(x)
                  for x, italic in pieces(s))
    return out.replace(r"\_", r"\_\allowbreak{}").replace("/", "/\\allowbreak{}")


def _sizes(head, body) -> tuple[list[float], list[float]]:
    """Each column's least width (its longest word: a cell breaks at spaces and _) and
    natural width (its longest cell), in pt with the padding."""
    cols = [[plain(h)] + [plain(r[i]) for r in body] for i, h in enumerate(head)]
    # a word longer than half the width wraps anyway (Overfull): it gets half the width
    least = [min(max(_pt(w) for c in col for w in re.split(r"[ _/]", c)), TEXT_PT / 2) + PAD_PT
             for col in cols]
    natural = [max(_pt(c) for c in col) + PAD_PT for col in cols]
    return least, [max(a, b) for a, b in zip(least, natural)]


def _widths(least, natural) -> list[float]:
    """Natural widths if they fit; otherwise each column its least width and a share of
    what is left by how much more it would take."""
    if sum(natural) <= TEXT_PT:
        return natural
    spare, want = TEXT_PT - sum(least), sum(n - a for a, n in zip(least, natural))
    if want <= 0 or spare <= 0:            # only least widths: shared out to fit
        return [a * TEXT_PT / sum(least) for a in least]
    return [a + (n - a) * spare / want for a, n in zip(least, natural)]


def _longtable(head, body, caption) -> str:
    least, natural = _sizes(head, body)
    cols = "".join(f">{{\\raggedright\\arraybackslash}}p{{{w - PAD_PT:.1f}pt}}"
                   for w in _widths(least, natural))
    row = lambda cells: " & ".join(latex_text(c) for c in cells) + r" \\"  # noqa: E731
    return "\n".join([r"\begingroup\footnotesize\setlength{\tabcolsep}{3pt}",
                      f"\\begin{{longtable}}{{{cols}}}",
                      f"\\caption{{{latex_text(caption)}}}\\\\", r"\toprule", row(head), r"\midrule",
                      r"\endfirsthead", r"\toprule", row(head), r"\midrule", r"\endhead",
                      *[row(r) for r in body], r"\bottomrule", r"\end{longtable}", r"\endgroup"])


def _parts(least: list[float]) -> list[list[int]]:
    """Column groups that each fit the width at their least, each led by the first column."""
    parts, cur = [], [0]
    for i in range(1, len(least)):
        if sum(least[c] for c in cur) + least[i] > TEXT_PT and len(cur) > 1:
            parts.append(cur)
            cur = [0]
        cur.append(i)
    return parts + [cur]


def latex_table(head, body, caption) -> str:
    """A table within the text width; one too wide even at its columns' least widths goes
    in parts, each with the first column again."""
    parts = _parts(_sizes(head, body)[0])
    if len(parts) == 1:
        return _longtable(head, body, caption)
    return "\n\n".join(_longtable([head[c] for c in cols], [[r[c] for c in cols] for r in body],
                                   f"{caption} (part {k} of {len(parts)})")
                        for k, cols in enumerate(parts, 1))


def latex_figure(path: str, caption: str) -> str:
    """A figure in place; a note in its stead if the file is not beside the .tex."""
    return "\n".join([r"\begin{figure}[H]", r"\centering",
                      f"\\IfFileExists{{{path}}}{{\\includegraphics[width=0.9\\linewidth]{{{path}}}}}"
                      f"{{\\fbox{{{latex_text(path)} is not beside this file}}}}",
                      f"\\caption{{{latex_text(caption)}}}", r"\end{figure}"])


PREAMBLE = "\n".join([r"\documentclass[10pt]{article}",
                      r"\usepackage[margin=2cm]{geometry}",
                      r"\usepackage{graphicx}", r"\usepackage{booktabs}", r"\usepackage{longtable}",
                      r"\usepackage{array}", r"\usepackage{float}",
                      r"\setlength{\LTcapwidth}{\linewidth}",
                      r"\title{infantsim report}", r"\date{}", r"\begin{document}", r"\maketitle"])


def paradigm_section(title: str, text: dict, tables, figures) -> str:
    """One paradigm: its section, Method and Results, its tables, its figures."""
    out = [f"\\section{{{latex_text(title)}}}"]
    if text:
        out += [r"\subsection*{Method}", latex_text(text["method"].removeprefix("Method. ")),
                r"\subsection*{Results}"] + [latex_text(p.removeprefix("Results. ")) for p in text["results"]]
    out += [r"\subsection*{Tables}"] + [latex_table(h, b, c) for c, h, b in tables]
    if figures:
        out += [r"\subsection*{Figures}"] + [latex_figure(p, c) for p, c in figures]
    return "\n\n".join(out) + "\n"


def document(sections: list[str]) -> str:
    return PREAMBLE + "\n" + "\n".join(sections) + "\\end{document}\n"
