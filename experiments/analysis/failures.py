#!/usr/bin/python3
"""Why the failed episodes of a `socnav eval --trajectories` run failed.

    /usr/bin/python3 experiments/analysis/failures.py runs/val-rrl/trajectories.h5 [--window 100]

For each time-out it looks at the last --window steps and sorts it by the nearest pedestrian
(median distance: "ped <= 1.3 m", "ped <= 2.5 m", "no ped near") and by whether the robot got
anywhere ("stalled": moved under 0.3 m net, else "moving"), and reports whether the robot
chattered (its linear velocity changed sign in more than a third of the steps) and whether the
pedestrian nearest to it made progress (net displacement per step, m) and how often it was
inside the robot's field of view (by angle only, occlusion ignored; --fov-deg, default the
protocol's 90), how far it stood and where (ahead, beside or behind the robot) at the end.
Collisions are counted.
Needs Debian's python3-h5py and python3-numpy, installed when missing (as learning_curve.sh
installs gnuplot).
"""
import argparse
import collections
import os
import subprocess
import sys


def install_missing(packages):
    """apt-get installs the Debian packages (sudo when not root); exits with a message if that fails."""
    cmd = ["apt-get", "install", "-y", "-qq", "--no-install-recommends"] + packages
    if os.geteuid() != 0:
        cmd = ["sudo"] + cmd
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    except (OSError, subprocess.CalledProcessError) as e:
        sys.exit(f"failures.py: needs Debian's {' '.join(packages)}; installing them failed ({e})")


try:
    import h5py
    import numpy as np
except ImportError:
    install_missing(["python3-h5py", "python3-numpy"])
    import h5py
    import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trajectories")
    ap.add_argument("--window", type=int, default=100, help="steps at the end of a time-out")
    ap.add_argument("--list", action="store_true", help="one line per time-out")
    ap.add_argument("--fov-deg", type=float, default=90.0, help="the robot's field of view")
    args = ap.parse_args()
    try:
        f = h5py.File(args.trajectories, "r")
    except OSError as e:
        sys.exit(f"failures.py: {args.trajectories}: {e}")
    episodes = f["episodes"]
    kinds = collections.Counter()
    total = collisions = timeouts = chatter = 0
    ped_progress = []
    ped_in_view = []
    ped_dist = []
    ped_side = collections.Counter()  # where the nearest pedestrian stands at the end, robot frame
    for key in sorted(episodes, key=int):
        g = episodes[key]
        a = g.attrs
        total += 1
        collisions += int(a["collision"])
        if not a["timeout"]:
            continue
        timeouts += 1
        robot = g["robot"][:]
        peds = g["peds_xy"][:]
        w = min(args.window, len(robot) - 1)
        r = robot[-w - 1:]
        moved = float(np.linalg.norm(r[-1, :2] - r[0, :2]))
        v = r[1:, 3]
        flips = float(np.mean(np.sign(v[1:]) * np.sign(v[:-1]) < 0)) if len(v) > 1 else 0.0
        chatter += flips > 1 / 3
        near_d = float("inf")
        near_progress = float("nan")
        in_view = float("nan")
        side = ""
        if peds.shape[1]:
            p = peds[-w - 1:]
            d = np.linalg.norm(p - r[:, None, :2], axis=2)
            i = int(np.argmin(np.median(d, axis=0)))
            near_d = float(np.median(d[:, i]))
            near_progress = float(np.linalg.norm(p[-1, i] - p[0, i]) / w)
            rel = p[:, i] - r[:, :2]
            off = np.arctan2(rel[:, 1], rel[:, 0]) - r[:, 2]
            off = (off + np.pi) % (2 * np.pi) - np.pi
            in_view = float(np.mean(np.abs(off) <= np.radians(args.fov_deg) / 2))
            end = abs(np.degrees(off[-1]))
            side = "ahead" if end < 45 else "beside" if end < 135 else "behind"
        kind = "ped <= 1.3 m" if near_d <= 1.3 else "ped <= 2.5 m" if near_d <= 2.5 else "no ped near"
        kind += ", stalled" if moved < 0.3 else ", moving"
        kinds[kind] += 1
        if near_d <= 1.3:
            ped_progress.append(near_progress)
            ped_in_view.append(in_view)
            ped_dist.append(near_d)
            ped_side[side] += 1
        if args.list:
            scene = a["scene"].decode() if isinstance(a["scene"], bytes) else a["scene"]
            print(f"episode {key:>5} {scene:<14} {kind:<22} nearest ped {near_d:5.2f} m "
                  f"(progress {near_progress * 1000:5.1f} mm/step), robot moved {moved:5.2f} m, "
                  f"v sign flips {flips:4.0%}, ped in view {in_view:4.0%}")
    print(f"{total} episodes: {collisions} collisions, {timeouts} time-outs")
    for kind, n in kinds.most_common():
        print(f"  time-outs, {kind:<22} {n:5d}")
    if timeouts:
        print(f"  time-outs where the robot chattered (v changes sign in > 1/3 of the steps): {chatter}")
    if ped_progress:
        q = np.percentile(ped_progress, [25, 50, 75]) * 1000
        print(f"  nearest pedestrian's net progress in the ped <= 1.3 m time-outs: "
              f"quartiles {q[0]:.1f} / {q[1]:.1f} / {q[2]:.1f} mm per step (walking: 50)")
        q = np.percentile(ped_in_view, [25, 50, 75]) * 100
        print(f"  share of the window that pedestrian was within the field of view's angle: "
              f"quartiles {q[0]:.0f} / {q[1]:.0f} / {q[2]:.0f} %")
        q = np.percentile(ped_dist, [25, 50, 75])
        print(f"  that pedestrian's median distance: quartiles {q[0]:.2f} / {q[1]:.2f} / {q[2]:.2f} m; "
              f"at the end it is " + ", ".join(f"{k} {n}" for k, n in ped_side.most_common())
              + " (ahead: within 45 degrees of the heading, behind: beyond 135)")


if __name__ == "__main__":
    main()
