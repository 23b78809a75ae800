# Sourced by scripts/run_<node>: start one node with `ros2 run` when a ROS install is sourced,
# else with the package's console script from .venv (the same executable, ament layout).
# Usage inside a runner: wires_run_node <package> <executable> "$@"   (pass --ros-args through)
. "$(dirname "${BASH_SOURCE[0]}")/_env.sh"

wires_run_node() {
    local package="$1" executable="$2"; shift 2
    if command -v ros2 >/dev/null 2>&1 && ros2 pkg prefix "$package" >/dev/null 2>&1; then
        exec ros2 run "$package" "$executable" "$@"
    fi
    wires_ensure_venv
    exec "$WIRES_VENV/lib/$package/$executable" "$@"
}
