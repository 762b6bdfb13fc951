# Sourced by the CLI tests: berm_file writes a one-particle berm file.
# berm_file NAME MATERIAL_ID [HEADER_KEY=VALUE]: writes inputs/NAME, a valid
# berm file (format 1, checksum right; docs/berm_file_format.md) with one
# particle of that material id; a header key given replaces its default. With
# a material.<id>=<name> key the file is format 2 (material names).
berm_file() {
  python3 - "$@" <<'PY'
import struct, sys
name, mat = sys.argv[1], int(sys.argv[2])
header = {"geometry": "Tri", "height_m": "2", "top_width_m": "0", "batter_deg": "40", "length_m": "10",
          "psd_name": "waste rock", "psd_scale": "2", "seed": "1", "density": "2700"}
for kv in sys.argv[3:]:
    k, v = kv.split("=", 1)
    header[k] = v
text = "".join(k + "=" + v + "\n" for k, v in header.items()).encode()
version = 2 if any(k.startswith("material.") for k in header) else 1
b = b"BERMSIM\0" + struct.pack("<II", version, len(text)) + text + struct.pack("<Q", 1)
b += struct.pack("<3d", 0.0, 5.0, 0.2) + struct.pack("<6d", *[0.0] * 6)
b += struct.pack("<3d", 0.2, 1.0 / 90.5, 1.0 / 1.45) + struct.pack("<H", mat)
h = 0xcbf29ce484222325
for c in b:
    h = ((h ^ c) * 0x100000001b3) & 0xffffffffffffffff
open("inputs/" + name, "wb").write(b + struct.pack("<Q", h))
PY
}

# one_berm_workspace PREFIX: makes a temporary folder /tmp/PREFIX_XXXXXX
# (removed when the test exits), enters it and writes inputs/one.berm, a
# one-particle rock berm (format 2), for tests of short runs.
one_berm_workspace() {
  WORK=$(mktemp -d "/tmp/$1_XXXXXX")
  trap 'rm -rf "$WORK"' EXIT
  cd "$WORK" || exit 1
  mkdir inputs
  berm_file one.berm 1 "material.1=rock"
}
