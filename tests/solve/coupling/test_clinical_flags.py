"""Clinical thresholds that reports flag: a portal pressure above 20 mmHg after a hepatectomy
(cosim.model.components.library.THRESHOLDS), in `cosim compare`'s table."""

from cosim.app.compare import _markdown
from cosim.model.components.library import THRESHOLDS, flags

MMHG = 133.322387415


def test_a_portal_pressure_above_20_mmhg_is_flagged_with_its_source():
    lines = flags("Cosim.Organs.LiverPortalFlow", "liver", {"P_pv": 20.7 * MMHG})
    assert len(lines) == 1
    assert "liver.P_pv = 20.7 mmHg above 20 mmHg" in lines[0] and "Allard" in lines[0]


def test_below_the_threshold_or_other_models_nothing_is_flagged():
    assert flags("Cosim.Organs.LiverPortalFlow", "liver", {"P_pv": 13.7 * MMHG}) == []
    assert flags("Cosim.Organs.Liver", "liver", {"P_pv": 30 * MMHG}) == []
    assert flags("Cosim.Organs.LiverPortalFlow", "liver", {}) == []
    assert all(th.source and th.meaning for ths in THRESHOLDS.values() for th in ths)


def test_the_comparison_table_lists_the_flags():
    rows = [{"scenario": s, "quantity": "liver.P_pv", "mean": m, "min": m, "max": m}
            for s, m in (("intact", 7.6 * MMHG), ("resected_90", 20.7 * MMHG))]
    flagged = ["resected_90: " + flags("Cosim.Organs.LiverPortalFlow", "liver",
                                       {"P_pv": 20.7 * MMHG})[0]]
    md = _markdown(rows, ["intact", "resected_90"], ["liver.P_pv"], flagged)
    assert "Flags:" in md and "* resected_90: liver.P_pv = 20.7 mmHg" in md
    assert "Flags:" not in _markdown(rows, ["intact", "resected_90"], ["liver.P_pv"])
