#!/usr/bin/env python3
"""Checks the test equipment itself: epuck_btcom.py answers BTcom as the firmware source says
and drives as the datasheet says; pty_relay.py delays, garbles and cuts as told.
Run: python3 equipment_selftest.py (exit 0 = all checks passed)."""

import math
import os
import subprocess
import sys
import tempfile
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))


def wait_for(pred, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.005)
    raise AssertionError(f"timed out waiting for {what}")


def start(script, *args):
    return subprocess.Popen([sys.executable, os.path.join(HERE, script), *args],
                            stdout=subprocess.DEVNULL)


def open_link(path):
    wait_for(lambda: os.path.exists(path), 5, path)
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    return fd


def exchange(fd, data, want_bytes=None, until=None, timeout=1.0):
    os.write(fd, data)
    got = b''
    deadline = time.monotonic() + timeout
    os.set_blocking(fd, False)
    while time.monotonic() < deadline:
        try:
            got += os.read(fd, 4096)
        except BlockingIOError:
            time.sleep(0.002)
        if want_bytes is not None and len(got) >= want_bytes:
            break
        if until is not None and got.endswith(until):
            break
    return got


def log_lines(path, kind):
    with open(path) as f:
        return [l.split() for l in f if l.startswith(kind + ' ')]


def main():
    tmp = tempfile.mkdtemp(prefix='brids_equipment_')
    procs = []
    try:
        emu_link, emu_log = os.path.join(tmp, 'epuck'), os.path.join(tmp, 'epuck.log')
        procs.append(start('epuck_btcom.py', '--link', emu_link, '--log', emu_log,
                           '--state-period-ms', '5'))
        fd = open_link(emu_link)
        # ASCII, as BTcom.c: lowercase letter, values, CR LF; lowercase commands accepted.
        assert exchange(fd, b"v\r", until=b"\r\n") == b"v,Version 2.0.0 January 2008\r\n"
        assert exchange(fd, b"X\r", until=b"\r\n") == b"z,Command not found\r\n"
        assert exchange(fd, b"D,1000,1000\r", until=b"\r\n") == b"d\r\n"
        assert exchange(fd, b"E\r", until=b"\r\n") == b"e,1000,1000\r\n"
        t0 = time.monotonic()
        time.sleep(0.5)
        q = exchange(fd, b"Q\r", until=b"\r\n").decode().strip().split(',')
        dt = time.monotonic() - t0
        assert q[0] == 'q' and abs(int(q[1]) - 1000 * dt) < 60, (q, dt)
        assert exchange(fd, b"S\r", until=b"\r\n") == b"s\r\n"
        # 1000 steps/s for ~0.5 s: 41 mm wheels -> 0.1288 mm per step, straight along +x.
        states = log_lines(emu_log, 'state')
        x = float(states[-1][2])
        steps = int(states[-1][7])
        assert abs(x - steps * math.pi * 41.0 / 1000) < 1.0, (x, steps)
        # Binary: -D l l r r, -Q, -N, 0 -> 4 + 16 bytes, little-endian.
        chain = bytes([0x100 - ord('D')]) + (300).to_bytes(2, 'little') + \
            (-200 & 0xFFFF).to_bytes(2, 'little') + bytes([0x100 - ord('Q'), 0x100 - ord('N'), 0])
        r = exchange(fd, chain, want_bytes=20)
        assert len(r) == 20 and int.from_bytes(r[4:6], 'little') == 10, r
        r = exchange(fd, bytes([0x100 - ord('E'), 0]), want_bytes=4)
        assert r == (300).to_bytes(2, 'little') + (-200 & 0xFFFF).to_bytes(2, 'little'), r
        cmds = log_lines(emu_log, 'cmd')
        assert [c[2:] for c in cmds[-3:]] == [['ascii', 'D', '1000', '1000'],
                                            ['ascii', 'S', '0', '0'],
                                            ['binary', 'D', '300', '-200']], cmds
        os.close(fd)
        # The robot keeps its speeds with no one on the link.
        time.sleep(0.1)
        assert log_lines(emu_log, 'state')[-1][5:7] == ['300', '-200']

        # Relay: 100 ms reply delay, then an outage of 0.5 s from 1.0 s on.
        relay_link, relay_log = os.path.join(tmp, 'relay'), os.path.join(tmp, 'relay.log')
        procs.append(start('pty_relay.py', '--robot', emu_link, '--link', relay_link,
                           '--log', relay_log, '--reply-delay-ms', '100', '--faults', '0:0.8',
                           '--outage', '1.0:0.5'))
        fd = open_link(relay_link)
        t = time.monotonic()
        assert exchange(fd, b"D,0,0\r", until=b"\r\n") == b"d\r\n"
        assert time.monotonic() - t >= 0.1
        wait_for(lambda: any(l.startswith('outage_start') for l in open(relay_log)), 3, 'outage')
        assert exchange(fd, b"V\r", until=b"\r\n", timeout=0.2) == b""
        wait_for(lambda: any(l.startswith('outage_end') for l in open(relay_log)), 3, 'outage end')
        t = time.monotonic()
        assert exchange(fd, b"D,0,0\r", until=b"\r\n") == b"d\r\n"
        assert time.monotonic() - t < 0.05  # the faults window is over
        os.close(fd)
        print("equipment self-test: all checks passed")
        return 0
    finally:
        for p in procs:
            p.terminate()
            p.wait(5)


if __name__ == '__main__':
    sys.exit(main())
