#!/usr/bin/env python3
"""An e-puck1 running GCtronic's BTcom firmware, on a pseudo-terminal: test equipment.

Written from the firmware's source (e-puck-library program/BTcom/BTcom.c, version 2.0.0,
January 2008) and the e-puck datasheet, sharing nothing with bridge/ (Python 3 standard
library only), so a misreading of the protocol or of the kinematics in the bridge's own
emulator does not hide here.

What the firmware does, and so this does:
  * It waits for a byte. A byte with the high bit set (a negative char) starts a binary
    chain, a byte 1..127 an ASCII line, a 0x00 byte outside a chain is skipped.
  * ASCII: leading CR/LF skipped, the line runs to CR or LF, its first letter is
    upper-cased; the reply is the lowercase letter, optional ",values", then CR LF.
    D,l,r -> "d" (speeds set)   E -> "e,l,r" (the last D values)   Q -> "q,l,r" (steps)
    N -> "n,p0..p7"   S -> "s" (motors stop)   V -> "v,Version 2.0.0 January 2008"
    anything unknown -> "z,Command not found".
  * Binary: command bytes are negated letters; -'D' reads 4 argument bytes (left lo, hi,
    right lo, hi), -'L' reads 2; -'E'/-'Q' add 4 reply bytes, -'N'/-'O' 16, -'a' 6; unknown
    bytes are ignored; the chain ends at a 0x00 byte, then all replies go out together,
    16-bit values little-endian (low byte first).
  * Nothing stops the motors but a command: when the link goes quiet or drops, the robot
    keeps its last wheel speeds.

Kinematics (e-puck datasheet): 41 mm wheels, 53 mm between them, stepper motors of 1000
steps per wheel turn, at most 1000 steps/s (the motor library saturates higher values).

Output (stdout, or --log FILE), one event per line, t = CLOCK_MONOTONIC seconds:
  ready <slave> <link>
  cmd <t> <mode> <what> <left> <right>      mode ascii|binary; what D|S (a wheel command)
  state <t> <x> <y> <theta> <left> <right> <steps_l> <steps_r>   every --state-period-ms
--echo-prox makes the proximity replies carry the last D speeds (p0 = left + 2048,
p1 = right + 2048, p2 = the number of wheel commands mod 4096) so a test can tell which
command a reply answers.
"""

import argparse
import math
import os
import select
import signal
import sys
import time
import tty

WHEEL_DIAMETER_MM = 41.0
AXLE_MM = 53.0
STEPS_PER_TURN = 1000
MAX_SPEED = 1000
MM_PER_STEP = math.pi * WHEEL_DIAMETER_MM / STEPS_PER_TURN
PROX_DEFAULT = [10, 11, 12, 13, 14, 15, 16, 17]


def int16(v):
    v &= 0xFFFF
    return v - 0x10000 if v >= 0x8000 else v


def le16(v):
    v &= 0xFFFF
    return bytes((v & 0xFF, v >> 8))


class Robot:
    """Differential drive integrated exactly over each interval (constant wheel speeds)."""

    def __init__(self, x, y, theta, now):
        self.x, self.y, self.theta = x, y, theta
        self.left = self.right = 0  # steps/s
        self.pos_l = self.pos_r = 0.0  # steps, unwrapped
        self.t = now
        self.commands = 0

    def advance(self, now):
        dt = now - self.t
        if dt <= 0:
            return
        self.t = now
        dl, dr = self.left * dt, self.right * dt
        self.pos_l += dl
        self.pos_r += dr
        sl, sr = dl * MM_PER_STEP, dr * MM_PER_STEP
        ds, dth = (sl + sr) / 2.0, (sr - sl) / AXLE_MM
        if abs(dth) < 1e-9:
            self.x += ds * math.cos(self.theta)
            self.y += ds * math.sin(self.theta)
        else:
            r = ds / dth
            self.x += r * (math.sin(self.theta + dth) - math.sin(self.theta))
            self.y -= r * (math.cos(self.theta + dth) - math.cos(self.theta))
        self.theta = math.atan2(math.sin(self.theta + dth), math.cos(self.theta + dth))

    def set_speed(self, left, right, now):
        self.advance(now)
        clamp = lambda v: max(-MAX_SPEED, min(MAX_SPEED, int16(v)))
        self.left, self.right = clamp(left), clamp(right)
        self.commands += 1

    def steps(self):
        return int16(math.floor(self.pos_l)), int16(math.floor(self.pos_r))


