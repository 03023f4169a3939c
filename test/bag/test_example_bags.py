"""The example bags of bags/ (bags/README.md): a format regression, and the README's Ch.3 table.

Each bag must keep reading with three independent readers (rosbags, mcap_ros2, our own), its
metadata.yaml must describe its .mcap exactly, and the report on it must give the numbers the
README's Ch.3 table prints (lockstep runs are bit-identical, so the digits are exact).
"""

import collections
import json
import subprocess
import sys
import warnings

import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from support import ROOT, SCENARIOS, launch
from sync_tools.bag.reader import read_decoded, read_messages

with warnings.catch_warnings():
    # The module warns that it is deprecated in favour of make_reader; it is the plain decoder.
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

BAGS = ROOT / "bags" / "ch3"
# The README's Ch.3 table as printed, mrad: peak |e|, RMS e, peak |eps|, RMS eps (peak over the
# agents, RMS averaged over them); peaks have 4 significant digits, RMS values 3.
README_CH3 = {
    "setpoint_sync": ("6280", "1.6e+03", "6104", "1.26e+03"),
    "setpoint_pd": ("6280", "1.81e+03", "6627", "1.66e+03"),
    "tracking_sync": ("0.08457", "0.0501", "0.04529", "0.0187"),
    "tracking_sync_alpha_0.1": ("0.08886", "0.0508", "0.06964", "0.0284"),
    "tracking_sync_alpha_1": ("1.188", "0.324", "1.085", "0.331"),
    "tracking_pd": ("0.09142", "0.0514", "0.07928", "0.0326"),
    "tracking_ablation": ("0.09103", "0.0513", "0.07898", "0.0325"),
    "disturbed_sync": ("0.2594", "0.0602", "0.2882", "0.0619"),
    "disturbed_pd": ("0.4279", "0.0746", "0.5035", "0.104"),
}
README_FORMATS = {"peak_e": ".4g", "rms_e": ".3g", "peak_eps": ".4g", "rms_eps": ".3g"}
MAX_BAG_BYTES = 700_000


def report(*args) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [sys.executable, "-m", "sync_tools.report", "--no-plots", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return done


def test_launcher_records_only_the_chosen_topics(tmp_path, domain_id):
    """How the examples were made (scripts/make_example_bags.sh), on a 40-step run: the nodes
    still find the recorder on every topic they wait for it on, but only the chosen ones are kept."""
    bag = tmp_path / "subset"
    done = launch(
        SCENARIOS / "ch3_tracking_sync.yaml",
        "--record",
        bag,
        "--set",
        "duration=0.01",
        "--topics",
        "/agent_*/sync_error",
        "/ring",
        domain=domain_id,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    counted = collections.Counter(topic for topic, _, _, _ in read_messages(bag))
    assert dict(counted) == {"/ring": 1, **{f"/agent_{i}/sync_error": 40 for i in (1, 2, 3)}}


@pytest.mark.parametrize(
    "args, reason",
    [
        (["--topics", "/ring"], "--topics: only allowed with --record DIR"),
        (["--record", "BAG", "--topics", "/agent_*/nothing"], "matches no topic of this graph"),
    ],
)
def test_launcher_refuses_bad_topic_selections(tmp_path, domain_id, args, reason):
    args = [str(tmp_path / "bag") if a == "BAG" else a for a in args]
    done = launch(SCENARIOS / "ch3_tracking_sync.yaml", *args, domain=domain_id, timeout=60)
    assert done.returncode == 2 and reason in done.stderr and not (tmp_path / "bag").exists()


def test_the_examples_are_the_readme_cases():
    assert sorted(p.name for p in BAGS.iterdir() if not p.name.startswith(".")) == sorted(README_CH3)


@pytest.mark.parametrize("name", sorted(README_CH3))
def test_metadata_describes_the_mcap(name):
    bag = BAGS / name
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["ros_distro"] == "jazzy"
    assert meta["relative_file_paths"] == [f"{name}_0.mcap"] == [f["path"] for f in meta["files"]]
    size = (bag / f"{name}_0.mcap").stat().st_size
    assert size < MAX_BAG_BYTES, f"{name}: {size} bytes"
    counted = collections.Counter(topic for topic, _, _, _ in read_messages(bag))
    listed = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert listed == dict(counted)
    assert meta["message_count"] == sum(counted.values()) == meta["files"][0]["message_count"]
    for entry in meta["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        assert topic["serialization_format"] == "cdr" and topic["type_description_hash"].startswith("RIHS01_")
        assert topic["offered_qos_profiles"], topic["name"]
    # The report's topics are complete: one sync_error per agent and step.
    steps = round(yaml.safe_load((BAGS / f".{name}.run" / "scenario.yaml").read_text())["duration"] / 0.00025)
    assert [counted[f"/agent_{i}/sync_error"] for i in (1, 2, 3)] == [steps] * 3


@pytest.mark.parametrize("name", sorted(README_CH3))
def test_rosbags_and_mcap_ros2_decode_every_message(name):
    bag = BAGS / name
    # ours: the current type, or the bag's stored definition for a type changed since (DesiredState)
    ours = [(topic, msg) for topic, _, _, msg in read_decoded(bag)]
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        theirs = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages()]
    decoded = [(m.channel.topic, m.ros_msg) for m in read_ros2_messages(str(bag / f"{name}_0.mcap"))]
    assert len(ours) == len(theirs) == len(decoded)
    # Same topics in the same order, and the same numbers in every SyncError.
    assert [t for t, _ in ours] == [t for t, _ in theirs] == [t for t, _ in decoded]
    for (topic, a), (_, b), (_, c) in zip(ours, theirs, decoded):
        if topic.endswith("/sync_error"):
            assert a.step == b.step == c.step
            assert list(a.e) == list(b.e) == list(c.e) and list(a.w) == list(b.w) == list(c.w)


def test_report_reproduces_the_readme_ch3_table():
    doc = json.loads(report("--json", *(BAGS / name for name in README_CH3)).stdout)
    got = {}
    for entry in doc["bags"]:
        s = entry["all"]
        # the only warning: the book's Delta_C against our axes' viscous C (Theorem 3.2), allowed by name
        assert entry["unit"] == "rad" and all(
            w.startswith("the run was started outside its guarantees (allow_unproven): Theorem 3.2")
            for w in entry["warnings"]
        ), entry["warnings"]
        got[entry["label"]] = tuple(format(1e3 * s[k], f) for k, f in README_FORMATS.items())
    assert got == README_CH3


@pytest.mark.parametrize("case", ["tracking", "disturbed"])
def test_ratio_view_gives_pd_over_sync(case):
    sync, pd = BAGS / f"{case}_sync", BAGS / f"{case}_pd"
    doc = json.loads(report("--json", sync, pd).stdout)
    (ratio,) = doc["ratios"]
    assert doc["reference"] == f"{case}_sync" and ratio["bag"] == f"{case}_pd"
    assert ratio["all"]["peak_eps"] == pytest.approx(1.75, abs=0.05)
    text = report(sync, pd).stdout
    (row,) = [line for line in text.splitlines() if line.startswith(f"{case}_pd ") and " all " in line]
    assert row.split()[5] == f"{ratio['all']['peak_eps']:.2f}×"
