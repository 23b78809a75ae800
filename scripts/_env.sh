# Sourced by the scripts: repo root, the venv, and a fresh set-up when .venv is missing or stale.
WIRES_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WIRES_VENV="$WIRES_ROOT/.venv"

wires_setup_fingerprint() {
    cat "$WIRES_ROOT/requirements.txt" "$WIRES_ROOT"/ros_ws/src/*/setup.py "$WIRES_ROOT/scripts/setup" \
        | sha256sum | cut -d' ' -f1
}

wires_ensure_venv() {
    local stamp="$WIRES_VENV/.wires-setup-stamp"
    if [ ! -x "$WIRES_VENV/bin/python" ] || [ ! -f "$stamp" ] \
        || [ "$(cat "$stamp")" != "$(wires_setup_fingerprint)" ]; then
        echo "[wires] .venv missing or stale: running ./scripts/setup" >&2
        "$WIRES_ROOT/scripts/setup" >&2 || { echo "[wires] set-up failed" >&2; exit 1; }
    fi
    # shellcheck disable=SC1091
    . "$WIRES_VENV/bin/activate"
    export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
    export PYTHONUNBUFFERED=1
}
