"""The one progress display: lines off a terminal (name, elapsed, estimate left), tqdm on one."""

from __future__ import annotations

import io

from ssrms_compare.experiment.progress import Progress, is_terminal


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_off_a_terminal_one_line_per_finished_item_with_the_estimate_left():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(400, "free_motion", "steps", stream, clock=clock)
    progress.item_at("dls", 50)  # no line for partial work
    assert stream.getvalue() == ""
    clock.now += 10.0
    progress.finish("dls", 100)
    clock.now += 30.0
    progress.finish("ik-han", 100, failed=True)
    progress.close()
    lines = stream.getvalue().splitlines()
    # 100 of 400 steps in 10 s: 300 left at 10 s per 100 steps = 30 s
    assert lines[0] == "free_motion: dls done (100/400 steps), 10.0 s elapsed, about 30.0 s left"
    assert lines[1] == (
        "free_motion: ik-han FAILED (200/400 steps), 40.0 s elapsed, about 40.0 s left"
    )


def test_weighted_stages_count_items_and_estimate_by_weight():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(10.0, "reproduce", "stages", stream, bar=False, items=3, clock=clock)
    clock.now += 65.0
    progress.finish("report", 2.0, note=" in 65.0 s")
    assert stream.getvalue() == (
        "reproduce: report done in 65.0 s (1/3 stages), 1 min 05 s elapsed, about 4 min 20 s left\n"
    )


def test_on_a_terminal_a_tqdm_bar_counts_the_units():
    stream = io.StringIO()
    progress = Progress(4, "sweep seeds", "runs", stream, bar=True)
    for k in range(4):
        progress.finish(f"p{k}", 1)
    progress.close()
    text = stream.getvalue()
    assert "sweep seeds" in text and "4/4" in text and "100%" in text
    assert "done (" not in text  # no lines beside the bar


def test_a_string_buffer_is_not_a_terminal():
    assert not is_terminal(io.StringIO())
