#!/bin/bash
# make setup: install YADE 2023.02a and the Python packages as Debian packages (idempotent).
set -euo pipefail
PKGS="yade python3-numpy python3-scipy python3-matplotlib python3-pandas python3-pytest python3-distributed python3-markdown python3-meshio chromium"
die() { echo "setup: $*" >&2; exit 1; }
command -v apt-get >/dev/null || die "apt-get not found: this package needs Debian 12 (bookworm)"
missing=""
for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  [ "$(id -u)" = 0 ] || die "need root to install:$missing (run as root or: sudo make setup)"
  echo "setup: installing$missing"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q $missing >/dev/null
fi
v=$(/usr/bin/python3 -c "import sys; sys.path.insert(0, '.'); from yade_scripts.model import yadeenv; print(yadeenv.version())" 2>/dev/null | tail -1) \
  || die "YADE does not import from /usr/bin/python3 (see yade_scripts/model/yadeenv.py)"
[ "$v" = "2023.02a" ] || die "YADE 2023.02a required, found '$v'"
echo "setup: ok, YADE $v on $(/usr/bin/python3 --version)"
