"""The same exact check written three ways, timed on one thread: numpy and torch (batched arrays)
against the numba kernel the fast backend uses. Used for the choice in docs/collision.md.

Run:  python tools/bench_array_backends.py [--batch 8192] [--repeats 5]

The work: forward kinematics of a batch of UR5e configurations, the 8 URDF
capsules' world segments, and the exact squared distance of every capsule
segment to every box of ws01 (the convex piecewise-quadratic minimised piece
by piece), then "some distance <= radius". No self-collision, no broad phase,
no early exit in the array versions (they cannot stop per configuration);
the numba kernel runs as the checker runs it (boxes only), which is the point.
The three answers are compared before anything is timed.
"""

from __future__ import annotations

import argparse
import statistics
import time
from importlib import resources

import numba
import numpy as np
import torch

from kgp.collision import CollisionChecker
from kgp.geometry import kernels
from kgp.world.workspace import load_workspace


def array_check(xp, qs, joints, capsules, links, boxes):
    """(B,) free, in the array library ``xp`` (numpy, or torch with the same names below)."""
    torchy = xp is torch
    cat = torch.cat if torchy else np.concatenate
    batch = qs.shape[0]
    frames_r = [xp.broadcast_to(xp.eye(3, dtype=qs.dtype), (batch, 3, 3))]
    frames_t = [xp.zeros((batch, 3), dtype=qs.dtype)]
    index = 0
    for parent, rotation, translation, moving in joints:
        r = frames_r[parent] @ rotation
        t = frames_t[parent] + (frames_r[parent] @ translation[:, None])[..., 0]
        if moving:
            c, s = xp.cos(qs[:, index]), xp.sin(qs[:, index])
            index += 1
            r0, r1 = r[:, :, 0] * c[:, None] + r[:, :, 1] * s[:, None], r[:, :, 1] * c[:, None] - r[:, :, 0] * s[:, None]
            r = xp.stack([r0, r1, r[:, :, 2]], **({"dim": 2} if torchy else {"axis": 2}))
        frames_r.append(r)
        frames_t.append(t)
    rot = xp.stack([frames_r[k] for k in links], **({"dim": 1} if torchy else {"axis": 1}))  # (B, C, 3, 3)
    tra = xp.stack([frames_t[k] for k in links], **({"dim": 1} if torchy else {"axis": 1}))
    p0 = (rot @ capsules[:, 0:3, None])[..., 0] + tra  # (B, C, 3)
    p1 = (rot @ capsules[:, 3:6, None])[..., 0] + tra
    centre, box_r, half = boxes[:, 0:3], boxes[:, 3:12].reshape(-1, 3, 3), boxes[:, 12:15]
    # into every box frame: (B, C, K, 3)
    a = ((p0[:, :, None, :] - centre) [..., None, :] @ box_r)[..., 0, :]
    b = ((p1[:, :, None, :] - centre)[..., None, :] @ box_r)[..., 0, :]
    d = b - a
    safe = xp.where(d == 0, xp.ones_like(d), d)
    breaks = cat([(-half - a) / safe, (half - a) / safe], -1)  # (B, C, K, 6)
    breaks = xp.where(cat([d, d], -1) == 0, xp.zeros_like(breaks), breaks)
    breaks = xp.clip(breaks, 0.0, 1.0)
    ends = cat([xp.zeros_like(breaks[..., :1]), breaks, xp.ones_like(breaks[..., :1])], -1)
    ends = torch.sort(ends, dim=-1).values if torchy else np.sort(ends, axis=-1)  # (B, C, K, 8)
    lo, hi = ends[..., :-1], ends[..., 1:]  # 7 pieces
    mid = (lo + hi) / 2
    x_mid = a[..., None, :] + mid[..., None] * d[..., None, :]  # (B, C, K, 7, 3)
    # on each piece every axis is inside its slab (0) or beyond one face: e = (a - face) + t d
    face = xp.where(x_mid > half[:, None, :], half[:, None, :] * xp.ones_like(x_mid),
                    xp.where(x_mid < -half[:, None, :], -half[:, None, :] * xp.ones_like(x_mid), xp.zeros_like(x_mid)))
    active = (face != 0)
    e0 = xp.where(active, a[..., None, :] - face, xp.zeros_like(face))
    dd = xp.where(active, d[..., None, :] * xp.ones_like(face), xp.zeros_like(face))
    quad_a, quad_b = (dd * dd).sum(-1), (e0 * dd).sum(-1)
    vertex = xp.where(quad_a > 0, -quad_b / xp.where(quad_a > 0, quad_a, xp.ones_like(quad_a)), lo)
    vertex = xp.minimum(xp.maximum(vertex, lo), hi)
    value = ((e0 + vertex[..., None] * dd) ** 2).sum(-1).min(-1)  # (B, C, K)
    value = value.values if torchy and hasattr(value, "values") else value
    radius = capsules[:, 6][None, :, None]
    return ~((value <= radius * radius).reshape(batch, -1).any(-1))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=8192)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    numba.set_num_threads(1)
    workspace = load_workspace(str(resources.files("kgp") / "assets" / "workspaces" / "train" / "ws01.yaml"))
    scene = CollisionChecker(workspace)._backend.scene
    model = scene.model
    joints = [(j.parent, j.rotation, j.translation, j.kind != "fixed") for j in model.joints]
    moving = np.array([c.link != 0 for c in model.capsules])
    capsules = scene._capsules[moving]
    links = [c.link for c, m in zip(model.capsules, moving) if m]
    qs = np.random.default_rng(0).uniform(-np.pi, np.pi, (args.batch, 6))
    arrays = list(scene._arrays(None))
    arrays[6] = np.zeros((0, 2), dtype=np.int64)  # no self pairs
    arrays[8] = np.zeros((0, 2), dtype=np.int64)  # no base pairs
    out = np.empty(args.batch, dtype=bool)

    def run_numba():
        kernels.valid_serial(qs, *arrays, out)
        return out

    tj = [(p, torch.as_tensor(r), torch.as_tensor(t), m) for p, r, t, m in joints]
    tq, tc, tb = torch.as_tensor(qs), torch.as_tensor(capsules), torch.as_tensor(scene._boxes)
    versions = {
        "numba (the kernel, early exit)": run_numba,
        "numpy float64": lambda: array_check(np, qs, joints, capsules, links, scene._boxes),
        "torch float64 (CPU)": lambda: array_check(torch, tq, tj, tc, links, tb).numpy(),
    }
    answers = {name: np.asarray(f()) for name, f in versions.items()}
    reference = answers["numba (the kernel, early exit)"]
    for name, answer in answers.items():
        print(f"{name}: {int((answer != reference).sum())} of {args.batch} answers differ from numba's")
    print(f"| version ({args.batch} configurations, 1 thread) | configurations/s, median (min - max) of {args.repeats} |")
    print("|---|---|")
    for name, f in versions.items():
        rates = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            f()
            rates.append(args.batch / (time.perf_counter() - t0))
        print(f"| {name} | {statistics.median(rates):,.0f} ({min(rates):,.0f} - {max(rates):,.0f}) |")
    return 0


if __name__ == "__main__":
    from kgp.backends.quiet import exit_quietly

    exit_quietly(main())  # no nanobind "leaked ..." lines after the output
