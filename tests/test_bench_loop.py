"""sims/bench_loop.py runs in its --quick mode and prints its numbers."""

import io
import re
from contextlib import redirect_stdout

from conftest import load_sim


def test_bench_loop_quick_prints_ratios_and_costs():
    bench = load_sim("bench_loop")
    out = io.StringIO()
    with redirect_stdout(out):
        assert bench.main(["--quick", "--truth_in_loop"]) == 0
    text = out.getvalue()
    ratio = float(re.search(r"ratio loop / baseline: ([0-9.]+)", text).group(1))
    assert 0 < ratio < 1  # the safety logic costs time; a ratio above 1 would be a broken baseline
    floor = float(re.search(r"ratio without safety logic / baseline: ([0-9.]+)", text).group(1))
    assert 0 < floor < 1  # the screwing Diagram has Python systems the nominal one has not
    inside = float(re.search(r"truth blocks inside it: +([0-9.]+)", text).group(1))
    episode = float(re.search(r"whole episode \(loop \+ replay of the truth blocks\): +([0-9.]+)",
                              text).group(1))
    assert inside > 0 and episode > 0
    for block in ("protective_hull (cuboid)", "protective_hull (capsules)",
                  "separation_monitor", "velocity_limiter"):
        assert re.search(re.escape(block) + r".*us", text), block
