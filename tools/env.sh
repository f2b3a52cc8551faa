# Source me (bash): the slung environment for this workspace.
# Uses a sourced /opt/ros/jazzy if there is one, else the ROS 2 wheels in .venv (docs/setup.md).
_slung_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export VIRTUAL_ENV="$_slung_root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
if [ "${ROS_DISTRO:-}" != "jazzy" ]; then
  # The venv is the ROS prefix: share/, lib/, include/ and the ament index live in it.
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}";; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}";; esac
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export PYTHONDONTWRITEBYTECODE=1
export MPLBACKEND=Agg
if [ -z "${SLUNG_SKIP_OVERLAY:-}" ] && [ -f "$_slung_root/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$_slung_root/install/setup.bash"
fi
unset _slung_root
