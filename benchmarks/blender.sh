# Sourced by the benchmark scripts that time Blender (ffd.sh, cage.sh).
# ensure_blender WHAT: when $BLENDER (default `blender`) is not `none` and not on PATH,
# installs Debian's blender package if the script runs as root with apt-get, and otherwise
# says how to add WHAT to the table.
ensure_blender() {
  local bin="${BLENDER:-blender}"
  if [ "$bin" != none ] && ! command -v "$bin" >/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
      echo "(installing Debian's blender package: large, a few minutes)"
      apt-get update -qq
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends blender >/dev/null
    else
      echo "(blender not found: 'sudo apt-get install blender' to add $1 to the table)"
    fi
  fi
}
