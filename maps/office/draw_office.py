#!/usr/bin/env python3
"""Draw vigil's "office" map, its patrol graph and its scenario file.

The paper's Office map is not public, so vigil ships its own.  This script is the
single source of truth for it: run it from anywhere (e.g. `python3
maps/office/draw_office.py` from the repository root) and it deterministically
(re)writes

    maps/office/office.pgm    occupancy image, P5, 400 x 300 px, 0.1 m/px
    maps/office/office.yaml   ROS map_server description of the image
    maps/office/office.graph  patrol graph, patrolling_sim format
    maps/office.json          scenario: map files + the three emitter sources

Layout (40 m x 30 m; the top of the image is north, i.e. +y in the map frame;
gaps in horizontal walls and "[" / "]" in vertical walls are doors):

    +-------+-------+-------+-------+------------------------------+
    |office |office |office |office |  meeting room  [table]   [C]|
    |  N1   |  N2   |  N3   |  N4   |                              |
    +--  ---+--  ---+---  --+---  --+----  -------------  ---------+
    |                    main corridor, 2.0 m                      |
    +------+   +-------  ---+----      -------------      ---------+
    |office|   | kitchen    |                                      |
    |  W1  ]   |            |   open-plan area: rows of desks and  |
    +------+ w +------------+   pillars, its middle band kept      |
    |office| e |  archive   |   clear                  [O]         |
    |  W2  ] s | +server--+ |                                      |
    +------+ t | | [X]    | |                                      |
    |office|   | +---  ---+ |                          +-----------+
    |  W3  ]   [  shelves   |                          |  corner   |
    |      |   +------------+                          [  office   |
    |      |     south corridor, 1.8 m                 |           |
    +------+-------------------------------------------+-----------+

    [O], [C], [X]: the "open", "corner" and "obstructed" emitter sources.

Why this layout: it gives the three propagation situations the paper asks for
(open space, a corner of the map, heavily obstructed), the room/corridor mix of a
real office floor (so patrol routes have dead ends, loops and doors), and a
server room nested inside the archive in the middle of the building, so that a
straight line from almost anywhere to it crosses several walls.

Conventions: rectangles are given in pixels as (col0, row0, col1, row1),
inclusive, with rows counted from the TOP of the image (as the image is stored).
The patrol graph file counts y from the BOTTOM row (ROS convention):
y_graph = H - 1 - row.  Walls are 2 px (0.2 m) thick, doors >= 10 px (1 m)
wide, corridors >= 16 px (1.6 m) wide, passages between clutter >= 10 px.
"""

import heapq
import json
import math
import os

# --------------------------------------------------------------------------
# Image geometry and pixel values
# --------------------------------------------------------------------------
W, H = 400, 300          # image size in pixels (40 m x 30 m)
RES = 0.1                # metres per pixel
ORIGIN = (0.0, 0.0, 0.0)  # world pose of the bottom-left corner of the image

FREE = 254               # free space
OCC = 0                  # walls and clutter
UNKNOWN = 205            # outside the building (vigil treats it as occupied)

WALL = 2                 # wall thickness in px
MIN_DOOR = 10            # minimum door width in px
MIN_CORRIDOR = 16        # minimum corridor width in px
NODE_CLEARANCE = 4       # no non-free pixel within this many px of a node
SOURCE_CLEARANCE = 3     # no non-free pixel within this many px of a source

HERE = os.path.dirname(os.path.abspath(__file__))
MAPS = os.path.dirname(HERE)

grid = [[UNKNOWN] * W for _ in range(H)]   # grid[row][col], row 0 = top


def fill(rect, value):
    c0, r0, c1, r1 = rect
    assert 0 <= c0 <= c1 < W and 0 <= r0 <= r1 < H, rect
    for r in range(r0, r1 + 1):
        row = grid[r]
        for c in range(c0, c1 + 1):
            row[c] = value


def wall(rect):
    """An occupied rectangle (wall segment or piece of furniture)."""
    fill(rect, OCC)


def door(rect):
    """Carve a door gap through a wall; its width is the longer side."""
    c0, r0, c1, r1 = rect
    width = max(c1 - c0, r1 - r0) + 1
    assert width >= MIN_DOOR, ("door too narrow", rect)
    fill(rect, FREE)


# --------------------------------------------------------------------------
# Building shell: a 4 px band of "unknown" around a 2 px outer wall
# --------------------------------------------------------------------------
fill((4, 4, 395, 295), OCC)       # outer wall ...
fill((6, 6, 393, 293), FREE)      # ... and everything inside it free for now

