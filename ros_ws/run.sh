#!/usr/bin/env bash
# The main job: set up what is needed, start the walking graph with `ros2 run` (the MuJoCo
# bridge with the 0.5 ms stabilizer in-process, the 5 ms state manager, the 20 ms gait
# planner) in lockstep, record every topic to a rosbag2 MCAP bag, stop cleanly when the run
# is done, then print the bag's summary and the run's figures (DESIGN.md §7).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"

usage() {
  cat <<USAGE
Usage: ros_ws/run.sh [options]

  --gait NAME        zmp_preview | lipm3d | walk2014 | mode_planner | dmp   (default zmp_preview; dmp: the learned primitives with PoWER's weights, ignores --vx/--vy/--wz)
  --vx V --vy V --wz W   walk command [m/s, m/s, rad/s]       (default 0.1 0 0)
  --duration S       sim seconds to walk, > 0                   (default 10)
  --push-at S        scripted push at sim time S [s]            (default: none)
  --push-force F     push force fx,fy,fz [N] for 0.1 s          (default 0,10,0; needs --push-at)
  --realtime         pace the bridge to the wall clock (default: lockstep, deterministic)
  --rtf F            real-time factor of --realtime (default 1.0; on a 2-core machine at 1.0
                     2-59 % of the 5 ms cycles end late and 1 of 5 measured 20 s walks fell,
                     README "Speed (issue 11)"; a tier that stops answering puts the robot in a
                     safe stand, README "Reliability")
  --bag DIR          bag directory to create (default bags/runs/<time>_<gait>)
  --fast-streams     also record the 0.5 ms streams (large bags)
  --bridge-param P   an extra bridge parameter NAME:=VALUE (repeatable), e.g.
                     fast_streams_reliable:=false or clock_every_step:=false (README Speed, part Q)
  -h, --help         this help

Exit status: 0 when the run finished and the bag was written (also when a node had to be
stopped with SIGTERM/SIGKILL afterwards: a warning then says so); that of
ros_ws/start_graph.sh otherwise (3: a node never appeared, 4: a node died, ...).
USAGE
}

gait=zmp_preview; vx=0.1; vy=0.0; wz=0.0; duration=10; push_at=""; push_force="0,10,0"
mode=lockstep; rtf=1.0; bag=""; fast=false; push_force_set=""; rtf_set=""; bridge_extra=""
while [ $# -gt 0 ]; do
  case "$1" in
    --gait|--vx|--vy|--wz|--duration|--push-at|--push-force|--rtf|--bag|--bridge-param)
      [ $# -ge 2 ] || { echo "run.sh: $1 needs a value (see --help)" >&2; exit 2; } ;;
  esac
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --gait) gait="$2"; shift 2 ;;
    --vx) vx="$2"; shift 2 ;;
    --vy) vy="$2"; shift 2 ;;
    --wz) wz="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --push-at) push_at="$2"; shift 2 ;;
    --push-force) push_force="$2"; push_force_set=1; shift 2 ;;
    --realtime) mode=realtime; shift ;;
    --rtf) rtf="$2"; rtf_set=1; shift 2 ;;
    --bag) bag="$2"; shift 2 ;;
    --fast-streams) fast=true; shift ;;
    --bridge-param)
      [[ "$2" =~ ^[a-z_]+:=[^[:space:]]+$ ]] || { echo "run.sh: --bridge-param must be NAME:=VALUE, got '$2'" >&2; exit 2; }
      bridge_extra+=" -p $2"; shift 2 ;;
    *) echo "run.sh: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
