"""The command line shared by the model generators (`models/*/make_*.py`): write the generated file,
or with `--check` exit 1 if the committed one differs from what the generator makes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable


def generator_main(argv, *, description: str, output: Path, make_text: Callable[[], str],
                   generator: str) -> int:
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--check", action="store_true",
                        help=f"exit 1 if {output.name} differs from the generated text")
    parser.add_argument("--output", type=Path, default=output)
    args = parser.parse_args(argv)
    text = make_text()
    if args.check:
        current = args.output.read_text() if args.output.is_file() else None
        if current != text:
            print(f"{args.output} is out of date; run {generator}", file=sys.stderr)
            return 1
        return 0
    args.output.write_text(text)
    print(f"wrote {args.output}")
    return 0