# --------------------------------------------------------------------------
# North strip (rows 6..69): four offices and a meeting room
# --------------------------------------------------------------------------
wall((6, 70, 393, 71))            # wall between the north rooms and the corridor
for c in (70, 134, 198, 262):     # partitions between the north rooms
    wall((c, 6, c + 1, 69))
door((32, 70, 43, 71))            # office N1 (cols 6..69)
door((86, 70, 97, 71))            # office N2 (cols 72..133)
door((160, 70, 171, 71))          # office N3 (cols 136..197)
door((224, 70, 235, 71))          # office N4 (cols 200..261)
door((290, 70, 303, 71))          # meeting room (cols 264..393), west door
door((350, 70, 363, 71))          # meeting room, east door
wall((310, 28, 349, 45))          # meeting table, 4.0 m x 1.8 m

# --------------------------------------------------------------------------
# Main corridor: rows 72..91 (20 px = 2.0 m), full width
# --------------------------------------------------------------------------
MAIN_CORRIDOR = (6, 72, 393, 91)
# Its south wall (rows 92..93): closed over the west offices and the core,
# open at the west corridor, at the kitchen door and at two wide openings into
# the open-plan area.
wall((6, 92, 83, 93))             # over office W1
wall((102, 92, 219, 93))          # over the core block and the open plan's NW
door((160, 92, 171, 93))          # kitchen door
wall((260, 92, 329, 93))          # open plan: opening A is cols 220..259
wall((370, 92, 393, 93))          # open plan: opening B is cols 330..369

# --------------------------------------------------------------------------
# West offices (cols 6..81) and the west corridor (cols 84..101, 18 px)
# --------------------------------------------------------------------------
WEST_CORRIDOR = (84, 94, 101, 293)
wall((82, 92, 83, 293))           # wall between west offices and west corridor
wall((6, 154, 81, 155))           # W1 (rows 94..153) | W2
wall((6, 214, 81, 215))           # W2 (rows 156..213) | W3 (rows 216..293)
door((82, 110, 83, 121))          # office W1
door((82, 175, 83, 186))          # office W2
door((82, 240, 83, 251))          # office W3

# --------------------------------------------------------------------------
# Core block (cols 104..197, rows 94..273): kitchen, archive, server room
# --------------------------------------------------------------------------
wall((102, 92, 103, 275))         # west wall of the core (west corridor side)
wall((198, 92, 199, 275))         # east wall of the core (open-plan side)
wall((102, 274, 199, 275))        # south wall of the core (south corridor side)
wall((104, 154, 197, 155))        # kitchen (rows 94..153) | archive (156..273)
door((102, 240, 103, 251))        # archive door onto the west corridor
# The server room sits inside the archive, so it has no wall in common with
# any corridor: walls at cols 126..127 / 176..177, rows 172..173 / 230..231;
# inside cols 128..175, rows 174..229.  Its door opens into the archive.
wall((126, 172, 177, 173))
wall((126, 230, 177, 231))
wall((126, 172, 127, 231))
wall((176, 172, 177, 231))
door((146, 230, 159, 231))        # server room door (south side)
wall((166, 180, 175, 221))        # server racks along the east wall ...
wall((128, 192, 155, 197))        # ... and a row across the north end
# Archive shelving against the archive's walls; it leaves passages of 12..16 px
# around the server room and makes the server room even harder to "hear".
wall((104, 156, 109, 235))        # west shelves (clear of the archive door)
wall((104, 156, 197, 159))        # north shelves
wall((190, 156, 197, 273))        # east shelves
wall((104, 264, 197, 273))        # south shelves

# --------------------------------------------------------------------------
# South corridor: rows 276..293 (18 px), from the west corridor to the open plan
# --------------------------------------------------------------------------
SOUTH_CORRIDOR = (84, 276, 199, 293)