num() { [[ "$1" =~ ^-?[0-9]+([.][0-9]+)?$ ]] || { echo "run.sh: $2 must be a number, got '$1'" >&2; exit 2; }; }
num "$rtf" --rtf; num "$vx" --vx; num "$vy" --vy; num "$wz" --wz; num "$duration" --duration
pos() { awk -v x="$1" 'BEGIN { exit !(x + 0 > 0) }' || { echo "run.sh: $2 must be > 0, got '$1'" >&2; exit 2; }; }
pos "$duration" --duration; pos "$rtf" --rtf    # the bridge reads duration_s 0 as "run until stopped"
[ -z "$push_at" ] || { num "$push_at" --push-at; [[ "$push_at" != -* ]] || { echo "run.sh: --push-at must be >= 0, got '$push_at'" >&2; exit 2; }; }
IFS=, read -r fx fy fz extra <<<"$push_force,"
[ -z "$extra" ] && [ -n "$fz" ] || { echo "run.sh: --push-force must be fx,fy,fz (three numbers), got '$push_force'" >&2; exit 2; }
num "$fx" "--push-force fx"; num "$fy" "--push-force fy"; num "$fz" "--push-force fz"
[ -z "$push_force_set" ] || [ -n "$push_at" ] || { echo "run.sh: --push-force needs --push-at (no push is scripted without it)" >&2; exit 2; }
[ -z "$rtf_set" ] || [ "$mode" = realtime ] || { echo "run.sh: --rtf needs --realtime (lockstep runs as fast as the tiers answer)" >&2; exit 2; }
case "$gait" in zmp_preview|lipm3d|walk2014|mode_planner|dmp) ;; *) echo "run.sh: unknown gait '$gait'; choose one of zmp_preview, lipm3d, walk2014, mode_planner, dmp" >&2; exit 2 ;; esac

"$here/setup_env.sh"
# shellcheck disable=SC1091
source "$here/env.sh"
cd "$root"
f() { python3 -c "import sys; print(repr(float(sys.argv[1])))" "$1"; }   # 0.1 -> 0.1, 1 -> 1.0
cmd="[$(f "$vx"),$(f "$vy"),$(f "$wz")]"
[ -n "$bag" ] || bag="bags/runs/$(date +%Y%m%d-%H%M%S)_${gait}"
mkdir -p "$(dirname "$bag")"
[ ! -e "$bag" ] || { echo "run.sh: $bag exists already" >&2; exit 2; }

bridge="nao_sim_bridge bridge --ros-args -p mode:=$mode -p duration_s:=$(f "$duration")"
tier_mode="-p lockstep:=true"   # the tiers wait for each other (lockstep) or take the latest (realtime)
if [ "$mode" = realtime ]; then
  bridge+=" -p real_time_factor:=$(f "$rtf")"; tier_mode="-p lockstep:=false"
fi
bridge+=" -p controller:=nao_gait_nodes.control.stabilizer:Stabilizer -p controller_gait:=$gait"
bridge+=" -p lockstep_wait_topic:=/gait/reference -p publish_fast_streams:=$fast"
bridge+=" -p start_when_subscribed:=/clock,/ground_truth/odom,/ground_truth/com,/joint_states_5ms,/stabilizer/state"
bridge+="$bridge_extra"
if [ -n "$push_at" ]; then
  bridge+=" -p push_at_s:=$(f "$push_at") -p push_force_N:=[$(f "$fx"),$(f "$fy"),$(f "$fz")]"
fi
# the 20 ms planner: the gait node for every gait, except the parallel walk/run/hop planner, whose
# own node (mode_planner_node) also publishes the ranking on /planner/mode and mode changes on /events
planner="gait_planner: nao_gait_nodes gait_node"
[ "$gait" != mode_planner ] || planner="mode_planner: mode_planner_node mode_planner"
what="walking ($vx, $vy, $wz)"; report_cmd="$vx $vy $wz"
# dmp plays the learned primitives and ignores the command: report it as uncommanded, not "along 0.1 m/s"
[ "$gait" != dmp ] || { what="playing the learned primitives (the command is ignored)"; report_cmd="0 0 0"; }
echo "run.sh: $gait $what for $duration s of sim time ($mode); bag $bag"
set +e
"$here/start_graph.sh" --until nao_sim_bridge --grace 10 \
  --node "rosbag2_recorder: nao_sim_bridge recorder -a -o $bag" \
  --node "state_manager: nao_gait_nodes state_manager --ros-args $tier_mode" \
  --node "$planner --ros-args -p gait:=$gait -p command:=$cmd $tier_mode" \
  --node "nao_sim_bridge: $bridge"
rc=$?
set -e
if [ "$rc" = 5 ]; then
  # the bridge finished its duration (exit 0) and every node was stopped, but one needed SIGTERM
  # or SIGKILL after the grace period: the run is complete; say so and report it
  echo "run.sh: warning: a node needed SIGTERM/SIGKILL to stop (logs above); the run itself completed" >&2
  rc=0
fi
[ "$rc" = 0 ] || { echo "run.sh: the graph ended with status $rc (logs above)" >&2; exit "$rc"; }
echo
ros2 bag info "$bag"
echo
# shellcheck disable=SC2086
python3 -m nao_gait_nodes.evaluation.bag_report "$bag" --command $report_cmd --gait "$gait"
