"""The rollout progress bar: its estimate of the fraction done and what it prints."""

import io
import itertools
from types import SimpleNamespace

from reorient.rollout.progress import OBJECT_SIM_S, ProgressBar


def _bar() -> tuple[ProgressBar, io.StringIO]:
    out = io.StringIO()  # not a terminal: one line per update
    bar = ProgressBar("slip", out)
    bar.period = 0.0  # draw at every step
    return bar, out


def test_fraction_counts_objects_done_and_the_one_in_hand():
    bar, _ = _bar()
    bar(SimpleNamespace(time=1.0))
    assert bar.fraction() == 0.0  # not started: settling
    bar.start(3, 2.0)
    bar(SimpleNamespace(time=2.0 + OBJECT_SIM_S / 2))
    assert abs(bar.fraction() - 1 / 6) < 1e-9  # half of the first of three, at the prior
    bar(SimpleNamespace(time=2.0 + 10.0))
    bar.object_done()  # the first took 10 s: the others are expected to take as long
    assert abs(bar.fraction() - 1 / 3) < 1e-9
    bar(SimpleNamespace(time=2.0 + 10.0 + 30.0))  # the second takes far longer than expected
    f = bar.fraction()
    assert 0.5 < f < 1.0
    bar.add_objects(1)  # a retry is planned: the estimate goes down
    assert bar.fraction() < f
    for _ in range(2):
        bar.object_done()
    bar.object_done()
    assert bar.fraction() == 1.0


def test_fraction_never_decreases_while_an_object_is_in_hand():
    bar, _ = _bar()
    bar.start(2, 0.0)
    fractions = []
    for t in range(0, 40):
        bar(SimpleNamespace(time=float(t)))
        fractions.append(bar.fraction())
    assert all(b >= a for a, b in itertools.pairwise(fractions))
    assert fractions[-1] < 1.0


def test_lines_name_the_label_objects_and_eta_and_end_at_100_percent():
    bar, out = _bar()
    bar(SimpleNamespace(time=0.5))
    bar.start(3, 1.0)
    bar(SimpleNamespace(time=1.0 + 12.0))
    bar.object_done()
    bar(SimpleNamespace(time=14.0))
    bar.close()
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("slip [") and "settling" in lines[0]
    assert "1/3 objects" in lines[-2] and "ETA" in lines[-2]
    assert lines[-1].startswith("slip [" + "#" * 24 + "] 100% 1/3 objects")
    assert "ETA" not in lines[-1] and "\r" not in out.getvalue()