# --------------------------------------------------------------------------
# Open-plan area: cols 200..393, rows 94..293 (19.4 m x 20 m), minus the
# corner office in its south-east corner
# --------------------------------------------------------------------------
OPEN_PLAN = (200, 94, 393, 293)
wall((328, 224, 329, 293))        # corner office (cols 330..393, rows 226..293)
wall((328, 224, 393, 225))
door((328, 250, 329, 263))        # corner office door
# Desk blocks (each 3.6 m x 0.8 m: a row of desks) in two banks,
# west (cols 216..251) and east (cols 336..371), with aisles >= 16 px between
# them and the walls.  The band between the banks (cols 252..335) is kept clear
# except for pillars and one block at the south end: in vigil's multi-wall model
# every occupied cell on a line of sight costs 4 dB, so solid furniture in the
# middle would make the "open" source anything but open.
DESKS = [(216, r) for r in (112, 150, 188, 226)] + \
        [(336, r) for r in (112, 150, 188)] + [(276, 226)]
for c, r in DESKS:
    wall((c, r, c + 35, r + 7))
# Structural pillars (0.4 m square) on a 6 m grid, in line with the desk rows
# and >= 10 px from any other obstacle.
for c in (262, 322):
    for r in (155, 193):
        wall((c, r, c + 3, r + 3))
wall((216, 262, 251, 275))        # sofa / printer corner near the south wall

# --------------------------------------------------------------------------
# Patrol graph.  Node positions as (col, row-from-top) pixels.
# --------------------------------------------------------------------------
NODES = [
    # north rooms
    ("office_n1", 37, 36), ("office_n2", 102, 36), ("office_n3", 166, 36),
    ("office_n4", 230, 36), ("meeting_w", 298, 36), ("meeting_e", 362, 36),
    # main corridor, one node in front of each door / opening
    ("corr_1", 37, 81), ("corr_2", 92, 81), ("corr_3", 166, 81),
    ("corr_4", 232, 81), ("corr_5", 296, 81), ("corr_6", 352, 81),
    # west corridor and the west offices
    ("wcorr_1", 92, 115), ("wcorr_2", 92, 180), ("wcorr_3", 92, 245),
    ("wcorr_s", 92, 284),
    ("office_w1", 44, 124), ("office_w2", 44, 184), ("office_w3", 44, 254),
    # core block
    ("kitchen", 150, 124),
    ("archive_door", 114, 246), ("archive_w", 117, 200), ("archive_n", 152, 166),
    ("archive_e", 183, 200), ("archive_s", 152, 252), ("server", 148, 212),
    # south corridor
    ("scorr", 150, 284),
    # open plan: on the crossings of the aisles between the desk blocks
    ("open_a", 207, 102), ("open_b", 264, 102), ("open_c", 324, 102),
    ("open_d", 382, 102), ("open_e", 207, 175), ("open_f", 264, 175),
    ("open_g", 324, 175), ("open_h", 382, 175), ("open_i", 324, 213),
    ("open_j", 207, 250), ("open_k", 264, 250), ("open_l", 320, 256),
    # corner office
    ("corner_office", 361, 259),
]

EDGES = [
    # rooms off the main corridor
    ("office_n1", "corr_1"), ("office_n2", "corr_2"), ("office_n3", "corr_3"),
    ("office_n4", "corr_4"), ("meeting_w", "corr_5"), ("meeting_e", "corr_6"),
    ("meeting_w", "meeting_e"), ("corr_3", "kitchen"),
    # main corridor
    ("corr_1", "corr_2"), ("corr_2", "corr_3"), ("corr_3", "corr_4"),
    ("corr_4", "corr_5"), ("corr_5", "corr_6"),
    # west corridor
    ("corr_2", "wcorr_1"), ("wcorr_1", "wcorr_2"), ("wcorr_2", "wcorr_3"),
    ("wcorr_3", "wcorr_s"),
    ("wcorr_1", "office_w1"), ("wcorr_2", "office_w2"), ("wcorr_3", "office_w3"),
    # archive loop around the server room
    ("wcorr_3", "archive_door"), ("archive_door", "archive_w"),
    ("archive_door", "archive_s"), ("archive_w", "archive_n"),
    ("archive_n", "archive_e"), ("archive_e", "archive_s"),
    ("archive_s", "server"),
    # south corridor
    ("wcorr_s", "scorr"), ("scorr", "open_j"),
    # main corridor into the open plan (openings A and B)
    ("corr_4", "open_a"), ("corr_6", "open_c"),
    # open plan, along the aisles
    ("open_a", "open_b"), ("open_b", "open_c"), ("open_c", "open_d"),
    ("open_e", "open_f"), ("open_f", "open_g"), ("open_g", "open_h"),
    ("open_j", "open_k"), ("open_k", "open_l"),
    ("open_a", "open_e"), ("open_e", "open_j"),
    ("open_b", "open_f"), ("open_f", "open_k"),
    ("open_c", "open_g"), ("open_g", "open_i"), ("open_i", "open_l"),
    ("open_d", "open_h"),
    ("open_l", "corner_office"),
]

