"""Chapter 9 case study (rotorlab.cases.chapter9), quick mode: the table is complete and honest.

Reference: statuses must be one of the documented values and every "differs" must carry an
explanation; the regulation row must agree (checked independently in
tests/machining/test_speed_regulation.py).
"""

from rotorlab.cases.chapter9 import run


def test_quick_run_rows(tmp_path):
    out = run(tmp_path, quick=True)
    assert out.chapter == "chapter9"
    assert len(out.rows) >= 12
    for r in out.rows:
        assert r.status in ("agrees", "differs", "qualitative")
        if r.status == "differs":
            assert r.why
    by = {r.quantity: r for r in out.rows}
    assert by["spindle-speed regulation from chatter at 4 mm"].status == "agrees"
    assert (tmp_path / "chapter9_time_4mm.png").exists()
    assert out.summary["four_mm"]["2125.0" if "2125.0" in out.summary["four_mm"] else 2125.0]["label"] == "stable"
