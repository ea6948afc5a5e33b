"""The table every benchmark prints: quantity, value, target, pass/FAIL."""


def print_targets(rows, title: str = "quantity") -> int:
    """Print (quantity, value, target, ok-or-None) rows; 0 if no target failed, else 1."""
    width = max(len(title), *(len(q) for q, *_ in rows))
    print(f"{title:<{width}} {'value':>10} {'target':>10}  result")
    for q, v, target, ok in rows:
        print(f"{q:<{width}} {v:>10} {target:>10}  {'' if ok is None else ('pass' if ok else 'FAIL')}")
    return 0 if all(ok is not False for *_, ok in rows) else 1
