"""The bench's statistics of identity-scored searches (a crowd): confirmations, wrong ones."""

from __future__ import annotations

from teamsearch.experiments.bench import summarize_rows


def _row(k: int, wrong: bool | None, t: float | None, looks: int) -> dict[str, object]:
    return {"scenario": "crowd", "planner": "p", "agents": 3, "episode": k,
            "found": wrong is not None, "time_to_find_s": t, "time_to_confirmed_find_s": t,
            "wrong_confirmation": wrong, "verification_looks": looks}


def test_wrong_confirmations_are_counted_over_every_episode() -> None:
    rows = [_row(0, False, 10.0, 4), _row(1, True, 5.0, 2), _row(2, None, None, 6),
            _row(3, False, 20.0, 0)]
    g = summarize_rows(rows)[0]
    assert g["confirmed"] == 3 and g["wrong_confirmations"] == 1
    assert g["wrong_confirmation_rate"] == 0.25
    assert g["verification_looks"]["mean"] == 3.0


def test_searches_without_identity_scores_get_no_such_statistics() -> None:
    rows = [{"scenario": "s", "planner": "p", "agents": 1, "episode": 0, "found": True,
             "time_to_find_s": 3.0, "wrong_confirmation": None, "verification_looks": 0}]
    assert "wrong_confirmations" not in summarize_rows(rows)[0]
