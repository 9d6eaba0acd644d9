#!/usr/bin/env python3
"""Writes the bad-input corpus in tests/data/bad/ and its manifest.

Run from anywhere: `python3 tests/data/make_bad.py`. Every file in bad/ is
made here (no hand-edited binaries). Inputs too big to commit (10 million
vertices, a million handles, a 16k x 16k picture) are made by the corpus
test itself.

The manifest `bad/cases.tsv` has one case per line:
    command <TAB> input <TAB> extra <TAB> exit code <TAB> text the message must contain
`command` is `deform` (input = mesh, extra = handles file), `animate`
(input = mesh, extra = key frames file, at 4 fps) or `mesh-image` (input =
picture). Exit code 0 means a documented repair or a defined
result; the text is then looked for in the warnings (or is empty). `*`
means either a clear error or a result is sensible (never a panic).
"""
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "bad")
os.makedirs(BAD, exist_ok=True)
cases = []


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(BAD, name), mode) as f:
        f.write(data)
    return name


def case(command, input_name, extra, code, text):
    cases.append((command, input_name, extra, str(code), text))


def grid_obj(n=4, extra_lines=""):
    lines = [f"v {c} {r} 0" for r in range(n) for c in range(n)]
    for r in range(n - 1):
        for c in range(n - 1):
            v = r * n + c + 1
            lines += [f"f {v} {v + 1} {v + n + 1}", f"f {v} {v + n + 1} {v + n}"]
    return "\n".join(lines) + "\n" + extra_lines


TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"

# A valid mesh and handles, for the cases that break only the other file.
write("grid.obj", grid_obj())
write("two.json", '{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 15, "position": [4, 4]}]}')
GRID, TWO = "grid.obj", "two.json"

