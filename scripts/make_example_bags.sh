#!/usr/bin/env bash
# Regenerate the example bags of bags/ch3/ (bags/README.md): each Ch.3 run of the README table as a
# lockstep graph run recorded by the launcher, then the report over all of them.
# Only the topics the report needs are recorded (sync_error, desired, /ring, node status), which
# keeps each bag well under 1 MB. Lockstep runs are bit-identical, so the bags come out the same
# (except for wall-clock log times). Uses the current ROS_DOMAIN_ID.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# Arguments are checked before the bootstrap, so --help and mistakes cost nothing.
if [ $# -gt 0 ]; then
  case $1 in
    -h|--help)
      cat <<USAGE
usage: make_example_bags.sh [-h]

Re-records the example bags of $root/bags/ch3 (bags/README.md; existing ones are replaced):
each Ch.3 run of the README table as a lockstep graph run, then the report over all of them.
Takes no arguments; uses the current ROS_DOMAIN_ID.

  -h, --help  show this help and exit
USAGE
      exit 0 ;;
    *) echo "make_example_bags.sh: error: takes no arguments, got $* (see make_example_bags.sh --help)" >&2; exit 2 ;;
  esac
fi
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
out=$root/bags/ch3
topics=('/agent_*/sync_error' '/agent_*/desired' /ring '*/status')
cases=(
  "setpoint_sync ch3_setpoint_sync.yaml"
  "setpoint_pd ch3_setpoint_pd.yaml"
  "tracking_sync ch3_tracking_sync.yaml"
  "tracking_sync_alpha_0.1 ch3_tracking_sync.yaml --set law.gains.alpha=0.1"
  "tracking_sync_alpha_1 ch3_tracking_sync.yaml --set law.gains.alpha=1.0 --set allow_unproven=true --set monitor.max_limit_reversals=200"
  "tracking_pd ch3_tracking_pd.yaml"
  "tracking_ablation ch3_tracking_ablation.yaml"
  "disturbed_sync ch3_disturbed_sync.yaml"
  "disturbed_pd ch3_disturbed_pd.yaml"
)
mkdir -p "$out"
bags=()
for case in "${cases[@]}"; do
  read -r name scenario extra <<<"$case"
  rm -rf "${out:?}/$name" "$out/.$name.run"
  # shellcheck disable=SC2086  # $extra is a list of launcher arguments
  python -m sync_tools.launch "$root/scenarios/$scenario" --record "$out/$name" --topics "${topics[@]}" $extra
  # Transient handshake file of the launcher; not part of the run's description.
  rm -f "$out/.$name.run/recorder.ready"
  bags+=("$out/$name")
done
du -sh "${bags[@]}"
python -m sync_tools.report --no-plots "${bags[@]}"
