"""The same sweep file on each kind of map, changing only env.scenes: generated plans, a scene
set of ROS map_server maps at 0.05 m/px (made here), and the iGibson scenes (when their maps are
in ../shared/maps/igibson)."""

import os

import pytest
import yaml

from conftest import SOURCE, csv_rows, read, run, sweep_cmd, write_sweep

IGIBSON = os.path.normpath(os.path.join(SOURCE, "..", "shared", "maps", "igibson"))


def ros_map(folder, name, seed):
    """A 16 x 12 m floor at 0.05 m/px (320 x 240 PGM): outer walls, a wall with a door, a few
    boxes of furniture placed by the seed."""
    w, h, res = 320, 240, 0.05
    free, occ = 254, 0
    img = [[free] * w for _ in range(h)]

    def box(x0, y0, x1, y1):
        for y in range(max(0, y0), min(h, y1)):
            for x in range(max(0, x0), min(w, x1)):
                img[y][x] = occ

    box(0, 0, w, 6), box(0, h - 6, w, h), box(0, 0, 6, h), box(w - 6, 0, w, h)
    wall_x = 140 + 20 * seed
    box(wall_x, 0, wall_x + 4, 90), box(wall_x, 120, wall_x + 4, h)  # a 1.5 m door
    for i in range(3):
        x, y = 30 + 70 * i + 10 * seed, 40 + 50 * ((i + seed) % 3)
        box(x, y, x + 16, y + 12)
    pgm = os.path.join(folder, f"{name}.pgm")
    with open(pgm, "wb") as f:
        f.write(f"P5\n{w} {h}\n255\n".encode() + bytes(v for row in img for v in row))
    yml = os.path.join(folder, f"{name}.yaml")
    with open(yml, "w") as f:
        f.write(f"image: {name}.pgm\nresolution: {res}\norigin: [-8.0, -6.0, 0.0]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yml


def ros_scene_set(folder):
    maps = [ros_map(folder, f"floor{i}", i) for i in range(4)]
    path = os.path.join(folder, "ros_floors.yaml")
    with open(path, "w") as f:
        f.write(f"name: ros_floors\nsplits:\n  train: [{maps[0]}, {maps[1]}]\n"
                f"  val: [{maps[2]}]\n  test: [{maps[3]}]\n")
    return path


KINDS = ["proc", "ros", "igibson"]


@pytest.mark.parametrize("kind", KINDS)
def test_sweep_on_each_kind_of_map(tmp_path, socnav, kind):
    if kind == "igibson" and not os.path.exists(os.path.join(IGIBSON, "Merom_0.png")):
        pytest.skip(f"no iGibson maps in {IGIBSON}")
    scenes = {"proc": "proc", "igibson": "igibson", "ros": None}[kind]
    if kind == "ros":
        scenes = ros_scene_set(str(tmp_path))
    # On proc, the trial has two seeds, run side by side (trials/0-s0, trials/0-s1).
    seeds = 2 if kind == "proc" else 1
    sweep = write_sweep(tmp_path / "maps.yaml", name=f"maps-{kind}", trials=1, seeds=seeds,
                        trial_budget={"steps": 1000})
    out = tmp_path / "out"
    r = run(sweep_cmd(socnav, sweep, out, "--workers", seeds, "--threads", 2,
                      f"env.scenes={scenes}"))
    assert r.returncode == 0, r.stdout + r.stderr
    rows = csv_rows(out)
    assert len(rows) == seeds and all(x["state"] == "complete" for x in rows), rows
    assert [x["seed"] for x in rows] == [str(i) for i in range(seeds)]
    folders = ["0"] if seeds == 1 else ["0-s0", "0-s1"]
    assert [x["folder"] for x in rows] == [f"trials/{f}" for f in folders]
    for i, f in enumerate(folders):
        cfg = read(out / "trials" / f / "config.yaml")
        assert f"scenes: {scenes}" in cfg
        c = yaml.safe_load(cfg)  # the seeds of (trial 0, seed i)
        assert c["train"]["seed"] == i and c["env"]["seed"] == i and c["learner"]["seed"] == i
        # Validation ran on that kind's val split.
        assert (out / "trials" / f / "validation.jsonl").stat().st_size > 0
    assert f"scenes: {scenes}" in read(out / "best.yaml")
    if seeds > 1:
        assert "| 1 | 0 | complete |" in read(out / "summary.md")