# Emitter sources (col, row-from-top).  See the notes for why each one fits.
SOURCES = [
    ("open", 296, 157,
     "open-plan area, line of sight to much of the floor"),
    ("corner", 385, 14,
     "north-east corner of the building, in the corner of the meeting room"),
    ("obstructed", 136, 183,
     "interior room behind several walls: server room nested inside the archive"),
]

# --------------------------------------------------------------------------
# Checks and derived data
# --------------------------------------------------------------------------
NEIGHBOURS8 = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
               (-1, -1, math.sqrt(2)), (1, -1, math.sqrt(2)),
               (-1, 1, math.sqrt(2)), (1, 1, math.sqrt(2))]


def is_free(c, r):
    return 0 <= c < W and 0 <= r < H and grid[r][c] == FREE


def moves(c, r):
    """8-connected moves through free cells; a diagonal move needs both
    orthogonal neighbours free, so a path never cuts an occupied corner."""
    for dc, dr, cost in NEIGHBOURS8:
        nc, nr = c + dc, r + dr
        if not is_free(nc, nr):
            continue
        if dc and dr and not (is_free(c + dc, r) and is_free(c, r + dr)):
            continue
        yield nc, nr, cost


def clearance_ok(c, r, margin):
    """True when every pixel within `margin` px (Chebyshev) of (c, r) is free."""
    return all(is_free(c + dc, r + dr)
               for dr in range(-margin, margin + 1)
               for dc in range(-margin, margin + 1))


def check_width(rect, minimum, what):
    c0, r0, c1, r1 = rect
    assert min(c1 - c0, r1 - r0) + 1 >= minimum, (what, rect)
    assert all(is_free(c, r) for r in range(r0, r1 + 1)
               for c in range(c0, c1 + 1)), (what + " not free", rect)


def free_components():
    """Flood fill (with the same moves a robot can make) of all free pixels."""
    seen = [[False] * W for _ in range(H)]
    sizes = []
    for r0 in range(H):
        for c0 in range(W):
            if seen[r0][c0] or grid[r0][c0] != FREE:
                continue
            seen[r0][c0] = True
            stack, size = [(c0, r0)], 0
            while stack:
                c, r = stack.pop()
                size += 1
                for nc, nr, _ in moves(c, r):
                    if not seen[nr][nc]:
                        seen[nr][nc] = True
                        stack.append((nc, nr))
            sizes.append(size)
    return sizes


def path_costs(start, targets):
    """Dijkstra from `start` until every pixel in `targets` is settled."""
    dist = {start: 0.0}
    left = set(targets)
    heap = [(0.0, start)]
    done = set()
    while heap and left:
        d, p = heapq.heappop(heap)
        if p in done:
            continue
        done.add(p)
        left.discard(p)
        for nc, nr, cost in moves(*p):
            q = (nc, nr)
            nd = d + cost
            if q not in done and nd < dist.get(q, math.inf):
                dist[q] = nd
                heapq.heappush(heap, (nd, q))
    assert not left, ("unreachable", start, left)
    return {t: dist[t] for t in targets}


def direction(dx, dy):
    """Compass word for a vector with +y pointing north (up)."""
    words = ["E", "NE", "N", "NW", "W", "SW", "S", "SE"]
    return words[int(round(math.atan2(dy, dx) / (math.pi / 4))) % 8]


def to_graph_y(row):
    return H - 1 - row


def to_world(c, row):
    x = ORIGIN[0] + (c + 0.5) * RES
    y = ORIGIN[1] + (to_graph_y(row) + 0.5) * RES
    return round(x, 2), round(y, 2)


def world_to_pixel(x, y):
    c = int(math.floor((x - ORIGIN[0]) / RES))
    row = H - 1 - int(math.floor((y - ORIGIN[1]) / RES))
    return c, row


