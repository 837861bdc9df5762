"""Pieces every ``inskit`` command shares: the parser class, exit codes, progress display."""

from __future__ import annotations

import argparse
import sys
import time

EXIT_OK, EXIT_FAULT, EXIT_INPUT = 0, 1, 2
#: a failing verdict (``inskit validate``): the command ran, the check did not pass
EXIT_VERDICT = 3


class Parser(argparse.ArgumentParser):
    def error(self, message: str):  # bad usage: one line, exit 2 (argparse's own convention too)
        self.print_usage(sys.stderr)
        self.exit(EXIT_INPUT, f"inskit: error: {message}\n")


def progress_bar(args, desc: str):
    """A tqdm bar on stderr for :class:`inskit.progress.Progress` events; silent when stderr is
    not a terminal or with --quiet. Returns (callback, close)."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=0, desc=desc, file=sys.stderr, leave=False)

    def update(event) -> None:
        if event.total is not None and bar.total != event.total:
            bar.total = event.total
        bar.unit = event.unit
        if event.stage and event.stage != bar.desc:
            bar.set_description_str(event.stage, refresh=False)
        bar.n = event.done
        bar.refresh()

    return update, bar.close


def status_line(args, render):
    """A one-line live status on stderr for open-ended jobs (recordings), redrawn at most twice a
    second, only on a terminal. ``render(event)`` turns a Progress into the line."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return (lambda event: None), (lambda: None)
    last = [0.0, False]

    def update(event) -> None:
        now = time.monotonic()
        if now - last[0] >= 0.5:
            last[0], last[1] = now, True
            print("\r\033[K" + render(event), end="", file=sys.stderr, flush=True)

    def done() -> None:
        if last[1]:
            print(file=sys.stderr)

    return update, done


def positive_floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals or any(not (v > 0) for v in vals):
        raise argparse.ArgumentTypeError(f"averaging times must be positive numbers, got {text!r}")
    return vals


def int_auto(text: str) -> int:
    return int(text, 0)