class Firmware:
    def __init__(self, robot, out, echo_prox):
        self.robot, self.out, self.echo_prox = robot, out, echo_prox
        self.mode = None  # None, 'ascii', 'binary'
        self.line = bytearray()
        self.chain = bytearray()  # binary replies of the current chain
        self.need = 0  # binary argument bytes still to read
        self.args = bytearray()
        self.cmd = 0
        self.last_d = (0, 0)

    def prox(self):
        if not self.echo_prox:
            return PROX_DEFAULT
        p = list(PROX_DEFAULT)
        p[0] = (self.last_d[0] + 2048) & 0xFFF
        p[1] = (self.last_d[1] + 2048) & 0xFFF
        p[2] = self.robot.commands & 0xFFF
        return p

    def wheel(self, mode, what, left, right):
        now = time.monotonic()
        self.robot.set_speed(left, right, now)
        if what == 'D':
            self.last_d = (int16(left), int16(right))
        self.out(f"cmd {now:.6f} {mode} {what} {self.robot.left} {self.robot.right}")

    def feed(self, data):
        reply = bytearray()
        for b in data:
            if self.mode == 'binary':
                self.binary_byte(b, reply)
            elif self.mode == 'ascii':
                if b in (0x0D, 0x0A):
                    reply += self.ascii_line(bytes(self.line))
                    self.line.clear()
                    self.mode = None
                else:
                    self.line.append(b)
            elif b >= 0x80:
                self.mode = 'binary'
                self.chain.clear()
                self.binary_byte(b, reply)
            elif b in (0x00, 0x0D, 0x0A):
                continue  # idle: a 0x00, or the CR/LF before a line
            else:
                self.mode = 'ascii'
                self.line = bytearray([b])
        return bytes(reply)

    def binary_byte(self, b, reply):
        if self.need:
            self.args.append(b)
            self.need -= 1
            if self.need == 0:
                self.binary_args_done()
            return
        if b == 0x00:  # end of chain: the replies go out together
            reply += self.chain
            self.chain.clear()
            self.mode = None
            return
        letter = chr((-b) & 0xFF) if b >= 0x80 else None
        self.cmd = letter
        if letter == 'D':
            self.need, self.args = 4, bytearray()
        elif letter == 'L':
            self.need, self.args = 2, bytearray()
        elif letter == 'E':
            self.chain += le16(self.last_d[0]) + le16(self.last_d[1])
        elif letter == 'Q':
            self.robot.advance(time.monotonic())
            sl, sr = self.robot.steps()
            self.chain += le16(sl) + le16(sr)
        elif letter == 'N':
            self.chain += b''.join(le16(v) for v in self.prox())
        elif letter == 'O':
            self.chain += b''.join(le16(500) for _ in range(8))
        elif letter == 'a':
            self.chain += le16(2000) + le16(2000) + le16(2600)
        # anything else: silently ignored, as the firmware does

    def binary_args_done(self):
        a = self.args
        if self.cmd == 'D':
            self.wheel('binary', 'D', a[0] | (a[1] << 8), a[2] | (a[3] << 8))

    def ascii_line(self, raw):
        text = raw.decode('latin-1')
        letter = text[0].upper()
        fields = text.split(',')[1:]

        def ints(n):
            vals = []
            for f in fields[:n]:
                try:
                    vals.append(int(f.strip()))
                except ValueError:
                    vals.append(0)  # sscanf leaves the variable as it was; 0 is close enough
            return vals + [0] * (n - len(vals))

        if letter == 'D':
            l, r = ints(2)
            self.wheel('ascii', 'D', l, r)
            return b"d\r\n"
        if letter == 'S':
            self.wheel('ascii', 'S', 0, 0)
            return b"s\r\n"
        if letter == 'E':
            return f"e,{self.last_d[0]},{self.last_d[1]}\r\n".encode()
        if letter == 'Q':
            self.robot.advance(time.monotonic())
            sl, sr = self.robot.steps()
            return f"q,{sl},{sr}\r\n".encode()
        if letter == 'N':
            return ("n," + ",".join(str(v) for v in self.prox()) + "\r\n").encode()
        if letter == 'V':
            return b"v,Version 2.0.0 January 2008\r\n"
        if letter in ('L', 'B', 'F'):
            return (letter.lower() + "\r\n").encode()
        return b"z,Command not found\r\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--link', help='make this path a symlink to the pty slave')
    ap.add_argument('--log', help='write events here instead of stdout')
    ap.add_argument('--x', type=float, default=0.0)
    ap.add_argument('--y', type=float, default=0.0)
    ap.add_argument('--theta', type=float, default=0.0)
    ap.add_argument('--state-period-ms', type=float, default=10.0)
    ap.add_argument('--echo-prox', action='store_true')
    ap.add_argument('--duration-s', type=float, default=0.0, help='exit after this long (0: never)')
    a = ap.parse_args()

    out_file = open(a.log, 'w', buffering=1) if a.log else sys.stdout

    def out(line):
        out_file.write(line + "\n")
        out_file.flush()

    master, slave = os.openpty()
    tty.setraw(slave)
    tty.setraw(master)
    slave_path = os.ttyname(slave)
    if a.link:
        if os.path.lexists(a.link):
            os.unlink(a.link)
        os.symlink(slave_path, a.link)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    start = time.monotonic()
    robot = Robot(a.x, a.y, a.theta, start)
    fw = Firmware(robot, out, a.echo_prox)
    out(f"ready {slave_path} {a.link or ''}")
    if a.log:
        print(f"ready {slave_path} {a.link or ''}", flush=True)
    period = a.state_period_ms / 1000.0
    next_state = start
    while not stop:
        now = time.monotonic()
        if a.duration_s and now - start > a.duration_s:
            break
        if now >= next_state:
            robot.advance(now)
            sl, sr = robot.steps()
            out(f"state {now:.6f} {robot.x:.3f} {robot.y:.3f} {robot.theta:.5f} "
                f"{robot.left} {robot.right} {sl} {sr}")
            next_state += period
            if next_state < now:
                next_state = now + period
        try:
            ready, _, _ = select.select([master], [], [], max(0.0, min(period, next_state - now)))
        except InterruptedError:
            continue
        if not ready:
            continue
        try:
            data = os.read(master, 4096)
        except OSError:
            data = b''  # no reader on the slave side: EIO until someone opens it
        if not data:
            time.sleep(0.001)
            continue
        reply = fw.feed(data)
        if reply:
            os.write(master, reply)
    if a.link and os.path.islink(a.link):
        os.unlink(a.link)
    return 0


if __name__ == '__main__':
    sys.exit(main())
