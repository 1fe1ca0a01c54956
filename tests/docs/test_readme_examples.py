"""The README's scenario YAML example is a valid scenario (the Python examples run as doctests)."""

from __future__ import annotations

import re
from pathlib import Path

from teamsearch.sim import load_scenario

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_scenario_yaml_loads(tmp_path: Path) -> None:
    blocks = re.findall(r"```yaml\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    scenario_blocks = [b for b in blocks if b.startswith("world:")]
    assert scenario_blocks, "the README shows a scenario YAML example"
    for i, text in enumerate(scenario_blocks):
        path = tmp_path / f"example{i}.yaml"
        path.write_text(text, encoding="utf-8")
        spec = load_scenario(path)
        assert [a.name for a in spec.agents] == ["a1", "hsr"]
        assert spec.agents[1].max_speed_mps == 0.3
        assert spec.mode == "continuous"
