#!/usr/bin/env python3
"""Check the emitter sources of a vigil scenario file (stdlib only).

    python3 maps/tools/check_sources.py maps/office.json
    python3 maps/tools/check_sources.py maps/cumberland.json \
        --map-dir ../shared/maps/patrolling_sim/cumberland

For every source it checks that the point lies on a free cell, that no non-free
cell is within --clearance px of it, and that it is reachable (8-connected
moves, no corner cutting) from the patrol graph's nodes.  It also prints how
obstructed the source is: over a sample of the free cells reachable from the
patrol nodes, the share with a clear straight line to the source and the median
number of occupied cells on that line (the multi-wall model of SPEC.md section 1
counts each such cell as one 4 dB wall).  Exit status 1 when a check fails.

Cells are classified as in ROS map_server: p = (255 - v) / 255 (or v / 255 with
negate: 1); free when p < free_thresh, occupied when p > occupied_thresh, else
unknown, which vigil treats as occupied.
"""

import argparse
import json
import math
import os
import sys


def read_yaml(path):
    """The flat key: value subset of YAML that map_server files use."""
    out = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if ":" not in line:
                continue
            key, value = line.split(":", 1)
            value = value.strip()
            if value.startswith("["):
                value = [float(v) for v in value.strip("[]").split(",")]
            out[key.strip()] = value
    return out


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    tokens, i = [], 0
    while len(tokens) < 4:
        while data[i:i + 1].isspace():
            i += 1
        if data[i:i + 1] == b"#":
            while data[i:i + 1] not in (b"\n", b""):
                i += 1
            continue
        j = i
        while not data[j:j + 1].isspace():
            j += 1
        tokens.append(data[i:j])
        i = j
    magic, w, h, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    if magic == b"P5":
        pixels = list(data[i + 1:i + 1 + w * h])
    elif magic == b"P2":
        pixels = [int(t) for t in data[i:].split()[:w * h]]
    else:
        raise ValueError("not a P5/P2 PGM: %s" % path)
    if maxval != 255:
        pixels = [round(v * 255 / maxval) for v in pixels]
    return w, h, pixels


def read_graph(path):
    """Node positions (x, y px, y from the bottom row) and undirected edges."""
    tokens = open(path).read().split()
    n, i, nodes, edges = int(tokens[0]), 6, [], set()
    for _ in range(n):
        v, x, y, k = (int(t) for t in tokens[i:i + 4])
        nodes.append((x, y))
        for j in range(k):
            u = int(tokens[i + 4 + 3 * j])
            edges.add((min(u, v), max(u, v)))
        i += 4 + 3 * k
    return nodes, sorted(edges)


def segment_distance(p, a, b):
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    t = 0.0 if dx == dy == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy)
                                              / float(dx * dx + dy * dy)))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


class Map:
    def __init__(self, yaml_path):
        meta = read_yaml(yaml_path)
        image = os.path.join(os.path.dirname(yaml_path), meta["image"])
        self.w, self.h, pixels = read_pgm(image)
        self.res = float(meta["resolution"])
        self.origin = meta.get("origin", [0.0, 0.0, 0.0])
        negate = int(float(meta.get("negate", 0)))
        free_t = float(meta["free_thresh"])
        # free[row][col] with row 0 = the image's BOTTOM row (map frame)
        self.free = [[False] * self.w for _ in range(self.h)]
        for r in range(self.h):
            for c in range(self.w):
                v = pixels[(self.h - 1 - r) * self.w + c]
                p = v / 255.0 if negate else (255 - v) / 255.0
                self.free[r][c] = p < free_t

    def ok(self, c, r):
        return 0 <= c < self.w and 0 <= r < self.h and self.free[r][c]

    def cell(self, x, y):
        return (int(math.floor((x - self.origin[0]) / self.res)),
                int(math.floor((y - self.origin[1]) / self.res)))

    def clearance(self, c, r, limit=50):
        """Chebyshev distance to the nearest non-free cell (capped)."""
        for d in range(limit + 1):
            for dr in range(-d, d + 1):
                for dc in (range(-d, d + 1) if abs(dr) == d else (-d, d)):
                    if not self.ok(c + dc, r + dr):
                        return d
        return limit + 1

    def reachable(self, seeds):
        seen = set(s for s in seeds if self.ok(*s))
        stack = list(seen)
        while stack:
            c, r = stack.pop()
            for dc in (-1, 0, 1):
                for dr in (-1, 0, 1):
                    q = (c + dc, r + dr)
                    if q in seen or not self.ok(*q):
                        continue
                    if dc and dr and not (self.ok(c + dc, r) and self.ok(c, r + dr)):
                        continue
                    seen.add(q)
                    stack.append(q)
        return seen

    def cells_crossed(self, a, b):
        """(occupied cells, walls) on the Bresenham line from a to b, ends
        excluded; a wall is a run of consecutive occupied cells."""
        (c0, r0), (c1, r1) = a, b
        dc, dr = abs(c1 - c0), -abs(r1 - r0)
        sc, sr = (1 if c1 > c0 else -1), (1 if r1 > r0 else -1)
        err, n, runs, inside = dc + dr, 0, 0, False
        c, r = c0, r0
        while (c, r) != (c1, r1):
            e2 = 2 * err
            if e2 >= dr:
                err += dr
                c += sc
            if e2 <= dc:
                err += dc
                r += sr
            blocked = (c, r) != (c1, r1) and not self.ok(c, r)
            n += blocked
            runs += blocked and not inside
            inside = blocked
        return n, runs


