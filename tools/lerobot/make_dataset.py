#!/usr/bin/env python3
"""Writes demonstration CSV v1 files as a LeRobot dataset with pyarrow (for skillseg's tests).

The layout follows LeRobot's `lerobot/datasets/utils.py`: `meta/info.json` with the
features and path templates, frames in `data/chunk-000/` (v3.0: every episode in
`file-000.parquet`; v2.1: `episode_000000.parquet` per episode), episode and task metadata
beside them. Each frame holds `observation.state` = [x, y, z, qx, qy, qz, qw, gripper width]
and `observation.wrench` = [fx, fy, fz, tx, ty, tz] (float32 lists, as LeRobot stores
vectors), `action` (a copy of the state), `timestamp` (float32 seconds from the episode's
start), `frame_index`, `episode_index`, `index` and `task_index`. No gripper state: the
reader derives it from the width.

    make_dataset.py --out DIR [--version v3.0|v2.1] [--fps 50] DEMO.csv...
"""

import argparse
import csv
import json
import pathlib

import pyarrow as pa
import pyarrow.parquet as pq

STATE = ["pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w", "gripper_width"]
WRENCH = ["force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z"]


def read_demo(path):
    with open(path, newline="") as file:
        return [{k: float(v) for k, v in row.items() if k != "label"} for row in csv.DictReader(file)]


def vectors(rows, names):
    return pa.array([[row[n] for n in names] for row in rows], type=pa.list_(pa.float32()))


def episode_table(rows, episode, first_index, task):
    start = rows[0]["time"]
    count = len(rows)
    state = vectors(rows, STATE)
    return pa.table(
        {
            "observation.state": state,
            "observation.wrench": vectors(rows, WRENCH),
            "action": state,
            "timestamp": pa.array([row["time"] - start for row in rows], type=pa.float32()),
            "frame_index": pa.array(range(count), type=pa.int64()),
            "episode_index": pa.array([episode] * count, type=pa.int64()),
            "index": pa.array(range(first_index, first_index + count), type=pa.int64()),
            "task_index": pa.array([task] * count, type=pa.int64()),
        }
    )


def feature(dtype, names):
    return {"dtype": dtype, "shape": [len(names)] if names else [1], "names": names}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=pathlib.Path)
    parser.add_argument("--version", default="v3.0", choices=["v3.0", "v2.1"])
    parser.add_argument("--fps", type=int, default=50)
    parser.add_argument("demos", nargs="+")
    args = parser.parse_args()

    tables, episodes, index = [], [], 0
    for episode, path in enumerate(args.demos):
        table = episode_table(read_demo(path), episode, index, 0)
        tables.append(table)
        episodes.append((episode, index, table.num_rows))
        index += table.num_rows

    root = args.out
    (root / "meta").mkdir(parents=True)
    data = root / "data" / "chunk-000"
    data.mkdir(parents=True)
    if args.version == "v3.0":
        pq.write_table(pa.concat_tables(tables), data / "file-000.parquet")
        data_path = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
        (root / "meta" / "episodes" / "chunk-000").mkdir(parents=True)
        pq.write_table(
            pa.table(
                {
                    "episode_index": [e for e, _, _ in episodes],
                    "length": [n for _, _, n in episodes],
                    "tasks": [["kinesthetic teaching"] for _ in episodes],
                    "data/chunk_index": [0 for _ in episodes],
                    "data/file_index": [0 for _ in episodes],
                    "dataset_from_index": [i for _, i, _ in episodes],
                    "dataset_to_index": [i + n for _, i, n in episodes],
                }
            ),
            root / "meta" / "episodes" / "chunk-000" / "file-000.parquet",
        )
        pq.write_table(
            pa.table({"task_index": [0], "task": ["kinesthetic teaching"]}),
            root / "meta" / "tasks.parquet",
        )
    else:
        for (episode, _, _), table in zip(episodes, tables):
            pq.write_table(table, data / f"episode_{episode:06d}.parquet")
        data_path = "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"
        with open(root / "meta" / "episodes.jsonl", "w") as file:
            for episode, _, length in episodes:
                line = {"episode_index": episode, "tasks": ["kinesthetic teaching"], "length": length}
                file.write(json.dumps(line) + "\n")
        with open(root / "meta" / "tasks.jsonl", "w") as file:
            file.write(json.dumps({"task_index": 0, "task": "kinesthetic teaching"}) + "\n")

    info = {
        "codebase_version": args.version,
        "robot_type": "simulated",
        "total_episodes": len(episodes),
        "total_frames": index,
        "total_tasks": 1,
        "chunks_size": 1000,
        "fps": args.fps,
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": data_path,
        "video_path": None,
        "features": {
            "observation.state": feature("float32", STATE),
            "observation.wrench": feature("float32", WRENCH),
            "action": feature("float32", STATE),
            "timestamp": feature("float32", None),
            "frame_index": feature("int64", None),
            "episode_index": feature("int64", None),
            "index": feature("int64", None),
            "task_index": feature("int64", None),
        },
    }
    (root / "meta" / "info.json").write_text(json.dumps(info, indent=4))
    (root / "meta" / "stats.json").write_text("{}\n")


if __name__ == "__main__":
    main()