def main():
    # --- geometry -----------------------------------------------------------
    for rect in (MAIN_CORRIDOR, WEST_CORRIDOR, SOUTH_CORRIDOR):
        check_width(rect, MIN_CORRIDOR, "corridor")
    c0, r0, c1, r1 = OPEN_PLAN
    assert (c1 - c0 + 1) * RES >= 12 and (r1 - r0 + 1) * RES >= 8
    sizes = free_components()
    assert len(sizes) == 1, ("free space is not one connected region", sizes)

    # --- nodes --------------------------------------------------------------
    n_nodes = len(NODES)
    assert 30 <= n_nodes <= 50, n_nodes
    index = {}
    for i, (name, c, r) in enumerate(NODES):
        assert name not in index, ("duplicate node", name)
        index[name] = i
        assert clearance_ok(c, r, NODE_CLEARANCE), ("node too close to a wall", name)

    # --- edges --------------------------------------------------------------
    adj = {i: {} for i in range(n_nodes)}
    by_start = {}
    for a, b in EDGES:
        ia, ib = index[a], index[b]
        assert ia != ib and ib not in adj[ia], ("bad or duplicate edge", a, b)
        adj[ia][ib] = adj[ib][ia] = None
        by_start.setdefault(ia, []).append(ib)
    for ia, ibs in by_start.items():
        _, ca, ra = NODES[ia]
        costs = path_costs((ca, ra), [(NODES[ib][1], NODES[ib][2]) for ib in ibs])
        for ib in ibs:
            _, cb, rb = NODES[ib]
            cost = int(round(costs[(cb, rb)]))
            straight = math.hypot(cb - ca, rb - ra)
            # "nearby": short, and not a long detour compared to the straight line
            assert cost <= 100 and cost <= 1.6 * straight + 10, \
                ("edge is not between nearby nodes", NODES[ia][0], NODES[ib][0], cost)
            adj[ia][ib] = adj[ib][ia] = cost   # one value for both directions
    assert all(adj[i] for i in range(n_nodes)), "node without neighbours"
    reached, stack = {0}, [0]
    while stack:
        for j in adj[stack.pop()]:
            if j not in reached:
                reached.add(j)
                stack.append(j)
    assert len(reached) == n_nodes, "patrol graph is not connected"

    # --- sources ------------------------------------------------------------
    sources = []
    for name, c, r, note in SOURCES:
        x, y = to_world(c, r)
        pc, pr = world_to_pixel(x, y)       # the rounded point's cell
        assert (pc, pr) == (c, r), (name, x, y, pc, pr)
        assert clearance_ok(pc, pr, SOURCE_CLEARANCE), ("source near a wall", name)
        sources.append({"name": name, "x": x, "y": y, "note": note})
        print("source %-10s x = %6.2f m  y = %6.2f m  (pixel col %d, row %d from top)"
              % (name, x, y, c, r))

    # --- write the files ----------------------------------------------------
    with open(os.path.join(HERE, "office.pgm"), "wb") as f:
        f.write(b"P5\n# vigil office map, drawn by maps/office/draw_office.py\n")
        f.write(b"%d %d\n255\n" % (W, H))
        f.write(bytes(v for row in grid for v in row))

    with open(os.path.join(HERE, "office.yaml"), "w") as f:
        f.write("image: office.pgm\n"
                "resolution: %s\n"
                "origin: [%.1f, %.1f, %.1f]\n"
                "negate: 0\n"
                "occupied_thresh: 0.65\n"
                "free_thresh: 0.196\n" % ((RES,) + ORIGIN))

    lines = [str(n_nodes), str(W), str(H), str(RES), "0", "0", ""]
    for i, (name, c, r) in enumerate(NODES):
        lines += [str(i), str(c), str(to_graph_y(r)), str(len(adj[i]))]
        for j in sorted(adj[i]):
            _, cj, rj = NODES[j]
            lines += [str(j), direction(cj - c, to_graph_y(rj) - to_graph_y(r)),
                      str(adj[i][j])]
        lines.append("")
    with open(os.path.join(HERE, "office.graph"), "w") as f:
        f.write("\n".join(lines) + "\n")

    scenario = {
        "name": "office",
        "description": "A 40 m x 30 m office floor drawn for vigil: offices, a "
                       "meeting room, a kitchen, an archive with a nested server "
                       "room, corridors and a cluttered open-plan area.",
        "occupancy": "office.yaml",
        "graph": "office.graph",
        "sources": sources,
    }
    with open(os.path.join(MAPS, "office.json"), "w") as f:
        json.dump(scenario, f, indent=2)
        f.write("\n")

    print("office: %d x %d px, %d nodes, %d edges, free area %.1f m^2"
          % (W, H, n_nodes, len(EDGES), sizes[0] * RES * RES))


if __name__ == "__main__":
    main()
