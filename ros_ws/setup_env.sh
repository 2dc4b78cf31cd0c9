#!/usr/bin/env bash
# Create or update the project venv (.venv) with pinned versions, and install the
# three ROS packages into it (editable) plus the fallback `ros2` command.
# Idempotent and quick when nothing changed (a hash of the requirement files).
#   ros_ws/setup_env.sh            install what is missing
#   ros_ws/setup_env.sh --relock   re-resolve and rewrite requirements/lock.txt
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${NAO_VENV:-$root/.venv}"
py="${PYTHON:-python3}"
req="$root/requirements"

if [ -f /opt/ros/jazzy/setup.bash ] && [ -z "${NAO_FORCE_VENV:-}" ]; then
  # a real ROS 2 Jazzy install (the Docker image): build the colcon workspace so that
  # ros2 run / ros2 launch and the tests find the packages
  command -v colcon >/dev/null || { echo "setup_env: /opt/ros/jazzy is here but colcon is not:" \
    "apt-get install python3-colcon-common-extensions" >&2; exit 1; }
  if [ ! -f "$root/ros_ws/install/setup.bash" ] || [ -n "$(find "$root"/*/setup.py "$root"/*/package.xml \
       -newer "$root/ros_ws/install/setup.bash" 2>/dev/null)" ]; then
    echo "setup_env: real ROS 2 Jazzy found; building ros_ws with colcon" >&2
    # shellcheck disable=SC1091
    (set +u; source /opt/ros/jazzy/setup.bash; cd "$root/ros_ws" && colcon build --symlink-install >&2)
  fi
  exit 0
fi

# prerequisites of the venv: Python >= 3.11 (requirements/lock.txt pins need it) and venv
if ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "setup_env: $py is $("$py" --version 2>&1 || echo missing); the pinned requirements need" \
       "Python >= 3.11 (set PYTHON=python3.11 or install it)" >&2
  exit 1
fi
if ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then
  echo "setup_env: $py has no venv/ensurepip module; install it (Debian/Ubuntu:" \
       "apt-get install python3-venv)" >&2
  exit 1
fi

stamp="$venv/.nao_stack_stamp"
want="$( { cat "$req"/*.txt "$0" "$root"/*/setup.py "$root"/ros_ws/ros2_fallback/setup.py 2>/dev/null || true; } | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ "${1:-}" != "--relock" ]; then
  exit 0
fi

if [ ! -x "$venv/bin/python" ]; then
  echo "setup_env: creating venv $venv with $($py --version)" >&2
  "$py" -m venv "$venv"
fi
pip=("$venv/bin/python" -m pip --disable-pip-version-check -q)
echo "setup_env: installing pinned requirements (first time: about a minute)" >&2
if [ "${1:-}" = "--relock" ]; then
  "${pip[@]}" install -r "$req/venv.txt" -r "$req/base.txt" -r "$req/test.txt"
  { head -2 "$req/lock.txt"; "$venv/bin/python" -m pip freeze --exclude-editable | grep -vE '^(nao_|mode_planner|ros2-fallback)'; } > "$req/lock.txt.new"
  mv "$req/lock.txt.new" "$req/lock.txt"
else
  "${pip[@]}" install -c "$req/lock.txt" -r "$req/venv.txt" -r "$req/base.txt" -r "$req/test.txt"
fi
echo "setup_env: installing the project packages (editable)" >&2
for p in nao_sim_bridge nao_gait_nodes mode_planner_node ros_ws/ros2_fallback; do
  [ -f "$root/$p/setup.py" ] && "${pip[@]}" install --no-deps --no-build-isolation -e "$root/$p"
done
echo "$want" > "$stamp"
echo "setup_env: ready ($venv)" >&2