# --- meshes ---------------------------------------------------------------
case("deform", write("empty.obj", ""), TWO, 1, "no triangles")
case("deform", write("whitespace.obj", "\n\n   \n# only a comment\n"), TWO, 1, "no triangles")
case("deform", write("garbage.obj", bytes((i * 7919 + 13) % 256 for i in range(4096))), TWO, 1, "not a text file")
png_header = b"\x89PNG\r\n\x1a\n" + b"\x00" * 64
case("deform", write("png_renamed.obj", png_header), TWO, 1, "not a text file")
case("deform", write("truncated.obj", grid_obj()[:-7]), TWO, 1, "corners")
case("deform", write("v_nan.obj", TRI.replace("v 1 0 0", "v nan 0 0") + "f 1 2 3\n"), TWO, 1, "line 2")
case("deform", write("v_inf.obj", TRI.replace("v 0 1 0", "v 0 inf 0") + "f 1 2 3\n"), TWO, 1, "line 3")
case("deform", write("v_missing_field.obj", "v 0 0 0\nv 1\nv 0 1 0\nf 1 2 3\n"), TWO, 1, "line 2")
case("deform", write("v_extra_fields.obj", "v 0 0 0 1 1 1 1 1 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), TWO, 1, "line 1")
case("deform", write("v_not_a_number.obj", "v 0 zero 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), TWO, 1, "not a number")
case("deform", write("face_index_zero.obj", TRI + "f 0 1 2\n"), TWO, 1, "start at 1")
case("deform", write("face_out_of_range.obj", TRI + "f 1 2 4\n"), TWO, 1, "only 3")
case("deform", write("face_huge_index.obj", TRI + "f 1 2 99999999999999999999999\n"), TWO, 1, "not an index")
case("deform", write("face_negative_beyond.obj", TRI + "f -1 -2 -4\n"), TWO, 1, "before the first")
case("deform", write("face_two_corners.obj", TRI + "f 1 2\n"), TWO, 1, "corners")
case("deform", write("quads.obj", "v 0 0\nv 1 0\nv 1 1\nv 0 1\nv 2 0\nv 2 1\nf 1 2 3 4\nf 2 5 6 3\n"),
     write("quads.json", '{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 5, "position": [2, 2]}]}'), 0, "")
case("deform", write("ngon.obj", "v 0 0\nv 2 0\nv 3 1\nv 2 2\nv 0 2\nv -1 1\nf 1 2 3 4 5 6\n"),
     write("ngon.json", '{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 2, "position": [3, 2]}]}'), 0, "")
case("deform", write("zero_area.obj", "v 0 0\nv 1 0\nv 2 0\nv 0 1\nf 1 4 2\nf 1 2 3\n"), TWO, 1, "zero area")
case("deform", write("repeated_corner.obj", TRI + "f 1 2 2\n"), TWO, 1, "same vertex twice")
case("deform", write("duplicate_triangles.obj", TRI + "f 1 2 3\nf 2 3 1\n"), TWO, 1, "repeats triangle")
case("deform", write("edge_of_three.obj", "v 0 0\nv 1 0\nv 0 1\nv 0 -1\nv 1 1\nf 1 2 3\nf 1 4 2\nf 1 2 5\n"), TWO, 1,
     "shared by 3")
bowtie = "v 0 0\nv 1 0\nv 1 1\nv -1 0\nv -1 -1\nf 1 2 3\nf 1 4 5\n"
case("deform", write("bowtie.obj", bowtie),
     write("bowtie.json", '{"handles": [{"vertex": 1, "position": [1, 0]}, {"vertex": 4, "position": [-1, -2]}]}'),
     0, "")
soup = []
for r in range(3):
    for c in range(3):
        for tri in [((c, r), (c + 1, r), (c + 1, r + 1)), ((c, r), (c + 1, r + 1), (c, r + 1))]:
            soup.append(tri)
soup_text = "".join(f"v {x} {y} 0\n" for tri in soup for (x, y) in tri)
soup_text += "".join(f"f {3 * k + 1} {3 * k + 2} {3 * k + 3}\n" for k in range(len(soup)))
case("deform", write("unwelded.obj", soup_text),
     write("unwelded.json", '{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 52, "position": [5, 4]}]}'),
     0, "welded")
case("deform", write("isolated_vertices.obj", grid_obj(extra_lines="v 50 50 0\nv -50 3 0\n")), TWO, 0, "used by no face")
two_parts = grid_obj() + "".join(f"v {c + 10} {r} 0\n" for r in range(2) for c in range(2)) + "f 17 18 20\nf 17 20 19\n"
case("deform", write("components.obj", two_parts), TWO, 0, "")
case("deform", write("not_planar.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n"), TWO, 1, "not flat")
case("deform", write("huge_coordinates.obj", TRI.replace("v 1 0 0", "v 1e300 0 0") + "f 1 2 3\n"), TWO, 1,
     "too large")
case("deform", write("lines_only.obj", TRI + "l 1 2 3\np 1\n"), TWO, 1, "no triangles")
case("deform", write("invalid_utf8.obj", b"v 0 0 0\nv 1 0 0\xff\xfe\nv 0 1 0\nf 1 2 3\n"), TWO, 1, "not a text file")

# --- handles --------------------------------------------------------------
case("deform", GRID, write("h_missing_vertex.json", '{"handles": [{"vertex": 16, "position": [0, 0]}]}'), 1,
     "vertex 16")
case("deform", GRID, write("h_bad_bary.json",
                           '{"handles": [{"triangle": 0, "bary": [0.5, 0.6, 0.2], "position": [0, 0]}]}'), 1,
     "barycentric")
case("deform", GRID, write("h_missing_triangle.json",
                           '{"handles": [{"triangle": 99, "bary": [1, 0, 0], "position": [0, 0]}]}'), 1, "triangle 99")
case("deform", GRID, write("h_nan.json", '{"handles": [{"vertex": 1, "position": [NaN, 0]}]}'), 1, "handles JSON")
case("deform", GRID, write("h_overflow.json", '{"handles": [{"vertex": 1, "position": [1e999, 0]}]}'), 1,
     "handles JSON")
case("deform", GRID, write("h_zero.json", '{"handles": []}'), 0, "")
case("deform", GRID, write("h_one.json", '{"handles": [{"vertex": 5, "position": [3, 3]}]}'), 0, "")
case("deform", GRID, write("h_same_vertex.json",
                           '{"handles": [{"vertex": 5, "position": [3, 3]}, {"vertex": 5, "position": [1, 1]},'
                           ' {"vertex": 5, "position": [2, 2]}]}'), 0, "")
case("deform", GRID, write("h_not_json.json", "handles: vertex 1"), 1, "handles JSON")
case("deform", GRID, write("h_wrong_shape.json", '{"handles": {"vertex": 1}}'), 1, "handles JSON")
case("deform", GRID, write("h_both.json", '{"handles": [{"vertex": 1, "triangle": 0, "bary": [1, 0, 0],'
                                           ' "position": [0, 0]}]}'), 1, "not both")

# --- pin kinds and modes ----------------------------------------------------
case("deform", GRID, write("h_unknown_kind.json", '{"handles": [{"vertex": 1, "kind": "starch", "position": [0, 0]}]}'),
     1, "handle 0: unknown kind")
case("deform", GRID, write("h_rotation_overflow.json",
                           '{"handles": [{"vertex": 1, "kind": "advanced", "position": [0, 0], "rotation": 1e999}]}'),
     1, "handles JSON")
case("deform", GRID, write("h_scale_zero.json",
                           '{"handles": [{"vertex": 1, "kind": "advanced", "position": [0, 0], "scale": 0}]}'),
     1, "handle 0: its scale 0")
case("deform", GRID, write("h_scale_negative.json", '{"handles": [{"vertex": 0, "position": [0, 0]},'
                                                    ' {"vertex": 5, "kind": "bend", "scale": -2}]}'),
     1, "handle 1: its scale -2")
case("deform", GRID, write("h_rotation_on_position.json",
                           '{"handles": [{"vertex": 1, "position": [0, 0], "rotation": 0.5}]}'), 1, "advanced")
case("deform", GRID, write("h_bend_position.json",
                           '{"handles": [{"vertex": 1, "kind": "bend", "position": [0, 0]}]}'), 1, "no `position`")
case("deform", GRID, write("h_unknown_mode.json", '{"mode": "stiff", "handles": []}'), 1, "unknown mode")
case("deform", GRID, write("h_pins.json", '{"mode": "rigid", "handles": [{"vertex": 0, "position": [0, 0]},'
                                          ' {"vertex": 15, "kind": "advanced", "position": [3, 4], "rotation": 0.7},'
                                          ' {"vertex": 5, "kind": "bend", "rotation": -0.5, "scale": 1.2}]}'), 0, "")
case("deform", GRID, write("h_bend_only.json", '{"handles": [{"vertex": 5, "kind": "bend", "rotation": 1}]}'), 0, "")
case("deform", GRID, write("h_rotation_nan.json",
                           '{"handles": [{"vertex": 1, "kind": "bend", "rotation": NaN}]}'), 1, "handles JSON")
# Starch and overlap lists: values and vertices.
PIN = '{"vertex": 0, "position": [0, 0]}, {"vertex": 15, "position": [4, 4]}'
case("deform", GRID, write("s_amount_high.json", '{"handles": [' + PIN + '],'
                           ' "starch": [{"vertex": 5, "amount": 1.5, "extent": 1}]}'), 1, "starch entry 0: amount 1.5")
case("deform", GRID, write("s_amount_negative.json", '{"handles": [' + PIN + '],'
                           ' "starch": [{"vertex": 5, "amount": 0.5, "extent": 1},'
                           ' {"vertex": 6, "amount": -0.2, "extent": 1}]}'), 1, "starch entry 1: amount -0.2")
case("deform", GRID, write("s_extent_negative.json", '{"handles": [' + PIN + '],'
                           ' "starch": [{"vertex": 5, "amount": 0.5, "extent": -1}]}'), 1, "starch entry 0: extent -1")
case("deform", GRID, write("s_missing_vertex.json", '{"handles": [' + PIN + '],'
                           ' "starch": [{"vertex": 16, "amount": 0.5, "extent": 1}]}'), 1,
     "starch entry 0: vertex 16 does not exist")
case("deform", GRID, write("s_ok.json", '{"handles": [' + PIN + '],'
                           ' "starch": [{"vertex": 5, "amount": 1, "extent": 1.5}]}'), 0, "")
case("deform", GRID, write("o_extent_negative.json", '{"handles": [' + PIN + '],'
                           ' "overlap": [{"vertex": 5, "depth": 1, "extent": -0.5}]}'), 1, "overlap entry 0: extent -0.5")
case("deform", GRID, write("o_depth_overflow.json", '{"handles": [' + PIN + '],'
                           ' "overlap": [{"vertex": 5, "depth": 1e999, "extent": 1}]}'), 1, "handles JSON")
case("deform", GRID, write("o_missing_vertex.json", '{"handles": [' + PIN + '],'
                           ' "overlap": [{"vertex": 99, "depth": 1, "extent": 1}]}'), 1,
     "overlap entry 0: vertex 99 does not exist")

# Key frames files (for `arap animate GRID --keyframes FILE`): turning pins and top-level lists.
def keys(first, second, top=""):
    return ('{' + top + '"keyframes": [{"time": 0, "handles": [' + first + ']},'
            ' {"time": 1, "handles": [' + second + ']}]}')


ADV = '{"vertex": 5, "kind": "advanced", "position": [1, 1]'
HOLD = '{"vertex": 15, "position": [3, 3]}, '
case("animate", GRID, write("k_turns.json", keys(HOLD + ADV + '}', HOLD + ADV + ', "rotation": 3.2, "scale": 1.5}',
                                                 '"mode": "rigid", "starch": [{"vertex": 6, "amount": 1, "extent": 1}], ')),
     0, "")
case("animate", GRID, write("k_bend.json", keys(HOLD + '{"vertex": 5, "kind": "bend"}',
                                                HOLD + '{"vertex": 5, "kind": "bend", "rotation": -1}')), 0, "")
case("animate", GRID, write("k_rotation_overflow.json", keys(ADV + '}', ADV + ', "rotation": 1e999}')), 1,
     "key frames JSON")
case("animate", GRID, write("k_rotation_nan.json", keys(ADV + '}', ADV + ', "rotation": NaN}')), 1, "key frames JSON")
case("animate", GRID, write("k_scale_zero.json", keys(ADV + '}', ADV + ', "scale": 0}')), 1,
     "key frame 1: handle 0: its scale 0")
case("animate", GRID, write("k_scale_negative.json", keys(ADV + ', "scale": -0.5}', ADV + '}')), 1,
     "key frame 0: handle 0: its scale -0.5")
case("animate", GRID, write("k_kind_changes.json", keys(ADV + '}', '{"vertex": 5, "kind": "bend"}')), 1,
     "key frame 1: handle 0 is a bend pin, but an advanced pin in key frame 0")
case("animate", GRID, write("k_bend_position.json", keys('{"vertex": 5, "kind": "bend", "position": [1, 1]}',
                                                         '{"vertex": 5, "kind": "bend"}')), 1, "no `position`")
case("animate", GRID, write("k_rotation_on_position.json",
                            keys('{"vertex": 5, "position": [1, 1], "rotation": 1}', '{"vertex": 5, "position": [1, 1]}')),
     1, "advanced")
case("animate", GRID, write("k_bend_follows.json",
                            keys(HOLD + '{"vertex": 5, "kind": "bend"}', HOLD + '{"vertex": 5, "kind": "bend"}')[:-1]
                            + ', "follow": [{"handle": 1, "leader": 0}]}'), 1, "follow entry 0: handle 1 is a bend pin")
case("animate", GRID, write("k_mode_unknown.json", keys(ADV + '}', ADV + '}', '"mode": "stiff", ')), 1,
     "unknown mode \"stiff\"")
case("animate", GRID, write("k_starch_amount.json",
                            keys(ADV + '}', ADV + '}', '"starch": [{"vertex": 5, "amount": 1.5, "extent": 1}], ')),
     1, "starch entry 0: amount 1.5")
case("animate", GRID, write("k_starch_vertex.json",
                            keys(ADV + '}', ADV + '}', '"starch": [{"vertex": 16, "amount": 1, "extent": 1}], ')),
     1, "starch entry 0: vertex 16 does not exist")
case("animate", GRID, write("k_overlap_extent.json",
                            keys(ADV + '}', ADV + '}', '"overlap": [{"vertex": 5, "depth": 1, "extent": -1}], ')),
     1, "overlap entry 0: extent -1")

# --- pictures (for `arap mesh-image`) -------------------------------------
def png(width, height, rows_rgba):
    raw = b"".join(b"\x00" + row for row in rows_rgba)
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")

disc = png(64, 64, [bytes(
    v for x in range(64) for v in ((200, 80, 40, 255) if (x - 32) ** 2 + (y - 32) ** 2 < 400 else (0, 0, 0, 0)))
    for y in range(64)])
write("disc.png", disc)
case("mesh-image", write("png_corrupt.png", disc[:40] + bytes(reversed(disc[40:200])) + disc[200:]), "", 1, "")
case("mesh-image", write("png_truncated.png", disc[: len(disc) // 2]), "", 1, "")
case("mesh-image", write("png_not_an_image.png", "this is text\n"), "", 1, "")
case("mesh-image", write("png_transparent.png", png(32, 32, [b"\x00" * 128] * 32)), "", 1, "opaque")
case("mesh-image", write("png_1x1.png", png(1, 1, [b"\xff\x00\x00\xff"])), "", "*", "")
lines = [bytes(v for x in range(64) for v in ((0, 0, 0, 255) if x == y or x == 20 else (0, 0, 0, 0)))
         for y in range(64)]
case("mesh-image", write("png_thin_lines.png", png(64, 64, lines)), "", "*", "")

with open(os.path.join(BAD, "cases.tsv"), "w") as f:
    f.write("# command\tinput\textra\texit\tmessage contains (made by make_bad.py)\n")
    for c in cases:
        f.write("\t".join(c) + "\n")
print(f"{len(cases)} cases in {BAD}")
