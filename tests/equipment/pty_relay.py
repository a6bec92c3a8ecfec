#!/usr/bin/env python3
"""A fault-injecting serial relay between a robot link's user and the robot: test equipment.

It opens the robot's pty (--robot PATH, e.g. the slave of epuck_btcom.py), creates a pty of
its own for the other side (the bridge opens --link PATH, a symlink to its slave) and
forwards bytes both ways, injecting seeded faults from outside the code under test
(Python 3 standard library only, nothing shared with bridge/):

  --reply-delay-ms D     robot -> bridge bytes leave D ms after they came (order kept)
  --command-delay-ms D   bridge -> robot bytes likewise
  --jitter-ms J          plus a uniform random 0..J ms on each chunk (order kept)
  --garbage P            each robot -> bridge chunk gets, with probability P, 1..--garbage-max
                         random bytes inserted at a random place (--garbage-set printable|any)
  --drop P               each robot -> bridge byte is dropped with probability P
  --faults S:E           delay/garbage/drop apply only from S to E seconds after the start
  --outage S:D           from S s after the start, for D s, nothing is forwarded either way
                         (bytes read meanwhile are discarded, counted); repeatable
  --outage-mode silent|hangup   silent keeps the bridge's pty open (a Bluetooth link that went
                         quiet); hangup closes it (the bridge reads a hang-up) and makes a new
                         one, re-pointing --link, when the outage ends
  --seed N               the random faults are reproducible

Events go to stdout (or --log FILE), one a line, t = CLOCK_MONOTONIC seconds:
  ready <link> <slave>
  outage_start <t>  /  outage_end <t>
  counts <t> commands=<bytes> replies=<bytes> garbage=<bytes> garbage_chunks=<n>
         dropped=<bytes> delayed=<chunks> discarded=<bytes>      every second and at exit
"""

import argparse
import collections
import os
import random
import select
import signal
import string
import sys
import termios
import time
import tty


def span(text):
    s, d = text.split(':')
    return float(s), float(d)


class Side:
    """The relay's pty for the bridge: master fd here, slave path behind --link."""

    def __init__(self, link):
        self.link = link
        self.master = self.slave = None

    def open(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tty.setraw(self.master)
        path = os.ttyname(self.slave)
        if os.path.lexists(self.link):
            os.unlink(self.link)
        os.symlink(path, self.link)
        return path

    def close(self):
        for fd in (self.master, self.slave):
            if fd is not None:
                os.close(fd)
        self.master = self.slave = None
        if os.path.lexists(self.link):
            os.unlink(self.link)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', required=True)
    ap.add_argument('--link', required=True)
    ap.add_argument('--reply-delay-ms', type=float, default=0.0)
    ap.add_argument('--command-delay-ms', type=float, default=0.0)
    ap.add_argument('--jitter-ms', type=float, default=0.0)
    ap.add_argument('--garbage', type=float, default=0.0)
    ap.add_argument('--garbage-max', type=int, default=3)
    ap.add_argument('--garbage-set', choices=('printable', 'any'), default='any')
    ap.add_argument('--drop', type=float, default=0.0)
    ap.add_argument('--faults', type=span, default=None)
    ap.add_argument('--outage', type=span, action='append', default=[])
    ap.add_argument('--outage-mode', choices=('silent', 'hangup'), default='silent')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--log')
    ap.add_argument('--duration-s', type=float, default=0.0)
    a = ap.parse_args()

    out_file = open(a.log, 'w', buffering=1) if a.log else sys.stdout

    def out(line):
        out_file.write(line + "\n")
        out_file.flush()

    rng = random.Random(a.seed)
    robot = os.open(a.robot, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        tty.setraw(robot)
    except termios.error:
        pass
    side = Side(a.link)
    slave_path = side.open()
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    start = time.monotonic()
    counts = collections.OrderedDict(
        commands=0, replies=0, garbage=0, garbage_chunks=0, dropped=0, delayed=0, discarded=0)
    to_robot = collections.deque()  # (due, bytes)
    to_bridge = collections.deque()
    garbage_set = (string.ascii_letters + string.digits + ',;:.-').encode() \
        if a.garbage_set == 'printable' else bytes(range(256))

    def faults_on(now):
        if a.faults is None:
            return True
        s, e = a.faults
        return s <= now - start < e

    def in_outage(now):
        return any(s <= now - start < s + d for s, d in a.outage)

    def report(now):
        out(f"counts {now:.6f} " + " ".join(f"{k}={v}" for k, v in counts.items()))

    def enqueue(queue, data, delay_ms, faulty, now):
        delay = delay_ms / 1000.0 if faulty else 0.0
        if faulty and (delay > 0 or a.jitter_ms > 0):
            counts['delayed'] += 1
            delay += rng.uniform(0, a.jitter_ms / 1000.0)
        due = now + delay
        if queue and queue[-1][0] > due:
            due = queue[-1][0]  # never reorder
        queue.append((due, data))

    out(f"ready {a.link} {slave_path}")
    if a.log:
        print(f"ready {a.link} {slave_path}", flush=True)
    outage = False
    next_report = start + 1.0
    while not stop:
        now = time.monotonic()
        if a.duration_s and now - start > a.duration_s:
            break
        if now >= next_report:
            report(now)
            next_report += 1.0
        o = in_outage(now)
        if o != outage:
            outage = o
            out(f"{'outage_start' if o else 'outage_end'} {now:.6f}")
            to_robot.clear()
            to_bridge.clear()
            if a.outage_mode == 'hangup':
                if o:
                    side.close()
                else:
                    side.open()
        # Deliver what is due.
        for queue, fd_of in ((to_robot, lambda: robot), (to_bridge, lambda: side.master)):
            while queue and queue[0][0] <= now:
                _, data = queue.popleft()
                fd = fd_of()
                if fd is None:
                    continue
                try:
                    os.write(fd, data)
                except OSError:
                    pass
        fds = [robot] + ([side.master] if side.master is not None else [])
        waits = [q[0][0] - now for q in (to_robot, to_bridge) if q]
        timeout = max(0.0, min([0.01] + waits))
        try:
            ready, _, _ = select.select(fds, [], [], timeout)
        except InterruptedError:
            continue
        now = time.monotonic()
        for fd in ready:
            try:
                data = os.read(fd, 4096)
            except OSError:
                data = b''
            if not data:
                time.sleep(0.001)  # no one on the other end of this pty (yet)
                continue
            if outage:
                counts['discarded'] += len(data)
                continue
            if fd == robot:
                counts['replies'] += len(data)
                faulty = faults_on(now)
                if faulty and a.drop > 0:
                    kept = bytes(b for b in data if rng.random() >= a.drop)
                    counts['dropped'] += len(data) - len(kept)
                    data = kept
                if faulty and a.garbage > 0 and rng.random() < a.garbage:
                    n = rng.randint(1, a.garbage_max)
                    junk = bytes(rng.choice(garbage_set) for _ in range(n))
                    at = rng.randint(0, len(data))
                    data = data[:at] + junk + data[at:]
                    counts['garbage'] += n
                    counts['garbage_chunks'] += 1
                if data:
                    enqueue(to_bridge, data, a.reply_delay_ms, faulty, now)
            else:
                counts['commands'] += len(data)
                enqueue(to_robot, data, a.command_delay_ms, faults_on(now), now)
    report(time.monotonic())
    side.close()
    os.close(robot)
    return 0


if __name__ == '__main__':
    sys.exit(main())
