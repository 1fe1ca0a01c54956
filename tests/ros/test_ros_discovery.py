"""The shipped Fast DDS discovery profile: well-formed, picked up by the nodes, overridable.

The real-process tests run the nodes (``python -m teamsearch.ros ...``) in a private network
namespace beside ``rtps_sniff.py``, which reads the lease duration each participant announces
on the wire: the profile's 10 s when the nodes applied it, the user's value when the user set
``FASTDDS_DEFAULT_PROFILES_FILE``, Fast DDS's own 20 s when turned off. No times are asserted.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros_support import IN_CI, require_netns, require_ros_messages

require_ros_messages()

from teamsearch.ros.runtime import (  # noqa: E402
    DDS_PROFILE_OPT_OUT_ENV,
    DDS_PROFILE_PATH,
    apply_dds_profile,
    dds_profile_env,
)

REPO = Path(__file__).resolve().parents[2]
HARNESS = REPO / "tests" / "ros" / "ros_harness.py"
SNIFF = REPO / "tests" / "ros" / "rtps_sniff.py"
PARAMS = REPO / "src" / "teamsearch" / "data" / "ros" / "paper-13m-3r-v1.yaml"
TS = [sys.executable, "-m", "teamsearch.ros"]
NS = "{http://www.eprosima.com}"
FAST_DDS_DEFAULT_LEASE_S = 20.0  # Fast DDS documentation, discovery_config/leaseDuration
USER_ENVS = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE",
             DDS_PROFILE_OPT_OUT_ENV, "RMW_IMPLEMENTATION", "ROS_DISTRO")


def _duration_s(elem: ET.Element | None) -> float:
    assert elem is not None
    sec, nanosec = elem.find(f"{NS}sec"), elem.find(f"{NS}nanosec")
    assert sec is not None and sec.text is not None
    nanos = 0 if nanosec is None or nanosec.text is None else int(nanosec.text)
    return int(sec.text) + nanos * 1e-9


def _discovery_config(path: Path) -> ET.Element:
    root = ET.parse(path).getroot()
    assert root.tag == f"{NS}dds"
    participants = root.findall(f"{NS}profiles/{NS}participant")
    assert len(participants) == 1 and participants[0].get("is_default_profile") == "true"
    config = participants[0].find(f"{NS}rtps/{NS}builtin/{NS}discovery_config")
    assert config is not None
    return config


def _shipped_lease_s() -> float:
    return _duration_s(_discovery_config(DDS_PROFILE_PATH).find(f"{NS}leaseDuration"))


# --- the file -----------------------------------------------------------------------------


def test_shipped_profile_is_a_participant_profile_with_the_discovery_settings() -> None:
    config = _discovery_config(DDS_PROFILE_PATH)
    assert {child.tag for child in config} == {
        f"{NS}leaseAnnouncement", f"{NS}leaseDuration", f"{NS}initialAnnouncements"}
    announce_s = _duration_s(config.find(f"{NS}leaseAnnouncement"))
    lease_s = _duration_s(config.find(f"{NS}leaseDuration"))
    initial = config.find(f"{NS}initialAnnouncements")
    assert initial is not None
    count = initial.find(f"{NS}count")
    assert count is not None and count.text is not None and int(count.text) >= 1
    assert 0 < _duration_s(initial.find(f"{NS}period")) < announce_s
    # announced often enough that a late joiner waits under 2 s; several announcements may be
    # lost before a peer is given up
    assert 0 < announce_s < 2.0 and lease_s >= 5 * announce_s
    # no topic profiles: the QoS the nodes set in code is the QoS they get
    root = ET.parse(DDS_PROFILE_PATH).getroot()
    assert [child.tag for child in root.iter() if child.tag.endswith(("data_writer",
            "data_reader", "topic", "publisher", "subscriber"))] == []


def test_shipped_profile_uses_only_elements_of_the_installed_fast_dds_schema() -> None:
    xsd = Path(sys.prefix) / "share" / "fastdds" / "fastdds_profiles.xsd"
    if not xsd.exists():
        reason = f"no Fast DDS schema at {xsd}"
        if IN_CI:
            pytest.fail(f"CI=true but {reason}", pytrace=False)
        pytest.skip(reason)
    declared = {e.get("name") for e in ET.parse(xsd).getroot().iter(
        "{http://www.w3.org/2001/XMLSchema}element")}
    used = {e.tag.removeprefix(NS) for e in ET.parse(DDS_PROFILE_PATH).getroot().iter()}
    assert used - declared == set()


# --- when the nodes apply it --------------------------------------------------------------


@pytest.mark.parametrize(
    ("environ", "added"),
    [
        ({}, ["FASTDDS_DEFAULT_PROFILES_FILE"]),
        ({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}, ["FASTDDS_DEFAULT_PROFILES_FILE"]),
        ({"ROS_DISTRO": "kilted"}, ["FASTDDS_DEFAULT_PROFILES_FILE"]),
        ({"ROS_DISTRO": "jazzy"}, ["FASTDDS_DEFAULT_PROFILES_FILE",
                                   "FASTRTPS_DEFAULT_PROFILES_FILE"]),
        ({"ROS_DISTRO": "humble"}, ["FASTDDS_DEFAULT_PROFILES_FILE",
                                    "FASTRTPS_DEFAULT_PROFILES_FILE"]),
        ({"FASTDDS_DEFAULT_PROFILES_FILE": "/my/dds.xml"}, []),
        ({"FASTDDS_DEFAULT_PROFILES_FILE": ""}, []),
        ({"FASTRTPS_DEFAULT_PROFILES_FILE": "/my/old.xml", "ROS_DISTRO": "humble"}, []),
        ({DDS_PROFILE_OPT_OUT_ENV: "0"}, []),
        ({DDS_PROFILE_OPT_OUT_ENV: "off"}, []),
        ({DDS_PROFILE_OPT_OUT_ENV: "1"}, ["FASTDDS_DEFAULT_PROFILES_FILE"]),
        ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, []),
    ],
)
def test_profile_env_leaves_a_configured_fast_dds_alone(
    environ: dict[str, str], added: list[str], tmp_path: Path
) -> None:
    env = dds_profile_env(environ, cwd=tmp_path)
    assert sorted(env) == added
    assert all(Path(v) == DDS_PROFILE_PATH for v in env.values())


@pytest.mark.parametrize("name", ["DEFAULT_FASTDDS_PROFILES.xml", "DEFAULT_FASTRTPS_PROFILES.xml"])
def test_a_profiles_file_in_the_working_directory_wins(name: str, tmp_path: Path) -> None:
    assert dds_profile_env({}, cwd=tmp_path) != {}
    (tmp_path / name).write_text("<dds/>")
    assert dds_profile_env({}, cwd=tmp_path) == {}


def test_apply_adds_to_the_given_environment_only_what_is_missing() -> None:
    environ = {"PATH": "/bin"}
    added = apply_dds_profile(environ)
    assert environ == {"PATH": "/bin", **added} and added
    assert apply_dds_profile(environ) == {}  # now configured: nothing more


# --- picked up by the real nodes ----------------------------------------------------------


def _run(procs: list[dict[str, Any]], tmp_path: Path, env: dict[str, str]) -> dict[str, Any]:
    spec = {"domain_id": int(np.random.default_rng().integers(1, 200)), "timeout_s": 150,
            "procs": procs}
    spec_path = tmp_path / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out = subprocess.run(["unshare", "-n", sys.executable, str(HARNESS), str(spec_path)],
                         capture_output=True, text=True, timeout=240, cwd=REPO, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def _leases(tmp_path: Path, nodes: dict[str, list[str]], *, env: dict[str, str]) -> list[float]:
    """The lease durations the participants of ``nodes`` announce (one each)."""
    procs: list[dict[str, Any]] = [
        {"name": "sniff", "argv": [sys.executable, str(SNIFF), str(len(nodes)), "120"],
         "wait": True}]
    procs += [{"name": name, "argv": argv, "start": {"when": {"proc": "sniff",
                                                               "regex": "^ready$"}}}
              for name, argv in nodes.items()]
    result = _run(procs, tmp_path, env)
    assert result["ok"], result
    heard = [json.loads(line) for line in result["procs"]["sniff"]["stdout"]
             if line.startswith("{")]
    stderr = "\n".join(result["procs"][name]["stderr"] for name in nodes)
    assert len(heard) == len(nodes), stderr[-3000:]
    # no XML error from Fast DDS, no warning from the rmw about the profiles variables
    assert "XMLPARSER" not in stderr and "PROFILES_FILE" not in stderr, stderr[-3000:]
    return [float(h["lease_s"]) for h in heard]


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in USER_ENVS}


@pytest.fixture(scope="module")
def _netns() -> None:
    require_netns()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")
@pytest.mark.usefixtures("_netns")
def test_every_node_announces_the_shipped_lease(tmp_path: Path) -> None:
    nodes = {
        "serve": [*TS, "serve", "--params", str(PARAMS), "--quiet"],
        "agent": [*TS, "agent", "--name", "robot2", "--params", str(PARAMS), "--quiet"],
        "sim": [*TS, "sim", "paper-13m-3r-v1", "--params", str(PARAMS)],
    }
    assert _shipped_lease_s() != FAST_DDS_DEFAULT_LEASE_S  # else this test could not fail
    assert _leases(tmp_path, nodes, env=_clean_env()) == [_shipped_lease_s()] * 3


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")
@pytest.mark.usefixtures("_netns")
def test_the_users_profile_wins_and_the_opt_out_gives_fast_dds_defaults(tmp_path: Path) -> None:
    serve = {"serve": [*TS, "serve", "--params", str(PARAMS), "--quiet"]}
    user_lease_s = 7.0
    mine = tmp_path / "mine.xml"
    mine.write_text(
        '<?xml version="1.0" encoding="UTF-8"?><dds xmlns="http://www.eprosima.com"><profiles>'
        '<participant profile_name="mine" is_default_profile="true"><rtps><builtin>'
        f"<discovery_config><leaseDuration><sec>{user_lease_s:.0f}</sec></leaseDuration>"
        "</discovery_config></builtin></rtps></participant></profiles></dds>")
    user_env = {**_clean_env(), "FASTDDS_DEFAULT_PROFILES_FILE": str(mine)}
    assert _leases(tmp_path, serve, env=user_env) == [user_lease_s]
    off_env = {**_clean_env(), DDS_PROFILE_OPT_OUT_ENV: "0"}
    assert _leases(tmp_path, serve, env=off_env) == [FAST_DDS_DEFAULT_LEASE_S]
