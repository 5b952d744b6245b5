#!/usr/bin/env python3
"""vigild's memory under clients that ask a static file for many byte ranges
and never read the answer (docs/PERFORMANCE.md, "Static files").

For each client count it starts a fresh vigild on a scratch database and
loopback ports, opens that many connections, sends each one GET of the
vendored uPlot script with `Range: bytes=0-,0-,...` (1,024 ranges, 3 KB),
reads nothing (a 4 KiB receive buffer), samples vigild's VmRSS every 100 ms
for HOLD seconds and prints the baseline, the peak while the clients hold on,
and the RSS 3 s after they close.

Usage: python3 bench/range_rss.py [BUILD_DIR] [CLIENTS...]   (default: build 10 20)
Environment: VIGILD=PATH (another vigild binary), HOLD (10 s), RANGES (1024).
"""
import os
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rss(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return -1


def run(vigild, clients, hold, ranges):
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen(
            [vigild, "--listen", "127.0.0.1:0", "--http-listen", "127.0.0.1:0", "--db", tmp + "/vigil.db",
             "--web-root", ROOT + "/web"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        port = None
        for line in proc.stdout:
            if line.startswith("rest api on "):
                port = int(line.strip().rsplit(":", 1)[1])
            if line.startswith("listening on "):
                break
        if port is None:
            sys.exit("range_rss.py: vigild printed no REST address")
        time.sleep(0.5)
        base = rss(proc.pid)
        request = ("GET /vendor/uplot/uPlot.esm.js HTTP/1.1\r\nHost: x\r\nRange: bytes=0-" + ",0-" * (ranges - 1) +
                   "\r\n\r\n").encode()
        socks = []
        for _ in range(clients):
            s = socket.socket()
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            s.connect(("127.0.0.1", port))
            s.sendall(request)
            socks.append(s)
        peak = base
        end = time.time() + hold
        while time.time() < end:
            peak = max(peak, rss(proc.pid))
            time.sleep(0.1)
        for s in socks:
            s.close()
        time.sleep(3)
        after = rss(proc.pid)
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()  # still writing the bodies it built
            proc.wait()
        return base, peak, after


def main():
    args = sys.argv[1:]
    build = "build"
    if args and not args[0].isdigit():
        build = args.pop(0)
    counts = [int(a) for a in args] or [10, 20]
    vigild = os.environ.get("VIGILD") or os.path.join(build, "server", "vigild")
    hold = float(os.environ.get("HOLD", "10"))
    ranges = int(os.environ.get("RANGES", "1024"))
    mib = 1 << 20
    print(f"vigild {vigild}, {ranges} ranges a request, clients hold {hold:g} s without reading")
    print("clients  baseline MiB  peak MiB  after close MiB")
    for n in counts:
        base, peak, after = run(vigild, n, hold, ranges)
        print(f"{n:7d}  {base / mib:12.1f}  {peak / mib:8.1f}  {after / mib:15.1f}", flush=True)


if __name__ == "__main__":
    main()
