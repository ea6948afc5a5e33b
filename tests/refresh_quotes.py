"""Rewrite the quoted outputs of the README and the docs from their commands' output.

    python tests/refresh_quotes.py [--slow] [--match TEXT] [PAGE ...]

Each line of a `<!-- from: CMD -->` block that CMD no longer prints or writes is replaced
by the most similar line it does (difflib), and the change is printed for review; a line
with nothing similar is left and reported. `--slow` also runs the `from (slow)` blocks;
`--match TEXT` only the blocks whose command contains TEXT.
The tests (`tests/test_readme.py`) then say whether every block is true.
"""

from __future__ import annotations

import difflib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_readme as tr  # noqa: E402


def refresh(page: Path, slow: bool, match: str = "") -> int:
    text = page.read_text()
    changed = 0
    for m in list(tr.MARK.finditer(text)):
        kind, arg, block = m.group(1), m.group(2), m.group(3)
        if kind not in ("from", "from (slow)") or (kind == "from (slow)" and not slow) \
                or match not in arg:
            continue
        if page.name == "README.md":
            for c in tr.tour_commands():
                tr.output_of(c)
        out = [x.rstrip() for x in tr.output_of(arg).splitlines() if x.strip()]
        have = {tr._norm(x) for x in out}
        new = []
        for line in block.splitlines():
            if line.startswith("```") or line.strip() in ("", "...") or tr._norm(line) in have:
                new.append(line)
                continue
            best = difflib.get_close_matches(line, out, n=1, cutoff=0.5)
            if best:
                print(f"{page.name}: {arg}\n  - {line}\n  + {best[0]}")
                new.append(best[0])
                changed += 1
            else:
                print(f"{page.name}: {arg}\n  ? {line}  (nothing similar; left)")
                new.append(line)
        text = text.replace(block, "\n".join(new) + ("\n" if block.endswith("\n") else ""), 1)
    page.write_text(text)
    return changed


def main(argv: list[str]) -> int:
    slow = "--slow" in argv
    match = argv[argv.index("--match") + 1] if "--match" in argv else ""
    rest = [a for i, a in enumerate(argv) if a not in ("--slow", "--match")
            and (i == 0 or argv[i - 1] != "--match")]
    pages = [Path(a).resolve() for a in rest] or tr.PAGES
    n = sum(refresh(p, slow, match) for p in pages)
    print(f"{n} lines changed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
