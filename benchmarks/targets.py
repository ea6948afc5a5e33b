"""What every benchmark shares: the timing helpers and the table it prints (quantity,
value, target, pass/FAIL)."""

import time


def timed(fn) -> float:
    """Seconds one call of fn() takes."""
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def best_of(fn, repeats: int = 5) -> float:
    """The fastest of `repeats` timings of fn() in seconds (the least disturbed run)."""
    return min(timed(fn) for _ in range(repeats))


def print_targets(rows, title: str = "quantity") -> int:
    """Print (quantity, value, target, ok-or-None) rows; 0 if no target failed, else 1."""
    width = max(len(title), *(len(q) for q, *_ in rows))
    print(f"{title:<{width}} {'value':>10} {'target':>10}  result")
    for q, v, target, ok in rows:
        print(f"{q:<{width}} {v:>10} {target:>10}  {'' if ok is None else ('pass' if ok else 'FAIL')}")
    return 0 if all(ok is not False for *_, ok in rows) else 1
