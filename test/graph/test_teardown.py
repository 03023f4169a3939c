"""A node process that finished its run but does not end (rclpy rarely hangs in its teardown, with
the GIL held, so no Python watchdog runs): the launcher stops it and counts the run as done, saying
so; a node that had not finished is still a failure."""

from support import SCENARIOS, launch

SCENARIO = SCENARIOS / "ch3_disturbed_sync.yaml"
# After the node exits, its process "hangs" ignoring SIGINT and SIGTERM, as a hung teardown does,
# until the launcher's SIGKILL.
HANG_AFTER = 'bash -c \'trap "" INT TERM; "$@"; exec sleep 60\' hang'


def test_a_finished_node_hung_in_its_teardown_is_stopped_and_the_run_is_done(domain_id):
    done = launch(SCENARIO, "--set", "duration=0.05", "--exec-prefix", f"/agent_2/*={HANG_AFTER}", domain=domain_id)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (
        "launch: /agent_2/controller had finished but was killed by SIGKILL in its teardown; counted as done"
        in done.stderr
    ), done.stderr[-2000:]
    assert "200 steps done" in done.stdout + done.stderr
