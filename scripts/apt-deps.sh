#!/usr/bin/env bash
# Install the Debian packages the viewer and its headless tests need, only those missing
# (naming an installed package would make apt upgrade it). Recipe: shared/docs/HEADLESS.md.
set -euo pipefail
PKGS="xvfb poppler-utils libgl1 libegl1 libgl1-mesa-dri libglib2.0-0 libdbus-1-3 libfontconfig1 libxkbcommon0
      libxcursor1 libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1
      libxcb-render-util0 libxcb-shape0 libxcb-xkb1"
command -v dpkg-query >/dev/null 2>&1 || exit 0          # not Debian: nothing to do here
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
  echo "apt: missing$missing (run 'make install' as root, or install them yourself)" >&2
  exit 0
fi
echo "apt: installing$missing"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing >/dev/null
