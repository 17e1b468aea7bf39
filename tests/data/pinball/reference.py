#!/usr/bin/env python3
"""The Pinball step of RLPy's `PinballModel` (rlpy/Domains/Pinball.py, BSD
3-Clause, "Copyright 2013, RLPy"; Pierre-Luc Bacon's original, adapted by
Austin Hays), ported by hand to the Python standard library (no numpy), for
reach's conformance test (tests/pinball.rs).

    reference.py TABLE.cfg ACTIONS.txt

ACTIONS.txt holds one action sequence a line (action indices 0-4 in the
domain's order: +x, -y, -x, +y, none, separated by spaces). For each
sequence the ball starts at the table's first start at rest and the actions
are applied as executed actions (no noise: the test gives the actions the
noise would have chosen). Each step prints `x y xdot ydot` as float.hex,
then `end` after the step that reaches the target (the episode ends there)
or after the last action; one block per sequence.

What numpy did is done with floats in the same order: a 2-vector `dot` is
a0*b0 + a1*b1, `np.linalg.norm` is sqrt(dot(v, v)), `np.arctan2`, `np.cos`
and `np.sin` are the C library's (math.atan2, math.cos, math.sin).
"""

import math
import sys

DRAG = 0.995
# the domain's action list: ACC_X, DEC_Y, DEC_X, ACC_Y, ACC_NONE
EFFECTS = [(1, 0), (0, -1), (-1, 0), (0, 1), (0, 0)]


def read_cfg(path):
    obstacles, target, target_rad, ball_rad, start = [], None, 0.01, 0.01, []
    with open(path) as fp:
        for line in fp:
            tokens = line.strip().split()
            if not tokens:
                continue
            if tokens[0] == 'polygon':
                xs = list(map(float, tokens[1:]))
                obstacles.append(list(zip(xs[0::2], xs[1::2])))
            elif tokens[0] == 'target':
                target = (float(tokens[1]), float(tokens[2]))
                target_rad = float(tokens[3])
            elif tokens[0] == 'start':
                xs = list(map(float, tokens[1:]))
                start = list(zip(xs[0::2], xs[1::2]))
            elif tokens[0] == 'ball':
                ball_rad = float(tokens[1])
    return obstacles, target, target_rad, ball_rad, start


def angle(v1, v2):
    """PinballObstacle._angle"""
    d = math.atan2(v1[0], v1[1]) - math.atan2(v2[0], v2[1])
    if d < 0:
        d += 2 * math.pi
    return d


class Obstacle:
    def __init__(self, points):
        self.points = points
        self.min_x = min(p[0] for p in points)
        self.max_x = max(p[0] for p in points)
        self.min_y = min(p[1] for p in points)
        self.max_y = max(p[1] for p in points)
        self.edges = [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]
        self.double = False
        self.intercept = None

    def collision(self, pos, vel, r):
        self.double = False
        if pos[0] - r > self.max_x or pos[0] + r < self.min_x:
            return False
        if pos[1] - r > self.max_y or pos[1] + r < self.min_y:
            return False
        found = False
        for edge in self.edges:
            if intercept_edge(edge, pos, vel, r):
                if found:
                    # _select_edge's choice is never used: a corner reverses
                    self.double = True
                else:
                    self.intercept = edge
                    found = True
        return found

    def collision_effect(self, vel):
        if self.double:
            return [-vel[0], -vel[1]]
        (ax, ay), (bx, by) = self.intercept
        ov = (bx - ax, by - ay)
        if ov[0] < 0:
            ov = (ax - bx, ay - by)
        theta = angle(vel, ov) - math.pi
        if theta < 0:
            theta += 2 * math.pi
        theta += angle((-1, 0), ov)
        if theta > 2 * math.pi:
            theta -= 2 * math.pi
        speed = math.sqrt(vel[0] * vel[0] + vel[1] * vel[1])
        return [speed * math.cos(theta), speed * math.sin(theta)]


def intercept_edge(edge, pos, vel, r):
    """PinballObstacle._intercept_edge"""
    (ax, ay), (bx, by) = edge
    ex, ey = bx - ax, by - ay
    dx, dy = pos[0] - ax, pos[1] - ay
    s = (dx * ex + dy * ey) / (ex * ex + ey * ey)
    if s > 1.0:
        s = 1.0
    elif s < 0.0:
        s = 0.0
    cx, cy = ax + ex * s, ay + ey * s
    ox, oy = pos[0] - cx, pos[1] - cy
    if ox * ox + oy * oy <= r * r:
        a = angle((cx - pos[0], cy - pos[1]), vel)
        if a > math.pi:
            a = 2 * math.pi - a
        if a > math.pi / 1.99:
            return False
        return True
    return False


def clip(x):
    if x > 2:
        x = 2
    if x < -2:
        x = -2
    return x


def take_action(obstacles, pos, vel, r, target, target_rad, action):
    """PinballModel.take_action, then the domain's _check_bounds; True at the target."""
    ended = False
    for i in range(20):
        if i == 0:
            dx, dy = EFFECTS[action]
            vel[0] = clip(vel[0] + dx / 5.0)
            vel[1] = clip(vel[1] + dy / 5.0)
        pos[0] += vel[0] * r / 20.0
        pos[1] += vel[1] * r / 20.0
        n = 0
        dxdy = [0, 0]
        for obs in obstacles:
            if obs.collision(pos, vel, r):
                e = obs.collision_effect(vel)
                dxdy = [dxdy[0] + e[0], dxdy[1] + e[1]]
                n += 1
        if n == 1:
            vel[0], vel[1] = dxdy
            if i == 19:
                pos[0] += vel[0] * r / 20.0
                pos[1] += vel[1] * r / 20.0
        elif n > 1:
            vel[0], vel[1] = -vel[0], -vel[1]
        gx, gy = pos[0] - target[0], pos[1] - target[1]
        if math.sqrt(gx * gx + gy * gy) < target_rad:
            ended = True
            break
    if not ended:
        vel[0] *= DRAG
        vel[1] *= DRAG
    for k in range(2):
        if pos[k] > 1.0:
            pos[k] = 0.95
        if pos[k] < 0.0:
            pos[k] = 0.05
    return ended


def main():
    polygons, target, target_rad, r, start = read_cfg(sys.argv[1])
    obstacles = [Obstacle(p) for p in polygons]
    out = []
    with open(sys.argv[2]) as fp:
        for line in fp:
            actions = [int(a) for a in line.split()]
            pos, vel = list(start[0]), [0.0, 0.0]
            for a in actions:
                ended = take_action(obstacles, pos, vel, r, target, target_rad, a)
                out.append(' '.join(float.hex(v) for v in (pos[0], pos[1], vel[0], vel[1])))
                if ended:
                    break
            out.append('end')
    sys.stdout.write('\n'.join(out) + '\n')


if __name__ == '__main__':
    main()
