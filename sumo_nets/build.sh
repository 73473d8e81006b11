#!/usr/bin/env bash
# Regenerates the committed .net.xml files from their plain-XML sources with SUMO's netconvert.
# Run after editing a .nod.xml / .edg.xml / .con.xml; commit the result.
#   sumo_nets/build.sh [OUT_DIR]   (default: beside the sources; netconvert from SUMO_HOME/bin,
#                                   else the project's .venv, else PATH)
set -euo pipefail
cd "$(dirname "$0")"
out=${1:-.}

root=$(cd .. && pwd)
sumo_home=${SUMO_HOME:-$root/.venv/lib/python3.11/site-packages/sumo}
export SUMO_HOME=$sumo_home
netconvert=$sumo_home/bin/netconvert
[ -x "$netconvert" ] || netconvert=$(command -v netconvert) || {
    echo "build.sh: netconvert not found; run scripts/setup.sh or set SUMO_HOME" >&2
    exit 1
}

# Shared by both nets: keep the sources' coordinates (junction centre at the origin), no
# U-turn links, internal links kept (junction collisions stay detectable), rounded corners,
# turns through a junction drawn with 16 intermediate points (smooth headings; the
# roundabout's junction lanes have their own shapes in roundabout.con.xml).
common=(--offset.disable-normalization true --no-turnarounds true --no-internal-links false
        --junctions.corner-detail 5 --junctions.internal-link-detail 16)

for net in intersection roundabout; do
    args=(--node-files "$net.nod.xml" --edge-files "$net.edg.xml")
    [ -f "$net.con.xml" ] && args+=(--connection-files "$net.con.xml")
    "$netconvert" "${args[@]}" "${common[@]}" --output-file "$out/$net.net.xml"
    # netconvert writes its version and the absolute source paths into a header comment;
    # drop the comment so the committed file does not depend on where it was built.
    python3 - "$out/$net.net.xml" <<'PY'
import re, sys
path = sys.argv[1]
text = open(path, encoding="utf-8").read()
text = re.sub(r"<!-- generated on.*?-->\n\n?", "", text, count=1, flags=re.S)
open(path, "w", encoding="utf-8").write(text)
PY
    echo "built $out/$net.net.xml"
done