def rssi(d_m, cells):
    """SPEC.md section 1: 20 dBm, 2.4 GHz, free-space loss + 4 dB per cell."""
    loss = (20 * math.log10(d_m) + 20 * math.log10(2.4e9)
            + 20 * math.log10(4 * math.pi / 299792458.0) + 4 * cells)
    return 20.0 - loss


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--map-dir", help="directory holding the map files "
                    "(default: next to the scenario, or in a folder named after it)")
    ap.add_argument("--clearance", type=int, default=3,
                    help="minimum distance in px (Chebyshev) from a source to the nearest non-free cell (default 3)")
    ap.add_argument("--floor", type=float, default=-90.0,
                    help="receiver sensitivity for the coverage figure, dBm")
    ap.add_argument("--sample", type=int, default=3,
                    help="use every n-th free cell in x and y for the statistics")
    args = ap.parse_args()

    scen = json.load(open(args.scenario))
    base = os.path.dirname(os.path.abspath(args.scenario))
    dirs = [args.map_dir] if args.map_dir else [base, os.path.join(base, scen["name"])]
    for d in dirs:
        if os.path.exists(os.path.join(d, scen["occupancy"])):
            break
    else:
        sys.exit("cannot find %s in %s" % (scen["occupancy"], dirs))
    m = Map(os.path.join(d, scen["occupancy"]))
    nodes, edges = read_graph(os.path.join(d, scen["graph"]))
    reach = m.reachable(nodes)
    bad_nodes = [i for i, n in enumerate(nodes) if n not in reach]
    sample = [p for p in reach if p[0] % args.sample == 0 and p[1] % args.sample == 0]
    print("%s: %d x %d px, %.3f m/px, %d nodes, %d free cells reachable from them"
          % (scen["name"], m.w, m.h, m.res, len(nodes), len(reach)))
    failed = bool(bad_nodes)
    if bad_nodes:
        print("  nodes not on the free region of node 0:", bad_nodes)
    for s in scen["sources"]:
        c, r = m.cell(s["x"], s["y"])
        clear = m.clearance(c, r)
        ok = m.ok(c, r) and clear >= args.clearance and (c, r) in reach
        failed |= not ok
        cells, walls, heard = [], [], 0
        for p in sample:
            n, k = m.cells_crossed(p, (c, r))
            cells.append(n)
            walls.append(k)
            d = max(math.hypot(p[0] - c, p[1] - r) * m.res, m.res / 2)
            heard += rssi(d, n) >= args.floor
        cells.sort()
        walls.sort()
        share = lambda xs, f: 100.0 * sum(1 for x in xs if f(x)) / len(xs)
        near_node = min(math.hypot(c - x, r - y) for x, y in nodes) * m.res
        # only edges a robot would walk straight along (clear line of sight)
        near_edge = min([segment_distance((c, r), nodes[a], nodes[b])
                         for a, b in edges
                         if m.cells_crossed(nodes[a], nodes[b])[0] == 0]
                        or [math.inf]) * m.res
        print("  %-10s (%.2f, %.2f) m  cell (%d, %d)  clearance %d px  %s  "
              "nearest node %.1f m, nearest straight free edge %.1f m"
              % (s["name"], s["x"], s["y"], c, r, clear, "ok" if ok else "FAIL",
                 near_node, near_edge))
        print("             floor cells: %.0f%% in line of sight, %.0f%% behind >= 2 walls,"
              " median %d walls / %d occupied cells crossed, %.0f%% hear >= %g dBm"
              % (share(walls, lambda k: k == 0), share(walls, lambda k: k >= 2),
                 walls[len(walls) // 2], cells[len(cells) // 2],
                 100.0 * heard / len(sample), args.floor))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
